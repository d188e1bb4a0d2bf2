#!/usr/bin/env bash
# Given logs from outside mocart (the Husky ROS 1 bag copied into tests/data, BSD-3; the Qualisys C3D walk in
# tests/data, MIT; walk.c3d from ../shared/data when present; an LCM log of channels nobody here knows), when each goes
# mocart-import -> mocart-offline -> mocart-eval, then the Husky session scores every valid method against the GPS
# (end and path RMS error, the odometry re-integrated to its own figures), the C3D walks' apparent cart motion equals
# mocart-eval's in-process real-data figure, and the unknown log is listed and refused (exit 3). No bus: no netns.
# Three ctest tests, each run whole or skipped whole (every part is a foreign log of its own; none is the others'
# point, and each needs something the others do not):
#   foreign_logs.sh         integration.foreign_logs         the committed Qualisys C3D, a bag refused by a python
#                                                            without rosbags, the unknown LCM log: always runnable
#   foreign_logs.sh bag     integration.foreign_logs.bag     the Husky bag: needs rosbags in .venv (else Skipped)
#   foreign_logs.sh shared  integration.foreign_logs.shared  walk.c3d and the treadmill TRC of ../shared/data
#                                                            (reference only: Skipped when the folder is absent)
source "$(dirname "$0")/lib.sh"
PY="$ROOT/.venv/bin/python"
PART="${1:-committed}"
[[ "$PART" == committed || "$PART" == bag || "$PART" == shared ]] || fail "unknown part '$PART' (committed, bag or shared)"
json() {  # summary.json python-expression -> value
  "$PY" -c "import json,sys; s=json.load(open(sys.argv[1])); print($2)" "$1"
}
near() {  # value expected tolerance what
  awk -v v="$1" -v e="$2" -v t="$3" 'BEGIN { d = v - e; if (d < 0) d = -d; exit !(d <= t) }' ||
    fail "$4: $1, expected $2 +- $3"
}

