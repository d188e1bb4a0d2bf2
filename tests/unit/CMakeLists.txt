find_package(GTest REQUIRED)
add_executable(mocart_unit_tests
  test_odometry.cpp test_kalman.cpp test_foot.cpp test_metrics.cpp test_sim.cpp test_estimator.cpp
  test_config.cpp test_logio.cpp test_node.cpp test_gyro_protocols.cpp test_gyro_stamps.cpp test_device_clocks.cpp test_clock_sync.cpp test_encoder_protocols.cpp test_mocap_protocols.cpp test_driver_common.cpp test_protocol_tools.cpp
  test_wire.cpp alloc_probe.cpp test_recorder.cpp test_registry.cpp
  test_tools_loginfo.cpp test_tools_logdiff.cpp test_tools_playback.cpp test_tools_offline.cpp test_tools_estimator.cpp test_tools_import.cpp)
target_link_libraries(mocart_unit_tests PRIVATE mocart_tools mocart_eval_run mocart_estimator_live mocart_estimator_node mocart_eval mocart_common mocart_recorder mocart_gyro_protocols mocart_encoder_protocols mocart_mocap_protocols mocart_protocol_tools GTest::gtest_main mocart_warnings)
target_compile_definitions(mocart_unit_tests PRIVATE MOCART_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
                                                   MOCART_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(mocart_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
add_dependencies(mocart_unit mocart_unit_tests)
