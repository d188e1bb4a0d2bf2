add_library(mocart_driver_common STATIC
  common/src/source.cpp common/src/driver_main.cpp common/src/device.cpp common/src/serial_port.cpp
  common/src/serial_source.cpp)
target_include_directories(mocart_driver_common PUBLIC common/include)
target_link_libraries(mocart_driver_common PUBLIC mocart_common CLI11::CLI11 PRIVATE mocart_warnings)

# Pure parsers and decoders of each sensor (tested directly), then the process.
add_library(mocart_gyro_protocols STATIC gyro/kvh_format_a.cpp gyro/dsp3000.cpp gyro/gyro_decoders.cpp)
target_include_directories(mocart_gyro_protocols PUBLIC gyro)
target_link_libraries(mocart_gyro_protocols PUBLIC mocart_driver_common PRIVATE mocart_warnings)
add_executable(mocart-gyro gyro/main.cpp gyro/backend.cpp)
target_link_libraries(mocart-gyro PRIVATE mocart_gyro_protocols mocart_warnings)

add_library(mocart_encoder_protocols STATIC encoders/mcu_protocol.cpp encoders/linux_counter.cpp
            encoders/encoder_decoders.cpp)
target_include_directories(mocart_encoder_protocols PUBLIC encoders)
target_link_libraries(mocart_encoder_protocols PUBLIC mocart_driver_common PRIVATE mocart_warnings)
add_executable(mocart-encoders encoders/main.cpp encoders/backend.cpp)
target_link_libraries(mocart-encoders PRIVATE mocart_encoder_protocols mocart_warnings)

add_library(mocart_mocap_protocols STATIC mocap/qtm_protocol.cpp mocap/mocap_decoders.cpp mocap/qtm_client.cpp
            mocap/marker_files.cpp mocap/file_source.cpp)
target_include_directories(mocart_mocap_protocols PUBLIC mocap)
target_link_libraries(mocart_mocap_protocols PUBLIC mocart_driver_common mocart_ezc3d PRIVATE mocart_warnings)
add_executable(mocart-mocap mocap/main.cpp mocap/backend.cpp)
target_link_libraries(mocart-mocap PRIVATE mocart_mocap_protocols mocart_warnings)

# Every protocol library (the tools and tests that use all three sensors).
add_library(mocart_driver_protocols INTERFACE)
target_link_libraries(mocart_driver_protocols INTERFACE mocart_gyro_protocols mocart_encoder_protocols
                      mocart_mocap_protocols)
