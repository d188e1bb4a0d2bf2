find_package(GTest REQUIRED)
# Every test_*.cpp here is part of the suite (a new test file needs no edit here).
file(GLOB MOCART_UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# MOCART_UNIT_SCOPE=libraries (the sanitized build, preset fuzz): only the tests of the libraries, where bytes from
# outside are parsed and the estimation runs (core, sim, analysis, common, io, drivers' protocols, the estimator and
# the recorder). The tests of the tools' glue (test_tools_*, test_protocol_tools, test_eval_*, and test_registry,
# which checks every method against the evaluation's session reader) run in the main build only, so the sanitized
# build does not compile tools/, reporting/ and mocart-eval a second time (CI's wall time).
set(MOCART_UNIT_SCOPE all CACHE STRING "Unit tests to build: all, or libraries (no tests of the tools' glue)")
set_property(CACHE MOCART_UNIT_SCOPE PROPERTY STRINGS all libraries)
set(_unit_libs mocart_estimator_live mocart_estimator_node mocart_bus mocart_io mocart_analysis mocart_recorder
    mocart_gyro_protocols mocart_encoder_protocols mocart_mocap_protocols mocart_ezc3d mocart_respawn_policy)
if(MOCART_UNIT_SCOPE STREQUAL "libraries")
  list(FILTER MOCART_UNIT_TEST_SOURCES EXCLUDE REGEX "/test_(tools_[a-z_]*|protocol_tools|eval_[a-z_]*|registry)\\.cpp$")
elseif(MOCART_UNIT_SCOPE STREQUAL "all")
  list(APPEND _unit_libs mocart_tools mocart_eval mocart_protocol_tools)
else()
  message(FATAL_ERROR "MOCART_UNIT_SCOPE is '${MOCART_UNIT_SCOPE}': expected all or libraries")
endif()
add_executable(mocart_unit_tests ${MOCART_UNIT_TEST_SOURCES} alloc_probe.cpp)
target_link_libraries(mocart_unit_tests PRIVATE ${_unit_libs} GTest::gtest_main mocart_warnings)
target_compile_definitions(mocart_unit_tests PRIVATE MOCART_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
                                                   MOCART_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The headers most test files include, parsed once for the whole executable instead of once per file (CI's compile
# time); alloc_probe.cpp replaces the allocator and includes nothing of them.
target_precompile_headers(mocart_unit_tests PRIVATE <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> <algorithm> <cmath>
                          <filesystem> <fstream> <map> <sstream> <string> <vector>)
set_source_files_properties(alloc_probe.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
# Unity build (compile time; CI's wall time): the test files in fixed groups of up to 8, one translation unit each,
# so what they all instantiate (gtest, Eigen, the estimator's templates) is compiled once per group, not once per file.
# Files in one group must not define the same name at file scope (anonymous namespaces, statics, types): the groups
# were chosen so, and the build fails if a change breaks that (move the file out of its group). Any file not in a
# group (a new test file, test_clock_sync.cpp, test_tools_loginfo_verdicts.cpp, test_tools_vibration_report.cpp,
# test_tools_scene.cpp) is compiled on its own. MOCART_UNITY_TESTS=OFF compiles every file on its own.
option(MOCART_UNITY_TESTS "Compile the unit test files in unity groups (faster builds)" ON)
if(MOCART_UNITY_TESTS)
  set(_unity_group_0
    test_c3d_processor.cpp test_checkpoint.cpp test_clock_offset.cpp test_device_clocks.cpp
    test_driver_common.cpp test_encoder_protocols.cpp test_estimator_gauges.cpp test_eval_real_data.cpp)
  set(_unity_group_1
    test_config.cpp test_estimator.cpp test_foot.cpp test_foot_gait.cpp test_gait.cpp test_gyro_protocols.cpp
    test_gyro_stamps.cpp test_kalman.cpp)
  set(_unity_group_2
    test_estimator_lanes.cpp test_fused.cpp test_hot_path.cpp test_live_cpu.cpp test_metrics.cpp test_node.cpp
    test_odometry.cpp test_progress.cpp)
  set(_unity_group_3
    test_fused_fiducials.cpp test_logio.cpp test_loop_closure.cpp test_protocol_tools.cpp test_recorder.cpp
    test_registry.cpp test_rts.cpp test_session.cpp)
  set(_unity_group_4
    test_mocap_protocols.cpp test_scene.cpp test_signal.cpp test_sim.cpp test_tools_calibrate.cpp
    test_tools_estimator.cpp test_tools_eval_position.cpp test_tools_gait_report.cpp)
  set(_unity_group_5
    test_tools_export.cpp test_tools_import.cpp test_tools_logdiff.cpp test_tools_playback.cpp
    test_tools_real_foot.cpp test_tools_report_figures.cpp test_tools_session_log.cpp test_tools_vibration.cpp)
  set(_unity_group_6
    test_tools_import_foreign.cpp test_tools_loginfo.cpp test_tools_offline.cpp test_vibration.cpp test_wire.cpp
    test_fused_jacobians.cpp test_tools_upgrade.cpp)
  set_target_properties(mocart_unit_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  foreach(_g RANGE 6)
    foreach(_f ${_unity_group_${_g}})
      set_source_files_properties(${_f} PROPERTIES UNITY_GROUP unit_${_g})
    endforeach()
  endforeach()
endif()
include(GoogleTest)
# One ctest test per gtest test; gtest_discover_tests gives each SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]", so a
# test that calls GTEST_SKIP() << "why" shows as Skipped in ctest, not Passed (docs/contributing.md).
gtest_discover_tests(mocart_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
add_dependencies(mocart_unit mocart_unit_tests)
# The udpm receiver on a real bus: its UdpmBus tests (skipped in the unit run) in a private network namespace.
add_test(NAME integration.udpm_receiver
         COMMAND ${CMAKE_SOURCE_DIR}/tools/mocart-netns $<TARGET_FILE:mocart_unit_tests> --gtest_filter=UdpmBus.*)
# One ctest test for several gtest tests: they skip together (outside the namespace) or not at all; a skip shows.
set_tests_properties(integration.udpm_receiver PROPERTIES LABELS integration TIMEOUT 60 RESOURCE_LOCK mocart_session
                     SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
