# Integration tests: real processes on a real LCM bus inside private network namespaces, real logs.
# A test that cannot run here (not root, ../shared/data or a library absent) exits 77 (tests/integration/lib.sh,
# `skip`), which ctest shows as Skipped, never Passed: every such test is in MOCART_IT_CAN_SKIP (end of this file). A
# script whose checks are only partly runnable is split into ctest tests that each run or skip whole: a part name as
# the script's argument (`foreign_logs.sh bag`; docs/contributing.md, Tests that cannot run).
foreach(_t pipeline lockstep logplayer bad_input python_decode spy_types gyro_pty gyro_burst encoders_devices qtm_rt mocap_files
           hostile_input fuzzed_bus clock_offset estimator_resume)
  add_test(NAME integration.${_t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${_t}.sh)
  set_tests_properties(integration.${_t} PROPERTIES LABELS integration TIMEOUT 300 ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
endforeach()
# A whole live session (drivers, estimator, recorder on a bus in the test's own namespace) runs one at a time, beside
# the unit tests (RESOURCE_LOCK mocart_session): they are paced by the clock and leave most of a core idle. Those that
# time the machine itself (stamp spacing, a recorder's losses at a paced rate) run alone (RUN_SERIAL, end of file).
set_tests_properties(integration.pipeline integration.lockstep integration.logplayer integration.gyro_pty integration.gyro_burst
                     integration.encoders_devices integration.qtm_rt integration.mocap_files integration.hostile_input
                     integration.fuzzed_bus integration.clock_offset integration.estimator_resume PROPERTIES RESOURCE_LOCK mocart_session)
# The simulated scene through the live pipeline (docs/scene.md).
add_test(NAME integration.scene COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scene.sh)
set_tests_properties(integration.scene PROPERTIES LABELS integration TIMEOUT 300 RESOURCE_LOCK mocart_session
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# The recorder's tests use the benchmark's paced publisher (bench/bench_publisher.cpp).
if(MOCART_BUILD_BENCH)
  foreach(_t recorder recorder_restart recorder_split recorder_diskfull)
    add_test(NAME integration.${_t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${_t}.sh)
    set_tests_properties(integration.${_t} PROPERTIES LABELS integration TIMEOUT 120 RESOURCE_LOCK mocart_session ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
  endforeach()
  # The recorder's real-time threads: needs SCHED_RR (root or CAP_SYS_NICE), Skipped without it.
  add_test(NAME integration.recorder.realtime COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/recorder.sh realtime)
  set_tests_properties(integration.recorder.realtime PROPERTIES LABELS integration TIMEOUT 60 RESOURCE_LOCK mocart_session
                       ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
  list(APPEND MOCART_IT_CAN_SKIP integration.recorder_diskfull integration.recorder.realtime)
  list(APPEND MOCART_IT_ALONE integration.recorder integration.recorder_restart integration.recorder_split
       integration.recorder_diskfull integration.recorder.realtime)
endif()
# A cart of two computers: network namespaces joined by a veth pair, one supervisord each (mocart-cart, docs/cart.md).
foreach(_t cart_crash cart_loss)
  add_test(NAME integration.${_t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${_t}.sh)
  set_tests_properties(integration.${_t} PROPERTIES LABELS integration TIMEOUT 180 RESOURCE_LOCK mocart_session
                       ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
endforeach()
# A process that cannot start is held back by its respawner, not restarted forever (one supervisord, ~6 s).
add_test(NAME integration.cart_holdback COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cart_holdback.sh)
set_tests_properties(integration.cart_holdback PROPERTIES LABELS integration TIMEOUT 60 RESOURCE_LOCK mocart_session
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# The cart file's checks and the supervisord configuration made from it (Python, tools/cart).
add_test(NAME unit.cart_file COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python -m unittest -v test_cartfile
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/unit)
set_tests_properties(unit.cart_file PROPERTIES LABELS tools ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/tools/cart")
# C3D files of every processor type: SGI/MIPS and DEC fixtures made from the Intel Qualisys file by an independent
# writer, checked by the pure-Python c3d reader, read by mocart exactly as the Intel file (and replayed on the bus).
# The Vicon walk of ../shared/data through the same checks: integration.c3d_processors.walk (Skipped without it).
add_test(NAME integration.c3d_processors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/c3d_processors.sh)
add_test(NAME integration.c3d_processors.walk COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/c3d_processors.sh walk)
set_tests_properties(integration.c3d_processors integration.c3d_processors.walk PROPERTIES LABELS integration
                     TIMEOUT 300 RESOURCE_LOCK mocart_session ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# The C3D format's own sample files (../shared/data/c3d/c3d_org: Intel and SGI/MIPS, labels beyond POINT:USED) read by
# mocart-c3d, mocart-import and mocart-mocap as the independent c3d reader reads them; the export read back.
add_test(NAME integration.c3d_org COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/c3d_org.sh)
set_tests_properties(integration.c3d_org PROPERTIES LABELS integration TIMEOUT 180 RESOURCE_LOCK mocart_session
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# The OpenSim TRC of ../shared/data replayed live (mocap_files.sh's part that needs that folder).
add_test(NAME integration.mocap_files.trc COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mocap_files.sh trc)
set_tests_properties(integration.mocap_files.trc PROPERTIES LABELS integration TIMEOUT 120 RESOURCE_LOCK mocart_session
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# C3D files of every layout the format allows (locked and shuffled records, sections moved, gaps, POINT:USED below the
# labels, 66,001 frames), made from real Intel files by an independent writer (c3d_variants.py) in three byte orders,
# read by mocart-c3d and mocart-import as the independent c3d reader reads them; .shared: ../shared/data's samples.
add_test(NAME integration.c3d_variants COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/c3d_variants.sh)
add_test(NAME integration.c3d_variants.long COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/c3d_variants.sh long)
add_test(NAME integration.c3d_variants.shared COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/c3d_variants.sh shared)
set_tests_properties(integration.c3d_variants integration.c3d_variants.long integration.c3d_variants.shared PROPERTIES
                     LABELS integration TIMEOUT 300 RESOURCE_LOCK mocart_session
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# Progress lines (mocart/progress.hpp, scripts/progress.sh) and the report linking every figure; logs with junk between
# their messages through every tool that reads logs (docs/tools.md, "Damaged logs").
foreach(_t progress report_figures junk_logs)
  add_test(NAME integration.${_t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${_t}.sh)
  set_tests_properties(integration.${_t} PROPERTIES LABELS integration TIMEOUT 120 ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
endforeach()
# mocart-top (tools/top): its logic fed made-up messages (Python), and the tool in a pseudo-terminal (tmux) against a
# live simulated session, with a driver killed.
add_test(NAME unit.top COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python -m unittest -v test_top
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/unit)
set_tests_properties(unit.top PROPERTIES LABELS tools
                     ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/tools/top:${CMAKE_SOURCE_DIR}/tools/pylib:${CMAKE_BINARY_DIR}/lcmtypes/gen")
add_test(NAME integration.top COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/top.sh)
set_tests_properties(integration.top PROPERTIES LABELS integration TIMEOUT 120 RESOURCE_LOCK mocart_session
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# mocart-view (tools/view): its logic with a stand-in for rerun (Python), and the tool against a live simulated session
# in headless Chromium (Playwright), with a driver killed, and its recording read back with rerun's own reader.
add_test(NAME unit.view COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python -m unittest -v test_view
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/unit)
set_tests_properties(unit.view PROPERTIES LABELS tools
                     ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/tools/view:${CMAKE_SOURCE_DIR}/tools/top:${CMAKE_SOURCE_DIR}/tools/pylib:${CMAKE_BINARY_DIR}/lcmtypes/gen")
# The Python marker reader every Python tool reads MOCAP and MARKERS_WORLD* through, of either form
# (tools/pylib/mocart_markers.py): messages built with the generated types, and a log written with lcm.EventLog.
add_test(NAME unit.markers_py COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python -m unittest -v test_markers
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/unit)
set_tests_properties(unit.markers_py PROPERTIES LABELS tools
                     ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/tools/pylib:${CMAKE_BINARY_DIR}/lcmtypes/gen")
# The Python reader of the logs' chunks (tools/pylib/mocart_log.py, mocart_bus.py) against the C++ writer.
add_test(NAME unit.log_chunk_py COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python -m unittest -v test_log_chunk
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/unit)
set_tests_properties(unit.log_chunk_py PROPERTIES LABELS tools
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin;PYTHONPATH=${CMAKE_SOURCE_DIR}/tools/pylib:${CMAKE_BINARY_DIR}/lcmtypes/gen")
add_test(NAME integration.view COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/view.sh)
set_tests_properties(integration.view PROPERTIES LABELS integration TIMEOUT 240 RESOURCE_LOCK mocart_session
                     SKIP_RETURN_CODE 77 ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# Foreign logs in (H-FOREIGN): a ROS 1 bag, C3D walks and an unknown LCM log through mocart-import, -offline, -eval.
# Three tests: the committed files (always), the Husky bag (needs rosbags in .venv), the files of ../shared/data.
add_test(NAME integration.foreign_logs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/foreign_logs.sh)
add_test(NAME integration.foreign_logs.bag COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/foreign_logs.sh bag)
add_test(NAME integration.foreign_logs.shared COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/foreign_logs.sh shared)
set_tests_properties(integration.foreign_logs integration.foreign_logs.bag integration.foreign_logs.shared PROPERTIES
                     LABELS integration TIMEOUT 120 ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# mocart-export's files read back by the readers users run (ezc3d, c3d, OpenSim, evo: the venv's pinned packages).
add_test(NAME integration.export_readers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/export_readers.sh)
set_tests_properties(integration.export_readers PROPERTIES LABELS integration TIMEOUT 120
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# mocart-eval's gait section on a simulated walk (docs/gait.md).
add_test(NAME integration.gait_report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gait_report.sh)
set_tests_properties(integration.gait_report PROPERTIES LABELS integration TIMEOUT 120
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# The real closed loop: the MBot square against OptiTrack, closed path and consistency (../shared/data).
add_test(NAME integration.real_loop COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/real_loop.sh)
set_tests_properties(integration.real_loop PROPERTIES LABELS integration TIMEOUT 120
                     ENVIRONMENT "MOCART_BIN=${CMAKE_BINARY_DIR}/bin")
# The tests that can skip (each exits 77 only through lib.sh's `skip`, saying why): Skipped in ctest, not Passed.
list(APPEND MOCART_IT_CAN_SKIP integration.cart_crash integration.cart_loss integration.c3d_processors.walk integration.c3d_org
     integration.c3d_variants.shared
     integration.mocap_files.trc integration.foreign_logs.bag integration.foreign_logs.shared integration.real_loop)
set_tests_properties(${MOCART_IT_CAN_SKIP} PROPERTIES SKIP_RETURN_CODE 77)
# The tests that time the machine itself: alone, nothing else running (their figures are the machine's, not a share):
# the gyro's stamps against their receive times (gyro_pty, gyro_burst) and the clock offsets (clock_offset).
list(APPEND MOCART_IT_ALONE integration.gyro_burst integration.gyro_pty integration.clock_offset)
set_tests_properties(${MOCART_IT_ALONE} PROPERTIES RUN_SERIAL TRUE)
# Of them, those whose checks are milliseconds of this machine (stamps against receive times, clock offsets, a
# restart's time to its first message) carry the label `timed`: scripts/run_tests.sh runs them after the sanitized
# build, with nothing of its own beside them (that build, even at nice 19, put restarts at 110-140 ms).
set_tests_properties(integration.gyro_burst integration.gyro_pty integration.clock_offset integration.cart_crash
                     PROPERTIES LABELS "integration;timed" RUN_SERIAL TRUE)
# Scheduling on a fresh build (no timings of an earlier run yet): the sessions first, so that their one-at-a-time
# chain runs beside the unit tests instead of after them.
get_property(_it_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${_it_tests} PROPERTIES COST 100)
