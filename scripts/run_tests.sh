#!/usr/bin/env bash
# The tests: set-up, incremental build, then every test (unit, integration in private network namespaces,
# regression, replay of the fuzz seeds and regressions) through ctest; then the unit tests again under ASan+UBSan
# (scripts/run_sanitized_unit_tests.sh) and a short run of every fuzz target (scripts/run_fuzz_ci.sh).
# MOCART_QUICK=1 skips the last two (the ctest run only). Extra arguments go to the first ctest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/build.sh
ctest --preset default -j2 "$@"
if [[ "${MOCART_QUICK:-0}" != 1 ]]; then
  bash scripts/run_sanitized_unit_tests.sh
  bash scripts/run_fuzz_ci.sh
fi
