#!/usr/bin/env bash
# The real closed loop: the MBot 2017 square against OptiTrack (../shared/data/mbot2017, reference only; MANIFEST.md)
# through mocart-import, mocart-calibrate --reference, mocart-offline (nominal geometry and calibrated) and
# mocart-eval: the closed-path correction (RMS along the path and the end error, before and after) and the fused
# filter's consistency (the fraction of the path inside its 2-sigma ellipse), nominal and calibrated
# (docs/real_data.md, "The MBot square: closed path and consistency").
#   scripts/real_loop.sh --data DIR --out DIR
# --data: a folder laid out as ../shared/data (default: $MOCART_SHARED_DATA, else ../shared/data beside the clone).
# Exit 77 (skipped) when the log is absent, 1 if a step fails.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${MOCART_BIN:-$ROOT/build/bin}"
DATA="${MOCART_SHARED_DATA:-$ROOT/../shared/data}" OUT=""
while (($#)); do
  case "$1" in
    --data) DATA="$2"; shift 2 ;;
    --out) OUT="$(realpath -m "$2")"; shift 2 ;;
    *) echo "usage: $0 [--data DIR] --out DIR" >&2; exit 2 ;;
  esac
done
[[ -n "$OUT" ]] || { echo "usage: $0 [--data DIR] --out DIR" >&2; exit 2; }
LOG="$DATA/mbot2017/sweep_drive_square_10mx10m_5cm.log"
[[ -f "$LOG" ]] || { echo "skipped: $LOG is absent"; exit 77; }
mkdir -p "$OUT"
trap 'echo "real_loop: a step failed (its output: $OUT/*.out, $OUT/*.err)" >&2' ERR
"$BIN/mocart-import" "$LOG" -o "$OUT/mbot.lcmlog" --session "$OUT/mbot.yaml" > "$OUT/import.out" 2>&1
"$BIN/mocart-calibrate" --reference "$OUT/mbot.lcmlog" --base "$OUT/mbot.yaml" -o "$OUT/mbot_cal.yaml" \
  > "$OUT/calibration.md" 2> "$OUT/calibrate.err"
"$BIN/mocart-offline" "$OUT/mbot.lcmlog" -o "$OUT/mbot-est.lcmlog" --config "$OUT/mbot.yaml" > "$OUT/offline.out" 2>&1
"$BIN/mocart-offline" "$OUT/mbot.lcmlog" -o "$OUT/mbot-cal.lcmlog" --config "$OUT/mbot_cal.yaml" \
  > "$OUT/offline_cal.out" 2>&1
"$BIN/mocart-eval" --no-gait --no-vibration --title "mocart: the MBot square against OptiTrack" \
  "$OUT/mbot-est.lcmlog" --calibrated "$OUT/mbot-cal.lcmlog" --report "$OUT/report" > "$OUT/eval.txt" 2> "$OUT/eval.err"
echo "closed-path decisions (mocart-offline):"
grep -h "closed path" "$OUT/offline.out" | sed 's/^.*\] /  nominal:    /'
grep -h "closed path" "$OUT/offline_cal.out" | sed 's/^.*\] /  calibrated: /'
sed -n '/^consistency/,/^$/p;/^closed paths/,/^$/p' "$OUT/eval.txt"