# 1. The Husky bag (395 s, 16806 messages).
BAG="$ROOT/tests/data/husky/test1.bag"
if [[ "$PART" == bag ]]; then
  "$PY" -c "import rosbags" 2> /dev/null ||
    skip "the rosbags library is not installed in .venv (scripts/requirements.txt pins rosbags 0.11.9): no bag test"
  "$BIN/mocart-import" "$BAG" -o husky.lcmlog --session husky.yaml 2> import.txt || { cat import.txt; fail "bag import"; }
  for ch in "ENCODERS 3952" "GYRO 11865" "GROUND_TRUTH 989"; do
    set -- $ch; [[ "$(count husky.lcmlog "$1")" == "$2" ]] || fail "husky: $1 $(count husky.lcmlog "$1"), expected $2"
  done
  grep -q "imported /imu/data sensor_msgs/msg/Imu 11865" import.txt || { cat import.txt; fail "topic list"; }
  "$BIN/mocart-offline" husky.lcmlog -o est.lcmlog --config husky.yaml 2> offline.txt || { cat offline.txt; fail "offline"; }
  "$BIN/mocart-eval" est.lcmlog --report rep > eval.txt 2>&1 || { cat eval.txt; fail "eval"; }
  S=rep/summary.json
  M='s["protocol_sessions"][0]["methods"]'
  # The odometry method re-integrates the robot's odometry: its path length (358.797 m) and the GPS's.
  near "$(json $S "$M['odom']['end_distance_m']")" 358.79 0.02 "odom distance (the odometry's path 358.797 m)"
  near "$(json $S "s['protocol_sessions'][0]['true_length_m']")" 357.0 1.0 "GPS path length (fixes 2 s apart)"
  [[ "$(json $S "s['protocol_sessions'][0]['truth_has_heading']")" == False ]] || fail "GPS reference has a heading?"
  # Against the GPS, each path rotated about the start onto it (no heading in the reference).
  near "$(json $S "$M['odom']['rms_position_err_m']")" 8.36 0.1 "odom path RMS error vs GPS"
  near "$(json $S "abs(complex($M['odom']['end_err_x_m'], $M['odom']['end_err_y_m']))")" 17.47 0.1 "odom end error"
  near "$(json $S "$M['odom']['rotation_deg']")" 116.2 0.5 "odom start heading implied (ENU)"
  # The fused filter with its conservative noise figures, encoder heading scale state (10.81 m before them).
  near "$(json $S "$M['fused']['rms_position_err_m']")" 10.43 0.2 "fused path RMS error vs GPS"
  near "$(json $S "abs(complex($M['fused']['end_err_x_m'], $M['fused']['end_err_y_m']))")" 16.93 0.2 "fused end error"
  # The gyro method needs a standstill at the start for its bias; the bag starts moving (0.18 m/s): never valid.
  [[ "$(json $S "$M['gyro']['valid']")" == False ]] || fail "gyro method valid without a start standstill"
  grep -q "gyro           no valid pose" eval.txt || { cat eval.txt; fail "eval does not say the gyro method has no pose"; }
  # From the standstill at 236.6-246.2 s (--from-s 236): the gyro method has its bias and is scored (130 m).
  "$BIN/mocart-import" "$BAG" -o h2.lcmlog --session h2.yaml --from-s 236 2> import2.txt || { cat import2.txt; fail "--from-s"; }
  grep -q "before --from-s 236 s: 10034 messages left out" import2.txt || { cat import2.txt; fail "--from-s count"; }
  "$BIN/mocart-offline" h2.lcmlog -o est2.lcmlog --config h2.yaml 2> /dev/null || fail "offline --from-s"
  "$BIN/mocart-eval" est2.lcmlog --report rep2 > /dev/null 2>&1 || fail "eval --from-s"
  S2=rep2/summary.json
  near "$(json $S2 "$M['odom']['end_distance_m']")" 129.99 0.02 "odom distance from 236 s"
  near "$(json $S2 "$M['gyro']['rms_position_err_m']")" 2.29 0.1 "gyro path RMS error vs GPS from 236 s"
  near "$(json $S2 "abs(complex($M['gyro']['end_err_x_m'], $M['gyro']['end_err_y_m']))")" 6.38 0.1 "gyro end error from 236 s"
  near "$(json $S2 "$M['odom']['rms_position_err_m']")" 2.69 0.1 "odom path RMS error vs GPS from 236 s"
  pass "Husky bag: 3952 odometry, 11865 IMU, 989 GPS imported; odom 358.79 m, vs GPS end $(json $S "round(abs(complex($M['odom']['end_err_x_m'], $M['odom']['end_err_y_m'])),2)") m, RMS $(json $S "round($M['odom']['rms_position_err_m'],2)") m; from the 236 s standstill gyro RMS $(json $S2 "round($M['gyro']['rms_position_err_m'],2)") m vs odom $(json $S2 "round($M['odom']['rms_position_err_m'],2)") m"
  exit 0
fi

# 2. C3D walks with the cart still: the log path agrees with mocart-eval's in-process real-data figures.
c3d_agrees() {  # file dataset-name-in-real-data
  local f="$1" name="$2" stem; stem="$(basename "$f" .c3d)"
  "$BIN/mocart-import" "$f" -o "$stem.lcmlog" --session "$stem.yaml" --still 2> "$stem.import" || { cat "$stem.import"; fail "import $f"; }
  "$BIN/mocart-offline" "$stem.lcmlog" -o "${stem}_est.lcmlog" --config "$stem.yaml" 2> /dev/null || fail "offline $f"
  "$BIN/mocart-eval" "${stem}_est.lcmlog" --report "rep_$stem" > /dev/null 2>&1 || fail "eval $f"
  for m in foot_raw foot foot_smoothed; do
    local logd ref
    logd="$(json "rep_$stem/summary.json" "s['protocol_sessions'][0]['methods']['$m']['end_distance_m']")"
    ref="$(json real/summary.json "[f['value'] for sec in s['real_data'] for f in sec['figures'] if f['dataset'] == '$name' and f['method'] == '$m' and 'apparent' in f['metric']][0]")"
    near "$logd" "$ref" 0.0005 "$name $m apparent motion, log path vs in-process"
  done
  pass "$name: apparent cart motion through import/offline/eval = in-process (raw $(json "rep_$stem/summary.json" "round(s['protocol_sessions'][0]['methods']['foot_raw']['end_distance_m'],4)") m, filter $(json "rep_$stem/summary.json" "round(s['protocol_sessions'][0]['methods']['foot']['end_distance_m'],4)") m)"
}
if [[ "$PART" == shared ]]; then
  need_shared_data
  "$BIN/mocart-eval" --real-data "$SHARED_DATA" --report real > /dev/null 2>&1 || fail "mocart-eval --real-data $SHARED_DATA"
  unzip -o -q "$SHARED_DATA/c3d/walk.c3d.zip" walk.c3d -d . || fail "unzip $SHARED_DATA/c3d/walk.c3d.zip"
  c3d_agrees "$WORK/walk.c3d" c3d/walk.c3d.zip

  # The treadmill TRC (reference only, read in place): OpenSim's Y up / X forward by default; the foot_raw distance
  # over the file's 2.5 s is the in-process raw belt speed (real_foot: (last - first) / duration).
  TRC="$SHARED_DATA/trc/subject01_walk1_treadmill_walk.trc"
  [[ -f "$TRC" ]] || fail "$SHARED_DATA is present but has no $TRC"
  "$BIN/mocart-import" "$TRC" -o trc.lcmlog --session trc.yaml 2> trc.import || { cat trc.import; fail "import TRC"; }
  "$BIN/mocart-offline" trc.lcmlog -o trc_est.lcmlog --config trc.yaml 2> /dev/null || fail "offline TRC"
  PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$PY" - > trc.speed <<'PY'
