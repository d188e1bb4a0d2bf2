# Fuzz targets (docs/fuzzing.md). One .cpp per target, each defining LLVMFuzzerTestOneInput. Two builds use them:
#  - MOCART_BUILD_FUZZ (preset fuzz, clang-14): libFuzzer binaries fuzz_<target> with ASan+UBSan, and ctest tests
#    fuzz.<target> (label fuzz) that fuzz each for MOCART_FUZZ_SECONDS from the seed corpus and the regressions;
#  - MOCART_BUILD_TESTS without MOCART_BUILD_FUZZ (the default build): replay binaries that run every seed and
#    regression input once, as ctest tests fuzz_replay.<target> (label unit), so a fixed crash stays fixed there too.
set(MOCART_FUZZ_SECONDS 15 CACHE STRING "Seconds each fuzz.<target> ctest test fuzzes")
set(MOCART_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
# ezc3d (a prebuilt library from its wheel) crashes on hostile C3D files inside its own parameter reader (SEGV in
# ezc3d::c3d::readParam, 4 GiB allocations in resizeCharHolder; inputs in tests/fuzz/findings/c3d): out of our
# control, so the libFuzzer target c3d is built only on request and CI fuzzes TRC only. The seed still replays.
option(MOCART_FUZZ_EZC3D "Also build the libFuzzer target c3d (finds crashes inside ezc3d)" OFF)

# target name -> libraries
set(_fuzz_targets
  kvh_format_a:mocart_gyro_parsers
  dsp3000:mocart_gyro_parsers
  gyro_decoders:mocart_driver_protocols
  mcu_protocol:mocart_encoder_parsers
  linux_counter:mocart_encoder_parsers
  encoder_decoders:mocart_driver_protocols
  qtm_protocol:mocart_mocap_parsers
  mocap_decoders:mocart_driver_protocols
  trc:mocart_io
  c3d:mocart_io
  c3d_processor:mocart_io
  wire_decode:mocart_bus
  estimator_node:mocart_estimator_node
  log_reader:mocart_files
  config:mocart_files
  checkpoint:mocart_core
  lcm_datagram:mocart_bus)

if(MOCART_BUILD_FUZZ)
  add_custom_target(mocart_fuzz)
endif()
if(MOCART_BUILD_TESTS AND NOT MOCART_BUILD_FUZZ)
  # The replay main, compiled once for every replay binary.
  add_library(mocart_fuzz_replay_main OBJECT replay_main.cpp)
  target_link_libraries(mocart_fuzz_replay_main PRIVATE mocart_warnings)
endif()
foreach(_entry ${_fuzz_targets})
  string(REPLACE ":" ";" _pair ${_entry})
  list(GET _pair 0 _t)
  list(GET _pair 1 _lib)
  set(_reg ${MOCART_FUZZ_DIR}/regressions/${_t})
  set(_dirs ${MOCART_FUZZ_DIR}/corpus/${_t} ${_reg})
  if(MOCART_BUILD_FUZZ AND (NOT _t STREQUAL "c3d" OR MOCART_FUZZ_EZC3D))
    add_executable(fuzz_${_t} fuzz_${_t}.cpp)
    target_link_libraries(fuzz_${_t} PRIVATE ${_lib})
    target_link_options(fuzz_${_t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(mocart_fuzz fuzz_${_t})
    # The first directory collects what the run finds (in the build tree); seeds and regressions are only read.
    set(_work ${CMAKE_BINARY_DIR}/fuzz-ci/${_t})
    add_test(NAME fuzz.${_t}
             COMMAND bash -c "mkdir -p '${_work}/corpus' '${_work}/crashes' '${_reg}' && exec \"$0\" \"$@\""
                     $<TARGET_FILE:fuzz_${_t}> -max_total_time=${MOCART_FUZZ_SECONDS} -print_final_stats=1
                     -rss_limit_mb=2048 -timeout=10 -artifact_prefix=${_work}/crashes/ ${_work}/corpus ${_dirs})
    set_tests_properties(fuzz.${_t} PROPERTIES LABELS fuzz TIMEOUT 600)
  endif()
  # Not in the fuzz build: there fuzz.<target> starts by running every seed and regression input under the
  # sanitizers, which is what the replay does.
  if(MOCART_BUILD_TESTS AND NOT MOCART_BUILD_FUZZ)
    add_executable(fuzz_replay_${_t} fuzz_${_t}.cpp)
    target_link_libraries(fuzz_replay_${_t} PRIVATE mocart_fuzz_replay_main ${_lib} mocart_warnings)
    add_test(NAME fuzz_replay.${_t} COMMAND fuzz_replay_${_t} ${_dirs})
    set_tests_properties(fuzz_replay.${_t} PROPERTIES LABELS unit TIMEOUT 300)
    add_dependencies(mocart_unit fuzz_replay_${_t})
  endif()
endforeach()

# The seed corpus generator (run by hand: build/bin/fuzz_make_seeds tests/fuzz/corpus).
if(MOCART_BUILD_TESTS)
  add_executable(fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE mocart_driver_protocols mocart_bus mocart_core mocart_ezc3d mocart_warnings)
  target_compile_definitions(fuzz_make_seeds PRIVATE MOCART_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

# The driver golden: every decoder on the committed seeds, compared exactly with tests/golden/drivers.txt
# (driver_golden.cpp). A deliberate change: build/bin/mocart-driver-golden --write tests/golden/drivers.txt, and say
# in the commit why every changed line changed.
if(MOCART_BUILD_TESTS)
  add_executable(mocart-driver-golden driver_golden.cpp)
  target_link_libraries(mocart-driver-golden PRIVATE mocart_protocol_tools mocart_golden CLI11::CLI11 mocart_warnings)
  target_compile_definitions(mocart-driver-golden PRIVATE MOCART_FUZZ_DIR="${MOCART_FUZZ_DIR}")
  add_test(NAME regression.driver_golden
           COMMAND mocart-driver-golden --check ${CMAKE_SOURCE_DIR}/tests/golden/drivers.txt)
  set_tests_properties(regression.driver_golden PROPERTIES LABELS regression TIMEOUT 300)
endif()
