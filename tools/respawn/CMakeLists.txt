# mocart-respawn (docs/cart.md, Restarts): the immediate restart under supervisord. Its decisions and records
# (policy.cpp) are pure and seam-checked; the processes and signals are respawn.cpp; the main parses options.
add_library(mocart_respawn_policy STATIC src/policy.cpp)
target_include_directories(mocart_respawn_policy PUBLIC include)
target_link_libraries(mocart_respawn_policy PRIVATE mocart_warnings)
add_custom_target(mocart_respawn_policy_seam ALL
  COMMAND ${CMAKE_COMMAND} -DSEAM_NAME=mocart_respawn_policy
          -DSEAM_FILES=${CMAKE_CURRENT_SOURCE_DIR}/src/policy.cpp,${CMAKE_CURRENT_SOURCE_DIR}/include/mocart/respawn/policy.hpp
          -P ${CMAKE_SOURCE_DIR}/cmake/CheckCoreSeam.cmake
  COMMENT "Checking that mocart_respawn_policy uses only the standard library")
add_dependencies(mocart_respawn_policy mocart_respawn_policy_seam)
add_library(mocart_respawn STATIC src/respawn.cpp)
target_link_libraries(mocart_respawn PUBLIC mocart_respawn_policy PRIVATE mocart_warnings)
add_executable(mocart-respawn src/main.cpp)
target_link_libraries(mocart-respawn PRIVATE mocart_respawn mocart_bus CLI11::CLI11 mocart_warnings)
mocart_thin_mains()  # the mains of this folder (top CMakeLists.txt)
