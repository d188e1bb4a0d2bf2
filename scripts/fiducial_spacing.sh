#!/usr/bin/env bash
# Fiducials: position error along the path against fiducial spacing (docs/fiducials.md). For each spacing (none,
# 40, 20, 10, 5 m) mocart-scene lays out the fiducials along each path, mocart-simlog simulates it per seed with the
# scene's session file, mocart-offline estimates with the same file (the survey: the fused filter's fixes) and
# scripts/fiducial_spacing.py measures the error along the path of gyro, fused and fused_smoothed against
# GROUND_TRUTH; one more set with a knocked fiducial (mocart-scene --misplace) shows it gated. Writes DIR/fiducials.md
# (a report section) and DIR/fiducial_spacing.png.
#   scripts/fiducial_spacing.sh [--config BASE.yaml] [--out DIR] [--seeds "2001 2002 2003"]
#                               [--spacings "none 40 20 10 5"] [--sims "rectangle_cw rectangle_ccw"]
#                               [--misplace FID_03_A:0.3,0.0]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/bin"
PY="$ROOT/.venv/bin/python"
[[ -x $PY ]] || PY=python3
BASE="" OUT="$ROOT/build/fiducial_spacing" SEEDS="2001 2002 2003" SPACINGS="none 40 20 10 5"
SIMS="rectangle_cw rectangle_ccw" MISPLACE="FID_03_A:0.3,0.0"
CMD="scripts/fiducial_spacing.sh$(printf " %q" "$@")"
while (($#)); do
  case "$1" in
    --config) BASE="$(realpath "$2")"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --seeds) SEEDS="$2"; shift 2 ;;
    --spacings) SPACINGS="$2"; shift 2 ;;
    --sims) SIMS="$2"; shift 2 ;;
    --misplace) MISPLACE="$2"; shift 2 ;;
    *) echo "fiducial_spacing.sh: unknown argument '$1' (see the header)" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT/scenes"
OUT="$(realpath "$OUT")"
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
source "$ROOT/scripts/progress.sh"

# The scenes: one per spacing and path (the layout follows the path), and the knocked one at 20 m.
# Each job line: LABEL SIM SEED CONFIG ("-" = none).
JOBS="$TMP/jobs"
: > "$JOBS"
for sim in $SIMS; do
  for sp in $SPACINGS; do
    if [[ $sp == none ]]; then
      label=none cfg="${BASE:--}"
    else
      label="s$sp" cfg="$OUT/scenes/$label-$sim/session.yaml"
      "$BIN/mocart-scene" --sim "$sim" --every "$sp" ${BASE:+--config "$BASE"} -o "$OUT/scenes/$label-$sim" \
        > "$OUT/scenes/$label-$sim.log" 2>&1 || { cat "$OUT/scenes/$label-$sim.log" >&2; exit 1; }
    fi
    for seed in $SEEDS; do echo "$label $sim $seed $cfg" >> "$JOBS"; done
  done
  if [[ -n $MISPLACE ]]; then
    label="knocked_s20" cfg="$OUT/scenes/$label-$sim/session.yaml"
    "$BIN/mocart-scene" --sim "$sim" --every 20 --misplace "$MISPLACE" ${BASE:+--config "$BASE"} \
      -o "$OUT/scenes/$label-$sim" > "$OUT/scenes/$label-$sim.log" 2>&1 ||
      { cat "$OUT/scenes/$label-$sim.log" >&2; exit 1; }
    for seed in $SEEDS; do echo "$label $sim $seed $cfg" >> "$JOBS"; done
  fi
done
TOTAL=$(wc -l < "$JOBS")
export BIN TMP OUT PY ROOT
xargs -P 2 -L 1 bash -c '
  set -e
  label=$0 sim=$1 seed=$2 cfg=$3
  c=(); [[ $cfg != - ]] && c=(--config "$cfg")
  w="$TMP/$label-$sim-$seed"
  mkdir -p "$OUT/$label"
  "$BIN/mocart-simlog" --sim "$sim" --seed "$seed" "${c[@]}" -o "$w.raw" 2>/dev/null
  "$BIN/mocart-offline" "${c[@]}" "$w.raw" -o "$w-est.lcmlog" > "$w.offline.log" 2>&1
  "$BIN/mocart-export" "$w-est.lcmlog" -o "$w-exp" --formats csv > /dev/null 2>&1
  "$PY" "$ROOT/scripts/fiducial_spacing.py" run "$w-exp" "$w.offline.log" "$OUT/$label/$sim-$seed.json"
  rm -rf "$w.raw" "$w-est.lcmlog" "$w-exp"
  echo "$label $sim seed $seed"' < "$JOBS" | progress_count fiducial_spacing "$TOTAL"
"$PY" "$ROOT/scripts/fiducial_spacing.py" report "$OUT" "$CMD"
echo "[fiducial_spacing] $OUT/fiducials.md, $OUT/fiducial_spacing.png"
