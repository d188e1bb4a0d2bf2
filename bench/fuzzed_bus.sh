#!/usr/bin/env bash
# bench/fuzzed_bus.sh: the bus fuzzer's long run (bench/README.md, "A fuzzed bus"). Run by hand.
#   bench/fuzzed_bus.sh [RATE] [SECONDS]   (default 10000 msg/s for 100 s: a million mutated messages)
# The integration test tests/integration/fuzzed_bus.sh at that rate and length: a live estimator flooded by
# tools/mocart-fuzzbus with mutated copies of another session's messages, then a clean session; prints whether the
# clean session's poses equal a fresh estimator's, and the estimator's log size for the flood.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
MOCART_FUZZ_RATE="${1:-10000}" MOCART_FUZZ_SECONDS="${2:-100}" exec bash "$ROOT/tests/integration/fuzzed_bus.sh"
