#!/usr/bin/env bash
# The main job's closed-loop protocol (rectangle_cw 2001-2005, rectangle_ccw 3001-3005, same error models) through
# mocart-offline with an optional session file, then mocart-eval's table (every method: gyro, fused, fused_smoothed).
#   scripts/fused_protocol.sh [--config calib.yaml]      (docs/fused.md; a calibration: the main job's
#                                                         report/calibrated.yaml, written by mocart-calibrate)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/bin"
CFG=()
if [[ "${1:-}" == "--config" ]]; then CFG=(--config "$(realpath "$2")"); fi
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
export BIN TMP
CFGS="${CFG[*]:-}"; export CFGS
source "$ROOT/scripts/progress.sh"
(for s in 2001 2002 2003 2004 2005; do echo "rectangle_cw $s"; done
 for s in 3001 3002 3003 3004 3005; do echo "rectangle_ccw $s"; done) | xargs -P 2 -L 1 bash -c '
  "$BIN/mocart-simlog" --sim "$0" --seed "$1" -o "$TMP/$0-$1.raw" 2>/dev/null
  # shellcheck disable=SC2086
  "$BIN/mocart-offline" $CFGS "$TMP/$0-$1.raw" -o "$TMP/$0-$1-est.lcmlog" >/dev/null 2>&1
  echo "$0 seed $1"' | progress_count fused_protocol 10 >&2  # progress on stderr: stdout is the table
"$BIN/mocart-eval" "$TMP"/*-est.lcmlog 2>/dev/null | grep -E "metric|Return|heading"
