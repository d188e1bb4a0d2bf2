#!/usr/bin/env bash
# The vibration measured as the paper did (docs/vibration.md): a scene with stationary check markers (STILL_kk,
# mocart-scene), one simulated 112 m loop seen through it (mocart-simlog), the estimator and smoother
# (mocart-offline), mocart-eval's vibration section into its own report folder; the section's lines on stdout.
#   scripts/vibration.sh OUT_DIR [--sim rectangle_cw] [--seed 1] [--every 20]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/bin"
OUT="${1:?usage: scripts/vibration.sh OUT_DIR [--sim S] [--seed N] [--every M]}"; shift
SIM=rectangle_cw SEED=1 EVERY=20
while (($#)); do
  case "$1" in
    --sim) SIM="$2"; shift 2 ;;
    --seed) SEED="$2"; shift 2 ;;
    --every) EVERY="$2"; shift 2 ;;
    *) echo "scripts/vibration.sh: unknown option $1 (expected --sim, --seed, --every)" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT"
OUT="$(realpath "$OUT")"
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
source "$ROOT/scripts/progress.sh"
{
  "$BIN/mocart-scene" --sim "$SIM" --every "$EVERY" -o "$OUT/scene" >"$TMP/scene.out" 2>&1
  echo "scene"
  "$BIN/mocart-simlog" --sim "$SIM" --seed "$SEED" --config "$OUT/scene/session.yaml" -o "$TMP/raw.lcmlog" 2>/dev/null
  echo "simlog"
  "$BIN/mocart-offline" --config "$OUT/scene/session.yaml" "$TMP/raw.lcmlog" -o "$OUT/$SIM-$SEED.lcmlog" >/dev/null 2>&1
  echo "offline"
  "$BIN/mocart-eval" --no-gait --live "$OUT/$SIM-$SEED.lcmlog" --report "$OUT/report" \
    --title "mocart: vibration of stationary markers ($SIM seed $SEED)" >"$TMP/eval.out" 2>"$TMP/eval.err"
  echo "eval"
} | progress_count vibration 4 >&2
sed -n '/^vibration/,/^$/p' "$TMP/eval.out"
echo "report: $OUT/report/report.md (## Vibration), figure $OUT/report/vibration_spectrum_$SIM-$SEED.png"
