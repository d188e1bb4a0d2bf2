find_package(GTest REQUIRED)
# Every test_*.cpp here is part of the suite (a new test file needs no edit here).
file(GLOB MOCART_UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(mocart_unit_tests ${MOCART_UNIT_TEST_SOURCES} alloc_probe.cpp)
target_link_libraries(mocart_unit_tests PRIVATE mocart_tools mocart_eval_run mocart_estimator_live mocart_estimator_node mocart_eval mocart_common mocart_recorder mocart_gyro_protocols mocart_encoder_protocols mocart_mocap_protocols mocart_protocol_tools GTest::gtest_main mocart_warnings)
target_compile_definitions(mocart_unit_tests PRIVATE MOCART_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
                                                   MOCART_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The headers most test files include, parsed once for the whole executable instead of once per file (CI's compile
# time); alloc_probe.cpp replaces the allocator and includes nothing of them.
target_precompile_headers(mocart_unit_tests PRIVATE <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> <algorithm> <cmath>
                          <filesystem> <fstream> <map> <sstream> <string> <vector>)
set_source_files_properties(alloc_probe.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
include(GoogleTest)
gtest_discover_tests(mocart_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
add_dependencies(mocart_unit mocart_unit_tests)
# The udpm receiver on a real bus: its UdpmBus tests (skipped in the unit run) in a private network namespace.
add_test(NAME integration.udpm_receiver
         COMMAND ${CMAKE_SOURCE_DIR}/tools/mocart-netns $<TARGET_FILE:mocart_unit_tests> --gtest_filter=UdpmBus.*)
set_tests_properties(integration.udpm_receiver PROPERTIES LABELS integration TIMEOUT 60 RUN_SERIAL TRUE)
