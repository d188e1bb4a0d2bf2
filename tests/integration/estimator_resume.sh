#!/usr/bin/env bash
# Given the drivers, the estimator (with --checkpoint) and the recorder on a private bus running straight_20m at
# speed 2, when the estimator is killed with -9 about 6 s in and restarted 1 s later with the same checkpoint,
# then the recorded poses continue the session: CART_POSE_ODOM ends within 0.5 m of 20 m, its sequence numbers
# never go back and their gap equals the ENCODERS messages the estimator missed, the gyro pose is not valid right
# after the restart, and the estimator's STATUS counts one resume.
NETNS=1
source "$(dirname "$0")/lib.sh"
readonly SPEED=2 KILL_AFTER_S=6 DOWN_S=1
readonly DISTANCE_TOL_M=0.5     # the issue's tolerance on the final distance of a straight 20 m session
readonly SEQ_GAP_TOL=2          # seq gap vs ENCODERS missed: 1 pose per encoder sample, up to this many off
mkdir -p state
ckpt="$WORK/state/estimator.ckpt"
"$RECORD" session.lcmlog --force > recorder.out 2>&1 & rec=$!; started "$rec"
"$BIN/mocart-estimator" --speed "$SPEED" --checkpoint "$ckpt" > estimator1.out 2>&1 & est=$!; started "$est"
sleep 0.5
start=$(( ($(date +%s) + 2) * 1000000 ))
drivers=()
for d in encoders gyro mocap; do
  "$BIN/mocart-$d" --sim straight_20m --seed 1 --speed "$SPEED" --start-utime "$start" > "$d.out" 2>&1 &
  drivers+=($!); started $!
done
# About KILL_AFTER_S into the session (the drivers start publishing at $start).
now_us=$(( $(date +%s%N) / 1000 ))
sleep "$(awk -v s="$start" -v n="$now_us" -v k="$KILL_AFTER_S" 'BEGIN { d = (s - n) / 1e6 + k; print (d > 0 ? d : 0) }')"
# A busy machine can hold the first checkpoint back past that moment: up to 1.5 s more for it (a stat of the file,
# nothing the estimator sees).
for _ in $(seq 1 15); do [[ -s "$ckpt" ]] && break; sleep 0.1; done
kill -KILL "$est"; wait "$est" 2>/dev/null || true
[[ -s "$ckpt" ]] || fail "no checkpoint written before the kill"
sleep "$DOWN_S"
MOCART_STATE_DIR="$WORK/elsewhere" "$BIN/mocart-estimator" --speed "$SPEED" --checkpoint "$ckpt" > estimator2.out 2>&1 & est=$!; started "$est"
for p in "${drivers[@]}"; do wait "$p" || fail "a driver failed"; done
sleep 1
kill -TERM "$est"; wait "$est" || fail "the restarted estimator failed"
kill -TERM "$rec"; wait "$rec" || true
grep -q "resumed the session" estimator2.out || { cat estimator2.out; fail "the restarted estimator did not resume"; }
grep -q "checkpoint .* closed" estimator2.out || fail "no closed checkpoint at the clean stop"
PYTHONPATH="$ROOT/build/lcmtypes/gen" "$ROOT/.venv/bin/python" "$ROOT/tests/integration/resume_check.py" session.lcmlog \
  > check.out || { cat check.out; fail "log check failed"; }
cat check.out
val() { awk -F= -v k="$1" '$1 == k { print $2 }' check.out; }
field() { awk -v c="$1" -v f="$2" '$1 == c { for (i = 2; i <= NF; i++) { split($i, kv, "="); if (kv[1] == f) print kv[2] } }' check.out; }
dist=$(val odom_final_distance_m)
awk -v d="$dist" -v t="$DISTANCE_TOL_M" 'BEGIN { exit !(d >= 20 - t && d <= 20 + t) }' ||
  fail "CART_POSE_ODOM final distance $dist m, not within $DISTANCE_TOL_M m of 20 m"
pass "CART_POSE_ODOM ends at $dist m despite the estimator's crash"
encoders=$(field ENCODERS n)
odom_n=$(field CART_POSE_ODOM n)
missed=$(( encoders - odom_n ))
[[ $missed -gt $(( DOWN_S * 100 / 2 )) ]] || fail "the estimator missed only $missed encoder messages: was it down?"
for ch in CART_POSE_ODOM CART_POSE_GYRO CART_POSE_FUSED; do
  [[ $(field $ch back) == 0 ]] || fail "$ch: a sequence number went back or repeated"
  gap=$(field $ch gaps)
  diff=$(( gap > missed ? gap - missed : missed - gap ))
  [[ $diff -le $SEQ_GAP_TOL ]] || fail "$ch: seq gap $gap, but the estimator missed $missed ENCODERS messages"
done
for ch in CART_POSE_FOOT CART_POSE_FOOT_RAW MARKERS_WORLD; do
  [[ $(field $ch back) == 0 ]] || fail "$ch: a sequence number went back or repeated"
  [[ $(field $ch gaps) -gt 0 ]] || fail "$ch: no seq gap across the estimator's crash"
done
pass "sequence numbers continue: a gap of $(field CART_POSE_ODOM gaps) on CART_POSE_ODOM for $missed ENCODERS missed, none back"
[[ $(val gyro_valid_after_restart) == 0 ]] || fail "CART_POSE_GYRO valid right after the restart"
[[ $(val gyro_valid_at_end) == 1 ]] || fail "CART_POSE_GYRO not valid again after the final standstill"
[[ $(val status_resumes) == 1 ]] || fail "STATUS resumes = $(val status_resumes)"
[[ $(val status_checkpoint_errors) == 0 ]] || fail "checkpoint errors"
pass "gyro pose not valid after the restart; STATUS: resumes 1, resume_gap_us $(val status_resume_gap_us), checkpoints $(val status_checkpoints_written)"
