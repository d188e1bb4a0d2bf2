#!/usr/bin/env bash
# The protocol's 10 loops (rectangle_cw 2001-2005, rectangle_ccw 3001-3005) simulated with error models the estimator
# was not told about, processed with the estimator's shipped defaults (nominal) and with a calibrated session file
# made on the default models (--config): is the fused filter still at least as good as the gyro method, and is its
# covariance still consistent? (docs/fused.md, "Under model mismatch").
#   scripts/mismatch.sh --config calibrated.yaml --out DIR
# Variants (the simulated truth only; the estimator keeps its defaults or the calibration):
#   noise_x0.5, noise_x2  every random error model at half / twice its default s.d.: the wheels' rolling noise and
#                         turn scrubbing, the gyro's angle random walk, bias random walk and turn-on bias spread, the
#                         heel-strike slip's step-to-step spread
#   scale                 scale errors the calibration did not see: the gyro reads 1.0 % high (default 0.4 %), both
#                         wheels 0.5 % larger than the default model's
# Writes DIR/<variant>/ (sim.yaml, the logs' evaluation: report.md, summary.json) and DIR/mismatch.md, the table
# (scripts/mismatch_table.py), which is also printed. Exit 1 if a run fails.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${MOCART_BIN:-$ROOT/build/bin}"
CFG="" OUT=""
while (($#)); do
  case "$1" in
    --config) CFG="$(realpath "$2")"; shift 2 ;;
    --out) OUT="$(realpath -m "$2")"; shift 2 ;;
    *) echo "usage: $0 --config calibrated.yaml --out DIR" >&2; exit 2 ;;
  esac
done
[[ -n "$CFG" && -n "$OUT" ]] || { echo "usage: $0 --config calibrated.yaml --out DIR" >&2; exit 2; }
source "$ROOT/scripts/progress.sh"
mkdir -p "$OUT"
# The simulated models' defaults, read from config/session.yaml (every key with its default), scaled per variant.
write_sim() {  # $1 file, $2 noise factor, $3 gyro scale error (nan: the default's), $4 wheel diameter offset
  "$ROOT/.venv/bin/python" - "$ROOT/config/session.yaml" "$@" <<'EOF'
import sys, yaml
sim = yaml.safe_load(open(sys.argv[1]))["sim"]
out, k, g, d = sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
e, y, gait = sim["encoders"], sim["gyro"], sim["gait"]
v = {"encoders": {"turn_slip_sd": k * e["turn_slip_sd"], "roll_noise_m_per_sqrt_m": k * e["roll_noise_m_per_sqrt_m"],
                  "left_diameter_error": e["left_diameter_error"] + d,
                  "right_diameter_error": e["right_diameter_error"] + d},
     "gyro": {"angle_random_walk_rad_per_sqrt_s": k * y["angle_random_walk_rad_per_sqrt_s"],
              "bias_walk_radps_per_sqrt_s": k * y["bias_walk_radps_per_sqrt_s"],
              "bias_sd_radps": k * y["bias_sd_radps"], "scale_error": y["scale_error"] if g != g else g},
     "gait": {"slip_sd_m": k * gait["slip_sd_m"]}}
v = {s: {key: round(x, 12) for key, x in keys.items()} for s, keys in v.items()}  # 0.0045, not 0.0045000000000000005
yaml.safe_dump({"sim": v}, open(out, "w"), default_flow_style=False)
EOF
}
VARIANTS=(noise_x0.5 noise_x2 scale)
for v in "${VARIANTS[@]}"; do
  mkdir -p "$OUT/$v"
  case "$v" in
    noise_x0.5) write_sim "$OUT/$v/sim.yaml" 0.5 nan 0 ;;
    noise_x2) write_sim "$OUT/$v/sim.yaml" 2 nan 0 ;;
    scale) write_sim "$OUT/$v/sim.yaml" 1 0.010 0.005 ;;
  esac
done
export BIN OUT CFG
for v in "${VARIANTS[@]}"; do
  for s in 2001 2002 2003 2004 2005; do echo "$v rectangle_cw $s"; done
  for s in 3001 3002 3003 3004 3005; do echo "$v rectangle_ccw $s"; done
done | xargs -P 2 -L 1 bash -c '
  set -e
  d="$OUT/$0"; raw="$d/$1-$2.raw"
  "$BIN/mocart-simlog" --sim "$1" --seed "$2" --config "$d/sim.yaml" -o "$raw" 2>/dev/null
  "$BIN/mocart-offline" "$raw" -o "$d/$1-$2-est.lcmlog" > "$d/$1-$2.offline.out" 2>&1
  "$BIN/mocart-offline" "$raw" -o "$d/$1-$2-cal.lcmlog" --config "$CFG" > "$d/$1-$2.cal.out" 2>&1
  echo "$0 $1 seed $2"' | progress_count mismatch $((10 * ${#VARIANTS[@]})) >&2
for v in "${VARIANTS[@]}"; do
  "$BIN/mocart-eval" --no-gait --no-vibration --title "mocart: the protocol's loops, simulated models $v" \
    "$OUT/$v"/*-est.lcmlog --calibrated "$OUT/$v"/*-cal.lcmlog --report "$OUT/$v" > "$OUT/$v/eval.txt" 2> "$OUT/$v/eval.err"
  rm -f "$OUT/$v"/*.lcmlog "$OUT/$v"/*.raw  # the outputs and the inputs they name (LOG_SOURCE)
done
"$ROOT/.venv/bin/python" "$ROOT/scripts/mismatch_table.py" "$OUT" "${VARIANTS[@]}" | tee "$OUT/mismatch.md"
