add_library(mocart_driver_common STATIC common/src/source.cpp common/src/driver_main.cpp)
target_include_directories(mocart_driver_common PUBLIC common/include)
target_link_libraries(mocart_driver_common PUBLIC mocart_common CLI11::CLI11 PRIVATE mocart_warnings)

foreach(_d encoders gyro mocap)
  add_executable(mocart-${_d} ${_d}/main.cpp)
  target_link_libraries(mocart-${_d} PRIVATE mocart_driver_common mocart_warnings)
endforeach()
