add_library(mocart_estimator_node STATIC src/estimator_node.cpp)
target_include_directories(mocart_estimator_node PUBLIC include)
target_link_libraries(mocart_estimator_node PUBLIC mocart_common PRIVATE mocart_warnings)

add_executable(mocart-estimator src/main.cpp)
target_link_libraries(mocart-estimator PRIVATE mocart_estimator_node CLI11::CLI11 mocart_warnings)
