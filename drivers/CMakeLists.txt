add_library(mocart_driver_common STATIC
  common/src/source.cpp common/src/driver_main.cpp common/src/device.cpp common/src/serial_port.cpp
  common/src/serial_source.cpp common/src/reconnector.cpp)
target_include_directories(mocart_driver_common PUBLIC common/include)
# driverMain calls the driver's own makeBackend (each driver's backend.cpp): kept out of the unity batch, so the tools
# that link the serial and reconnect code do not pull it in.
set_source_files_properties(common/src/driver_main.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(mocart_driver_common PUBLIC mocart_bus mocart_protocol_support CLI11::CLI11
                      PRIVATE mocart_warnings)

# The pure parsers of each sensor (bytes in, frames out): the standard library only, checked by the seam check like core/ (no LCM, logging, files, clocks or OS). They are separate from the decoders,
# which turn frames into stamped samples and (through common's toLcm) into bus messages.
add_library(mocart_protocol_support INTERFACE)  # byte helpers and checksums
target_include_directories(mocart_protocol_support INTERFACE parsers/include ${CMAKE_SOURCE_DIR}/core/include)  # core/bytes.hpp (header only)
set(_support parsers/include/mocart/drivers/crc.hpp)  # bytes: core/include/mocart/core/bytes.hpp (under core's seam check)

add_library(mocart_gyro_parsers STATIC gyro/kvh_format_a.cpp gyro/dsp3000.cpp)
set(_gyro_parser_files gyro/kvh_format_a.hpp gyro/kvh_format_a.cpp gyro/dsp3000.hpp gyro/dsp3000.cpp)
add_library(mocart_encoder_parsers STATIC encoders/mcu_protocol.cpp encoders/linux_counter.cpp)
set(_encoder_parser_files encoders/mcu_protocol.hpp encoders/mcu_protocol.cpp encoders/linux_counter.hpp
    encoders/linux_counter.cpp)
add_library(mocart_mocap_parsers STATIC mocap/qtm_protocol.cpp)
set(_mocap_parser_files mocap/qtm_protocol.hpp mocap/qtm_protocol.cpp)
foreach(_s gyro encoder mocap)
  set(_t mocart_${_s}_parsers)
  set(_dir ${_s})
  if(_s STREQUAL "encoder")
    set(_dir encoders)
  endif()
  target_include_directories(${_t} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${_dir})
  target_link_libraries(${_t} PUBLIC mocart_protocol_support PRIVATE mocart_warnings)
  set(_files "")
  foreach(_f ${_${_s}_parser_files} ${_support})
    list(APPEND _files ${CMAKE_CURRENT_SOURCE_DIR}/${_f})
  endforeach()
  string(REPLACE ";" "," _files "${_files}")
  add_custom_target(${_t}_seam ALL
    COMMAND ${CMAKE_COMMAND} -DSEAM_NAME=${_t} -DSEAM_FILES=${_files} -P ${CMAKE_SOURCE_DIR}/cmake/CheckCoreSeam.cmake
    COMMENT "Checking that ${_t} uses only the standard library")
  add_dependencies(${_t} ${_t}_seam)
endforeach()

# The decoders of each sensor (frames -> stamped samples -> bus messages), tested directly, then the process.
add_library(mocart_gyro_protocols STATIC gyro/gyro_decoders.cpp)
target_include_directories(mocart_gyro_protocols PUBLIC gyro)
target_link_libraries(mocart_gyro_protocols PUBLIC mocart_gyro_parsers mocart_driver_common PRIVATE mocart_warnings)
add_executable(mocart-gyro gyro/main.cpp gyro/backend.cpp)
target_link_libraries(mocart-gyro PRIVATE mocart_gyro_protocols mocart_warnings)

add_library(mocart_encoder_protocols STATIC encoders/encoder_decoders.cpp)
target_include_directories(mocart_encoder_protocols PUBLIC encoders)
target_link_libraries(mocart_encoder_protocols PUBLIC mocart_encoder_parsers mocart_driver_common
                      PRIVATE mocart_warnings)
add_executable(mocart-encoders encoders/main.cpp encoders/backend.cpp)
target_link_libraries(mocart-encoders PRIVATE mocart_encoder_protocols mocart_warnings)

# The marker files (C3D, TRC) a file source replays are file formats: their readers are io's (mocart/io/marker_files.hpp).
add_library(mocart_mocap_protocols STATIC mocap/mocap_decoders.cpp mocap/qtm_client.cpp mocap/file_source.cpp)
target_include_directories(mocart_mocap_protocols PUBLIC mocap)
target_link_libraries(mocart_mocap_protocols PUBLIC mocart_mocap_parsers mocart_driver_common mocart_io
                      PRIVATE mocart_warnings)
add_executable(mocart-mocap mocap/main.cpp mocap/backend.cpp)
target_link_libraries(mocart-mocap PRIVATE mocart_mocap_protocols mocart_warnings)

# Every protocol library (the tools and tests that use all three sensors).
add_library(mocart_driver_protocols INTERFACE)
target_link_libraries(mocart_driver_protocols INTERFACE mocart_gyro_protocols mocart_encoder_protocols
                      mocart_mocap_protocols)
