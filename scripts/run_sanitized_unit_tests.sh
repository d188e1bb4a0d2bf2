#!/usr/bin/env bash
# CI's sanitizer step (called by scripts/run_tests.sh): the unit tests (ctest label `unit`: GoogleTest and the
# replay of every fuzz seed and regression input) built with clang-14, ASan and UBSan in the fuzz preset's build
# (build-fuzz/), which also builds the libFuzzer targets for the next step (scripts/run_fuzz_ci.sh): the libraries
# are compiled once for both. Only the libraries' tests and the fuzz binaries and what they link are built, not the
# tools (the preset's MOCART_UNIT_SCOPE=libraries).
#   run_sanitized_unit_tests.sh [--build-only | --test-only]   (default both; run_tests.sh runs the build beside ctest)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
phase="${1:-all}"
case "$phase" in all|--build-only|--test-only) ;; *) echo "usage: $0 [--build-only | --test-only]" >&2; exit 2;; esac
start=$(date +%s)
build() {
  if [[ ! -f build-fuzz/build.ninja ]]; then
    echo "[sanitized] configuring (cmake --preset fuzz)"
    cmake --preset fuzz > /tmp/mocart-fuzz-configure.log 2>&1 || { cat /tmp/mocart-fuzz-configure.log; exit 1; }
  fi
  echo "[sanitized] building the unit tests and the fuzz targets with ASan + UBSan (clang-14)"
  source scripts/progress.sh
  progress_build sanitized build-fuzz/build.log cmake --build --preset sanitized -j2 || {
    grep -vE '^\[[0-9]+/[0-9]+\] ' build-fuzz/build.log | tail -40
    echo "[sanitized] build FAILED (build-fuzz/build.log)"
    exit 1
  }
  echo "[sanitized] built in $(($(date +%s) - start)) s"
}
[[ $phase == --test-only ]] || build
[[ $phase == --build-only ]] && exit 0
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# The statistical figure tests (each simulates several whole sessions to check a paper-level figure) are left out
# here: they run unsanitized in the main ctest run, and their code paths run under the sanitizers in the shorter
# tests. The tools' tests are not in this build at all (MOCART_UNIT_SCOPE=libraries, tests/unit/CMakeLists.txt).
STATISTICAL='PaperProtocol\.|Fused\.EndErrorOfSimulatedRectangles|Fused\.SmootherIsAtLeastAsAccurateAsTheFilterOnSimulatedRectangles'
STATISTICAL+='|Config\.TheEstimatorsCartDoesNotMoveTheSimulatedTruth|LoopClosure\.ClosedMethodsCutTheErrorAlongSimulatedLoops'
ctest --preset sanitized -j2 -E "$STATISTICAL"
echo "[sanitized] done in $(($(date +%s) - start)) s"