import lcm, mocart, mocart_log
ps = [mocart.cart_pose_t.decode(e.data) for e in mocart_log.events("trc_est.lcmlog") if e.channel == "CART_POSE_FOOT_RAW"]
print("%.6f" % ((ps[-1].distance_m - ps[0].distance_m) / ((ps[-1].utime - ps[0].utime) * 1e-6)))
PY
  ref="$(json real/summary.json "[f['value'] for sec in s['real_data'] for f in sec['figures'] if f['dataset'].startswith('trc/') and f['method'] == 'foot_raw'][0]")"
  near "$(cat trc.speed)" "$ref" 0.0005 "TRC raw belt speed, log path vs in-process"
  pass "treadmill TRC: raw belt speed through import/offline $(cat trc.speed) m/s = in-process"
  exit 0
fi
"$BIN/mocart-eval" --real-data "$ROOT/tests/data" --report real > /dev/null 2>&1 || fail "mocart-eval --real-data tests/data"
c3d_agrees "$ROOT/tests/data/c3d/Qualisys.c3d" c3d/Qualisys.c3d

# A python without rosbags: the import says so and exits 3 (input not readable here), no guess. The python is .venv's
# own without its site-packages (-S), so this runs wherever the venv does, with rosbags installed in it or not.
printf '#!/bin/sh\nexec "%s" -S "$@"\n' "$PY" > noros-python; chmod +x noros-python
! ./noros-python -c "import rosbags" 2> /dev/null || fail "python -S still imports rosbags"
set +e; MOCART_PYTHON="$WORK/noros-python" "$BIN/mocart-import" "$BAG" -o none.lcmlog 2> noros.txt; rc=$?; set -e
[[ $rc == 3 ]] || { cat noros.txt; fail "bag without rosbags: exit $rc, expected 3"; }
grep -q "the rosbags library is not installed" noros.txt || { cat noros.txt; fail "no reason given without rosbags"; }
pass "bag with a python that lacks rosbags: refused with the reason (exit 3)"

# 3. An LCM log of channels mocart-import does not know: listed with counts and fingerprints, refused.
"$PY" - <<'PY'
import lcm, struct
log = lcm.EventLog("unknown.lcmlog", "w", overwrite=True)
for i in range(5):
    log.write_event(1000000 + i * 1000, "WEATHER", struct.pack(">Qd", 0x1122334455667788, 20.5 + i))
for i in range(3):
    log.write_event(1000500 + i * 1000, "ARM_STATE", struct.pack(">Qi", 0x0102030405060708, i))
log.close()
PY
set +e; "$BIN/mocart-import" unknown.lcmlog -o u.lcmlog 2> unknown.txt; rc=$?; set -e
[[ $rc == 3 ]] || { cat unknown.txt; fail "unknown log: exit $rc, expected 3 (input not what was expected)"; }
grep -q "WEATHER 5 messages, fingerprint 1122334455667788" unknown.txt || { cat unknown.txt; fail "WEATHER not listed"; }
grep -q "ARM_STATE 3 messages, fingerprint 0102030405060708" unknown.txt || { cat unknown.txt; fail "ARM_STATE not listed"; }
grep -q "none of which mocart-import knows" unknown.txt || fail "no refusal sentence"
pass "unknown LCM log: 2 channels listed with counts and fingerprints, refused (exit 3)"
