#!/usr/bin/env bash
# Given the two-computer cart of scripts/cart_drill.sh with 5 % packet loss on the link from the drivers' computer
# to the estimator's (tc netem where the kernel has it, else nftables; a clear skip if neither), when
# `mocart-cart run` records a straight 20 m session, then the losses are counted by sequence number in the
# recording (each sensor channel 2-9 % missing, recorded + missing = published), and the estimator keeps producing
# poses: CART_POSE_ODOM for >= 90 % of the encoder messages that arrived, the final distance within 0.5 m of 20 m
# (the encoder counts are cumulative: a lost message loses no distance); mocart-loginfo flags the losses (exit 1).
# The gyro's host clock is also set 5 ms off (MOCART_CLOCK_SKEW_US): the status table and mocart-loginfo warn about
# it, and about no other process.
source "$(dirname "$0")/lib.sh"
LOSS_PCT=5; MIN_PCT=2; MAX_PCT=9; MIN_POSE_RATIO=0.9; DIST_TOL_M=0.5; SKEW_US=5000
rc=0; bash "$ROOT/scripts/cart_drill.sh" --out "$WORK/drill" --loss $LOSS_PCT --speed 2 --skew gyro=$SKEW_US || rc=$?
# 77: not root, or neither tc netem nor nftables to drop packets (the drill's last line says which): ctest Skipped.
[[ $rc == 77 ]] && skip "$(tail -1 "$WORK/drill/drill.txt" 2>/dev/null || echo "the cart drill needs root")"
(( rc == 0 )) || fail "the drill did not run (exit $rc)"
D="$WORK/drill"; cat "$D/drill.txt"
val() { awk -v k="$1" '$1 == k { $1 = ""; sub(/^ /, ""); print }' "$D/drill.txt"; }
ch() { awk -v c="$1" -v f="$2" '$1 == "channel" && $2 == c { print $f }' "$D/drill.txt"; }
[[ $(val run_rc) == 0 ]] || { tail -20 "$D/run.out"; fail "mocart-cart run failed"; }
echo "loss: $(val loss)"
for c in ENCODERS GYRO MOCAP; do
  rec=$(ch $c 3); miss=$(ch $c 4); exp=$(ch $c 7)
  (( rec + miss == exp )) || fail "$c: recorded $rec + missing $miss != published $exp"
  awk -v m="$miss" -v e="$exp" -v lo=$MIN_PCT -v hi=$MAX_PCT 'BEGIN{p = 100 * m / e; exit !(p >= lo && p <= hi)}' ||
    fail "$c: $miss of $exp missing, not within $MIN_PCT-$MAX_PCT %"
done
pass "losses counted by sequence number: ENCODERS $(ch ENCODERS 4)/$(ch ENCODERS 7), GYRO $(ch GYRO 4)/$(ch GYRO 7), MOCAP $(ch MOCAP 4)/$(ch MOCAP 7)"
enc=$(ch ENCODERS 3); odom=$(ch CART_POSE_ODOM 3)
awk -v o="$odom" -v e="$enc" -v r=$MIN_POSE_RATIO 'BEGIN{exit !(o >= r * e)}' ||
  fail "the estimator produced $odom odometry poses for $enc encoder messages (< $MIN_POSE_RATIO x)"
dist=$(val final_odom_distance_m)
awk -v d="$dist" -v t=$DIST_TOL_M 'BEGIN{exit !(d > 20 - t && d < 20 + t)}' || fail "final distance $dist m (20 +- $DIST_TOL_M)"
pass "the estimator kept producing poses: $odom for $enc encoder messages; final distance $dist m"
[[ $(val loginfo_rc) == 1 ]] || fail "mocart-loginfo did not flag the losses (exit $(val loginfo_rc))"
pass "mocart-loginfo flags the losses: $(tail -1 "$D/loginfo.txt")"
[[ $(val status_clock_warnings) == 1 ]] && grep -q '^WARNING: cart-a/gyro: clock offset' "$D/status.out" ||
  { cat "$D/status.out"; fail "the status table did not warn (only) about the gyro's clock"; }
warned=$(grep -c '^CLOCK WARNING' "$D/loginfo.txt" || true)
[[ $warned == 1 ]] && grep -q "^CLOCK WARNING: gyro's clock" "$D/loginfo.txt" ||
  { grep -A7 "clock offsets" "$D/loginfo.txt"; fail "mocart-loginfo did not warn (only) about the gyro's clock"; }
pass "a host clock $SKEW_US us off is warned about: $(grep '^WARNING' "$D/status.out"); $(grep '^CLOCK WARNING' "$D/loginfo.txt")"
sup=($(val supervisord_pids))
(( ${#sup[@]} == 2 )) || fail "the drill did not record its two supervisords' PIDs"
for p in "${sup[@]}"; do ! kill -0 "$p" 2>/dev/null || fail "supervisord (pid $p) still runs after the drill"; done
pass "the drill stopped both supervisords (pids ${sup[*]})"
