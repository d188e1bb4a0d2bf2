#!/usr/bin/env bash
# The tests: set-up, incremental build, then every test (unit, integration in private network namespaces,
# regression) through ctest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/build.sh
ctest --preset default -j2 "$@"
