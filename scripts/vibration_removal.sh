#!/usr/bin/env bash
# The cameras' shake removed (docs/vibration_removal.md), measured in simulation: a scene with fiducial clusters
# (references) and unsurveyed check markers STILL_kk along the path, one session, mocart-offline with
# estimator.vibration.enabled true and false, then the check markers' high-pass s.d. (raw, live, offline; still and
# moving) and the foot method's speed noise (scripts/vibration_removal.py):
#   scripts/vibration_removal.sh [--sim rectangle_cw] [--every 10] [--seed 1] [--out DIR]
# Defaults: rectangle_cw, a location every 10 m, seed 1, DIR build/vibration_removal. Prints the figures' lines.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SIM=rectangle_cw; EVERY=10; SEED=1; OUT="$ROOT/build/vibration_removal"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --sim) SIM="$2"; shift 2;;
    --every) EVERY="$2"; shift 2;;
    --seed) SEED="$2"; shift 2;;
    --out) OUT="$(realpath -m "$2")"; shift 2;;
    -h|--help) sed -n '2,7p' "$0"; exit 0;;
    *) echo "vibration_removal: unknown option '$1'" >&2; exit 2;;
  esac
done
BIN="$ROOT/build/bin"
source "$ROOT/scripts/progress.sh"
rm -rf "$OUT"; mkdir -p "$OUT"
{
  "$BIN/mocart-scene" --sim "$SIM" --every "$EVERY" -o "$OUT/scene" > "$OUT/scene.out"
  echo "scene"
  # The same session with the removal off: the session file plus estimator.vibration.enabled false.
  "$ROOT/.venv/bin/python" - "$OUT/scene/session.yaml" "$OUT/scene/session_off.yaml" <<'PY'
import sys, yaml
c = yaml.safe_load(open(sys.argv[1])) or {}
c.setdefault("estimator", {}).setdefault("vibration", {})["enabled"] = False
yaml.safe_dump(c, open(sys.argv[2], "w"))
PY
  "$BIN/mocart-simlog" --sim "$SIM" --seed "$SEED" --config "$OUT/scene/session.yaml" -o "$OUT/sim.lcmlog" 2> "$OUT/simlog.out"
  echo "simlog"
  "$BIN/mocart-offline" "$OUT/sim.lcmlog" -o "$OUT/on.lcmlog" --config "$OUT/scene/session.yaml" > "$OUT/on.out" 2>&1
  echo "offline, removal on"
  "$BIN/mocart-offline" "$OUT/sim.lcmlog" -o "$OUT/off.lcmlog" --config "$OUT/scene/session_off.yaml" > "$OUT/off.out" 2>&1
  echo "offline, removal off"
  PYTHONPATH="$ROOT/build/lcmtypes/gen" "$ROOT/.venv/bin/python" "$ROOT/scripts/vibration_removal.py" \
    "$OUT/on.lcmlog" "$OUT/off.lcmlog" > "$OUT/figures.txt"
  echo "figures"
} | progress_count vibration_removal 5 >&2
cat "$OUT/figures.txt"
