#!/usr/bin/env bash
# The foot-referenced methods' forward error (Eq. 6) on simulated straight walks and runs, through the offline tool:
#   scripts/measure_foot.sh [--sim straight_20m] [--seeds 1001-1020] [--out DIR] [--config F.yaml]
# Defaults: the main job's 20 x straight_20m, seeds 1001-1020. Prints mocart-eval's summary (foot_raw, foot,
# foot_smoothed: mean absolute forward error) and keeps the logs in DIR (default build/measure_foot).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SIM=straight_20m; SEEDS=1001-1020; OUT="$ROOT/build/measure_foot"; CONFIG=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --sim) SIM="$2"; shift 2;;
    --seeds) SEEDS="$2"; shift 2;;
    --out) OUT="$(realpath -m "$2")"; shift 2;;
    --config) CONFIG=(--config "$(realpath "$2")"); shift 2;;
    -h|--help) sed -n '2,5p' "$0"; exit 0;;
    *) echo "measure_foot: unknown option '$1'" >&2; exit 2;;
  esac
done
BIN="$ROOT/build/bin"
first=${SEEDS%-*}; last=${SEEDS#*-}
rm -rf "$OUT"; mkdir -p "$OUT"
export BIN OUT SIM
source "$ROOT/scripts/progress.sh"
# shellcheck disable=SC2016
seq "$first" "$last" | xargs -P 2 -I{} bash -c '
  set -e
  raw="$OUT/$SIM-{}.lcmlog"
  "$BIN/mocart-simlog" --sim "$SIM" --seed {} -o "$raw" 2>/dev/null
  "$BIN/mocart-offline" "$raw" -o "${raw%.lcmlog}-est.lcmlog" '"${CONFIG[*]}"' > "${raw%.lcmlog}.offline.out" 2>&1
  echo "$SIM seed {}"
' | progress_count measure_foot $((last - first + 1)) >&2  # progress on stderr: stdout is the table
"$BIN/mocart-eval" "$OUT"/*-est.lcmlog --report "$OUT/report" 2> "$OUT/eval.out"
# Every method's row (abs and signed forward error) from the report.
sed -n '/^## Every method, by group/,/^$/p;/^| group |/,/^$/p' "$OUT/report/report.md" | awk '!seen[$0]++'
