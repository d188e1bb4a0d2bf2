# The estimator library: Eigen and the standard library only. No LCM, spdlog, OpenCV, files or clocks.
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
  src/metrics.cpp
  src/gait.cpp
  src/signal.cpp
  src/fixed_markers.cpp
  src/loop_closure.cpp
  src/vibration.cpp
  src/sim/path.cpp
  src/sim/scene.cpp
  src/sim/scenario.cpp)
target_include_directories(mocart_core PUBLIC include)
target_link_libraries(mocart_core PUBLIC Eigen3::Eigen PRIVATE mocart_warnings)
set_target_properties(mocart_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The seam is checked by the build: it fails if anything under core/ includes a forbidden library or API.
add_custom_target(mocart_core_seam ALL
  COMMAND ${CMAKE_COMMAND} -DCORE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/../cmake/CheckCoreSeam.cmake
  COMMENT "Checking that core/ uses only Eigen and the standard library")
add_dependencies(mocart_core mocart_core_seam)
