add_library(mocart_estimator_node STATIC src/estimator_node.cpp)
target_include_directories(mocart_estimator_node PUBLIC include)
target_link_libraries(mocart_estimator_node PUBLIC mocart_bus PRIVATE mocart_warnings)

# mocart-estimator's logic (the node on the bus), unit-tested over memq://; the main only parses the options.
add_library(mocart_estimator_live STATIC src/estimator_live.cpp src/checkpoint_file.cpp)
target_include_directories(mocart_estimator_live PUBLIC include)
target_link_libraries(mocart_estimator_live PUBLIC mocart_estimator_node PRIVATE mocart_warnings)
add_executable(mocart-estimator src/main.cpp)
target_link_libraries(mocart-estimator PRIVATE mocart_estimator_live CLI11::CLI11 mocart_warnings)

mocart_thin_mains()  # the mains of this folder (top CMakeLists.txt)
