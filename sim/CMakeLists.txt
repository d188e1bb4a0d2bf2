# The simulator: the cart, its sensors' error models, the subject's gait and the scene, as core samples with their
# truth (docs/simulation.md). Eigen and the standard library only, like core; seeded, never a clock.
add_library(mocart_sim STATIC src/path.cpp src/scenario.cpp src/scene.cpp)
target_include_directories(mocart_sim PUBLIC include)
target_link_libraries(mocart_sim PUBLIC mocart_core PRIVATE mocart_warnings)
set_target_properties(mocart_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
mocart_seam_check(mocart_sim ${CMAKE_CURRENT_SOURCE_DIR})
