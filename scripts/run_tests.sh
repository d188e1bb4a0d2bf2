#!/usr/bin/env bash
# The tests: set-up, incremental build, then every test (unit, integration in private network namespaces,
# regression, replay of the fuzz seeds and regressions) through ctest; then the unit tests again under ASan+UBSan
# (scripts/run_sanitized_unit_tests.sh, built while ctest runs) and a short run of every fuzz target
# (scripts/run_fuzz_ci.sh).
# MOCART_QUICK=1 skips the last two (the ctest run only). Extra arguments go to the first ctest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
t0=$(date +%s)
bash scripts/build.sh
t_build=$(date +%s)
if [[ "${MOCART_QUICK:-0}" == 1 ]]; then
  ctest --preset default -j2 "$@"
  exit
fi
# The sanitized build runs beside the main ctest at the lowest CPU and I/O priority (CI's wall time): most of the
# ctest run is the integration tests, one at a time, whose sessions are paced by the clock and leave the cores
# mostly idle; anything of theirs that wants a core takes it first. Its own process group (setsid), so a failed
# ctest stops the whole build; its lines are in build/sanitized-build.log.
# The tests labelled `timed` (milliseconds of this machine: stamps, clock offsets, restarts) wait until that build is
# done and run with nothing of ours beside them.
setsid nice -n 19 ionice -c 3 bash scripts/run_sanitized_unit_tests.sh --build-only > build/sanitized-build.log 2>&1 &
san=$!
trap 'kill -- -"$san" 2>/dev/null || true' EXIT
ctest_rc=0
ctest --preset default -j2 -LE timed "$@" || ctest_rc=$?
t_ctest=$(date +%s)
echo "[sanitized] waiting for the sanitized build (started beside ctest)"
san_rc=0
wait "$san" || san_rc=$?
trap - EXIT
grep -v '^\[sanitized\] [0-9]*/[0-9]* (' build/sanitized-build.log || true
echo "[tests] the timed tests, nothing else running"
ctest --preset default -L timed "$@" || ctest_rc=$?
[[ $ctest_rc == 0 ]] || exit "$ctest_rc"
[[ $san_rc == 0 ]] || exit "$san_rc"
t_san_build=$(date +%s)
bash scripts/run_sanitized_unit_tests.sh --test-only
t_san=$(date +%s)
bash scripts/run_fuzz_ci.sh
t_end=$(date +%s)
# CI's wall time, step by step (README, "The two commands", is written from this line).
echo "[tests] wall time: set-up and build $((t_build - t0)) s, ctest $((t_ctest - t_build)) s, the sanitized build" \
  "and the timed tests after ctest $((t_san_build - t_ctest)) s, sanitized tests $((t_san - t_san_build)) s, fuzzing $((t_end - t_san)) s;" \
  "total $((t_end - t0)) s"
