#!/usr/bin/env bash
# CI's sanitizer step (called by scripts/run_tests.sh): the unit tests (ctest label `unit`: GoogleTest and the
# replay of every fuzz seed and regression input) built with the debug preset (ASan + UBSan) into build-debug/.
# Only the test binaries and what they link are built, not the tools.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
start=$(date +%s)
if [[ ! -f build-debug/build.ninja ]]; then
  echo "[sanitized] configuring (cmake --preset debug)"
  cmake --preset debug > /tmp/mocart-debug-configure.log 2>&1 || { cat /tmp/mocart-debug-configure.log; exit 1; }
fi
echo "[sanitized] building the unit tests with ASan + UBSan"
source scripts/progress.sh
progress_build sanitized build-debug/build.log cmake --build build-debug --target mocart_unit -j2 || {
  grep -vE '^\[[0-9]+/[0-9]+\] ' build-debug/build.log | tail -40; echo "[sanitized] build FAILED (build-debug/build.log)"; exit 1; }
built=$(date +%s)
echo "[sanitized] built in $((built - start)) s"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# The statistical figure tests (each simulates tens of whole sessions to check a paper-level figure) are left out
# here: they run unsanitized in the main ctest run, their code paths run under the sanitizers in the shorter tests,
# and under ASan they took 3 of this step's 3.7 minutes.
STATISTICAL='PaperProtocol\.|Fused\.EndErrorOfSimulatedRectangles|Fused\.SmootherIsAtLeastAsAccurateAsTheFilterOnSimulatedRectangles'
STATISTICAL+='|ProtocolStats\.EveryStatisticHasEverySession|Config\.TheEstimatorsCartDoesNotMoveTheSimulatedTruth'
STATISTICAL+='|ToolsEval\.CalibratedLogsGetTheirOwnColumn'
ctest --preset debug -j2 -E "$STATISTICAL"
echo "[sanitized] done in $(($(date +%s) - start)) s"
