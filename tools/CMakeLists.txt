# The log tools' logic (tools/lib, a header per tool, unit-tested in tests/unit/test_tools_*.cpp); the mains parse
# the command line, call it in guardedMain and map its verdict to the exit code.
# A new tools/lib/src/*.cpp needs no edit here.
file(GLOB MOCART_TOOLS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/src/*.cpp)
add_library(mocart_tools STATIC ${MOCART_TOOLS_SOURCES})
# Two unity objects, not one: the sources that draw plots (OpenCV's codecs, through mocart_reporting) and those that
# call them apart, so that a tool that draws none links none of it and does not load OpenCV's ~130 libraries at every start (CMakeLists.txt,
# --as-needed; mocart-offline's start 0.13 s -> 0.00 s).
set_target_properties(mocart_tools PROPERTIES UNITY_BUILD_MODE GROUP)
foreach(_f ${MOCART_TOOLS_SOURCES})
  get_filename_component(_n ${_f} NAME)
  if(_n MATCHES "^(calibrate|eval_session|gait_report|real_foot|real_odom)\\.cpp$")
    set_source_files_properties(${_f} PROPERTIES UNITY_GROUP tools_plots)
  else()
    set_source_files_properties(${_f} PROPERTIES UNITY_GROUP tools)
  endif()
endforeach()
target_include_directories(mocart_tools PUBLIC lib/include)
target_link_libraries(mocart_tools PUBLIC mocart_io mocart_analysis mocart_estimator_node PRIVATE mocart_reporting
                      mocart_mocap_protocols mocart_warnings)

add_executable(mocart-simlog src/simlog.cpp)
add_executable(mocart-offline src/offline.cpp)
target_compile_definitions(mocart-offline PRIVATE MOCART_VERSION="${PROJECT_VERSION}")
add_executable(mocart-playback src/playback.cpp)
add_executable(mocart-loginfo src/loginfo.cpp)
add_executable(mocart-logdiff src/logdiff.cpp)
add_executable(mocart-import src/import.cpp)
add_executable(mocart-calibrate src/calibrate.cpp)
add_executable(mocart-upgrade src/upgrade.cpp)
foreach(_t mocart-simlog mocart-offline mocart-playback mocart-loginfo mocart-logdiff mocart-import mocart-calibrate
        mocart-upgrade)
  target_link_libraries(${_t} PRIVATE mocart_tools CLI11::CLI11 mocart_warnings)
endforeach()
# mocart-config: docs/config.md from the table of parameters (mocart/config_table.hpp).
add_executable(mocart-config src/config.cpp)
target_link_libraries(mocart-config PRIVATE mocart_tools CLI11::CLI11 mocart_warnings)
# mocart-scene: the simulated scene's fiducials and check markers (docs/scene.md).
add_executable(mocart-scene src/scene.cpp)
target_link_libraries(mocart-scene PRIVATE mocart_tools CLI11::CLI11 mocart_warnings)

# The protocol tools: their logic in a library (unit-tested), thin mains.
add_library(mocart_protocol_tools STATIC src/protocol/fake_serial_device.cpp src/protocol/fake_qtm_server.cpp
            src/protocol/reparse.cpp src/protocol/protocol_stats.cpp)
target_include_directories(mocart_protocol_tools PUBLIC src/protocol)
target_link_libraries(mocart_protocol_tools PUBLIC mocart_driver_protocols mocart_bus mocart_analysis CLI11::CLI11
                      PRIVATE mocart_warnings)
foreach(_t protocol-stats fake-serial fake-qtm reparse)
  string(REPLACE "-" "_" _src ${_t})
  add_executable(mocart-${_t} src/${_src}.cpp)
  target_link_libraries(mocart-${_t} PRIVATE mocart_protocol_tools mocart_warnings)
endforeach()

# mocart-eval: the runner reads the logs, calls the analysis and writes the report (reporting/).
add_library(mocart_eval STATIC src/eval/eval_run.cpp src/eval/vibration_log.cpp)
target_include_directories(mocart_eval PUBLIC src/eval)
target_link_libraries(mocart_eval PUBLIC mocart_reporting mocart_tools PRIVATE mocart_warnings)
add_executable(mocart-eval src/eval/main.cpp)
target_link_libraries(mocart-eval PRIVATE mocart_eval CLI11::CLI11 mocart_warnings)

add_library(mocart_golden STATIC src/golden/golden.cpp)
target_include_directories(mocart_golden PUBLIC src/golden)
target_link_libraries(mocart_golden PUBLIC mocart_bus mocart_estimator_node PRIVATE mocart_warnings)
add_executable(mocart-golden src/golden/main.cpp)
target_link_libraries(mocart-golden PRIVATE mocart_golden CLI11::CLI11 mocart_warnings)

# mocart-c3d: C3D files of every processor type (Intel, DEC, SGI/MIPS): info, to-intel, dump (mocart/io/c3d.hpp).
add_executable(mocart-c3d src/c3d.cpp)
target_link_libraries(mocart-c3d PRIVATE mocart_tools CLI11::CLI11 mocart_warnings)
# mocart-import (H-FOREIGN; its logic in mocart_io): ROS 1 bags are read by a Python script with the rosbags library from the
# project venv.
target_compile_definitions(mocart-import PRIVATE MOCART_IMPORT_PYTHON="${MOCART_VENV}/bin/python"
                           MOCART_ROSBAG_DUMP="${CMAKE_CURRENT_SOURCE_DIR}/lib/python/mocart_rosbag_dump.py")

# mocart-export: a session's world-frame markers as C3D/TRC, its trajectories as CSV/TUM. The C3D writer
# is ezc3d's, linked into mocart_tools through mocart_mocap_protocols.
add_executable(mocart-export src/export.cpp)
target_link_libraries(mocart-export PRIVATE mocart_tools CLI11::CLI11 mocart_warnings)

# mocart-channels: the channel table (mocart/channels.hpp) as lcmtypes/README.md's table and as the JSON the Python
# tools read (build/lcmtypes/gen/mocart_channels.json, beside the generated Python types), written by the build.
add_executable(mocart-channels src/channels.cpp)
target_link_libraries(mocart-channels PRIVATE mocart_bus CLI11::CLI11 mocart_warnings)
add_custom_command(OUTPUT ${MOCART_PYTHONPATH}/mocart_channels.json
                   COMMAND mocart-channels --json ${MOCART_PYTHONPATH}/mocart_channels.json DEPENDS mocart-channels
                   COMMENT "The channel table for the Python tools (mocart_channels.json)")
add_custom_target(mocart_channels_json ALL DEPENDS ${MOCART_PYTHONPATH}/mocart_channels.json)

mocart_thin_mains()  # the mains of this folder (top CMakeLists.txt)

# mocart-respawn: each cart process's immediate restart under supervisord (docs/cart.md).
add_subdirectory(respawn)

