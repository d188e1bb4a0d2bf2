#!/usr/bin/env bash
# The main job (scripts/run_demo.sh) while one core is kept busy and another process writes large files with fsync
# to the same disk (bench/load.sh): the live session must still lose no message (run_demo.sh fails if one is lost).
#   bench/main_job_under_load.sh [--runs N] [run_demo.sh options]
# Run by hand (not a test); figures in bench/README.md.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs=1
if [[ "${1:-}" == --runs ]]; then runs="$2"; shift 2; fi
OUT="$(mktemp -d /tmp/mocart-loadbench.XXXXXX)"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -f "$OUT/fsync-load.bin"; echo "outputs in $OUT"; }
trap cleanup EXIT
source "$ROOT/bench/load.sh"
start_load "$OUT"
failed=0
for i in $(seq 1 "$runs"); do
  if bash "$ROOT/scripts/run_demo.sh" --out "$OUT/report-$i" "$@" > "$OUT/demo-$i.out" 2>&1; then rc=0; else rc=$?; failed=$((failed + 1)); fi
  echo "run $i (exit $rc): $(grep -E '^\[session\] recorder:' "$OUT/demo-$i.out" | sed 's/.*\] stopped: //; s/;.*//')"
  grep -E '^\[check\]' "$OUT/demo-$i.out" | sed 's/^/  /'
done
echo "$runs run(s) under load, $failed failed"
[[ $failed == 0 ]]
