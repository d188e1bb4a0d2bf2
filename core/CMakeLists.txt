# The estimation library: the engine, the methods and their filters. Eigen and the standard library only (no LCM,
# spdlog, OpenCV, files or clocks); the simulator (sim/) and the analysis math (analysis/) are libraries of their own.
# Estimation methods live in src/methods/, one file each (registry.hpp names their factories); a new file there is
# built without editing this list.
file(GLOB MOCART_METHOD_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/methods/*.cpp")
add_library(mocart_core STATIC
  ${MOCART_METHOD_SOURCES}
  src/odometry.cpp
  src/kalman.cpp
  src/foot_reference.cpp
  src/marker_labels.cpp
  src/fused.cpp
  src/smoothed_markers.cpp
  src/estimator.cpp
  src/checkpoint.cpp
  src/registry.cpp
  src/fixed_markers.cpp
  src/loop_closure.cpp
  src/vibration.cpp)
target_include_directories(mocart_core PUBLIC include)
target_link_libraries(mocart_core PUBLIC Eigen3::Eigen PRIVATE mocart_warnings)
set_target_properties(mocart_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

mocart_seam_check(mocart_core ${CMAKE_CURRENT_SOURCE_DIR})
