#!/usr/bin/env bash
# The closed-path correction on the main job's protocol loops (rectangle_cw 2001-2005, rectangle_ccw 3001-3005):
# mocart-offline nominal and, with --config, again with a calibrated session file, then mocart-eval's "Closed paths"
# table (RMS and largest position error along the path before/after the end constraint; docs/closed_path.md).
#   scripts/closed_path.sh [--config calibrated.yaml] [--report DIR]
# --config: the main job's report/calibrated.yaml (mocart-calibrate on other seeds). --report: mocart-eval's report
# (report.md with the section and its figures) into DIR. The main job needs no step of its own: its mocart-eval run
# over the protocol and calibrated logs writes the same section.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/bin"
CFG="" REPORT=""
while (($#)); do
  case "$1" in
    --config) CFG="$(realpath "$2")"; shift 2 ;;
    --report) REPORT="$2"; shift 2 ;;
    *) echo "usage: $0 [--config calibrated.yaml] [--report DIR]" >&2; exit 2 ;;
  esac
done
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
export BIN TMP CFG
source "$ROOT/scripts/progress.sh"
(for s in 2001 2002 2003 2004 2005; do echo "rectangle_cw $s"; done
 for s in 3001 3002 3003 3004 3005; do echo "rectangle_ccw $s"; done) | xargs -P 2 -L 1 bash -c '
  "$BIN/mocart-simlog" --sim "$0" --seed "$1" -o "$TMP/$0-$1.raw" 2>/dev/null
  "$BIN/mocart-offline" "$TMP/$0-$1.raw" -o "$TMP/$0-$1-est.lcmlog" > "$TMP/$0-$1.offline.out" 2>&1
  if [[ -n "$CFG" ]]; then
    "$BIN/mocart-offline" "$TMP/$0-$1.raw" -o "$TMP/$0-$1-cal.lcmlog" --config "$CFG" > /dev/null 2>&1
  fi
  echo "$0 seed $1"' | progress_count closed_path 10 >&2  # progress on stderr: stdout is the table
grep -h "closed path" "$TMP"/rectangle_cw-2001.offline.out | sed 's/^.*\] //' >&2 || true
ARGS=("$TMP"/*-est.lcmlog)
[[ -n "$CFG" ]] && ARGS+=(--calibrated "$TMP"/*-cal.lcmlog)
[[ -n "$REPORT" ]] && ARGS+=(--report "$REPORT")
"$BIN/mocart-eval" --no-gait "${ARGS[@]}" 2>/dev/null | sed -n '/^closed paths/,/^$/p'
