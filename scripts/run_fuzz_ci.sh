#!/usr/bin/env bash
# CI's fuzzing step (called by scripts/run_tests.sh): an incremental build of the fuzz preset (clang-14, libFuzzer,
# ASan+UBSan) into build-fuzz/ (nothing is left to build after scripts/run_sanitized_unit_tests.sh), then every fuzz
# target for MOCART_FUZZ_SECONDS (default 5; longer campaigns: scripts/fuzz.sh) through ctest label `fuzz`, two at a time. Each starts from its seed
# corpus and replays its regression inputs first, so a crash that was fixed once fails CI if it comes back. New
# findings land in build-fuzz/fuzz-ci/<target>/crashes/: copy them to tests/fuzz/regressions/<target>/ and fix the
# code (docs/fuzzing.md).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
start=$(date +%s)
secs="${MOCART_FUZZ_SECONDS:-5}"
if [[ ! -f build-fuzz/build.ninja ]]; then
  echo "[fuzz-ci] configuring (cmake --preset fuzz)"
  cmake --preset fuzz -DMOCART_FUZZ_SECONDS="$secs" > /tmp/mocart-fuzz-configure.log 2>&1 ||
    { cat /tmp/mocart-fuzz-configure.log; exit 1; }
else
  cmake -S . -B build-fuzz -DMOCART_FUZZ_SECONDS="$secs" > /dev/null
fi
echo "[fuzz-ci] building the fuzz targets (clang-14)"
source scripts/progress.sh
progress_build fuzz-ci build-fuzz/build.log cmake --build --preset fuzz -j2 || {
  grep -vE '^\[[0-9]+/[0-9]+\] ' build-fuzz/build.log | tail -40; echo "[fuzz-ci] build FAILED (build-fuzz/build.log)"; exit 1; }
built=$(date +%s)
echo "[fuzz-ci] built in $((built - start)) s; fuzzing every target for $secs s"
rm -rf build-fuzz/fuzz-ci
ctest --preset fuzz -j2
echo "[fuzz-ci] done in $(($(date +%s) - start)) s (build $((built - start)) s)"
