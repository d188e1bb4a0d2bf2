#!/usr/bin/env bash
# Given the two-computer cart of cart_crash.sh with 5 % packet loss on the link from the drivers' computer to the
# estimator's (tc netem where the kernel has it, else an nftables rule dropping 5 % of what arrives on the link; a
# clear skip if neither), when `mocart-cart run` records a straight 20 m session, then the losses are counted by
# sequence number in the recording (each sensor channel 2-9 % missing), the estimator counts them too (STATUS
# seq_gaps), and it keeps producing poses (CART_POSE_ODOM for >= 90 % of the encoder messages it received, the final
# distance within 0.5 m of 20 m: the encoder counts are cumulative, so a lost message loses no distance).
source "$(dirname "$0")/lib.sh"
source "$ROOT/tests/integration/cart_lib.sh"
PY="$ROOT/.venv/bin/python"
export PYTHONPATH="$ROOT/tools/cart:$ROOT/build/lcmtypes/gen"
LOSS_PCT=5; MIN_PCT=2; MAX_PCT=9; MIN_POSE_RATIO=0.9; DIST_TOL_M=0.5

make_namespaces
if in_a tc qdisc add dev va root netem loss ${LOSS_PCT}% 2>/dev/null; then
  how="tc netem loss ${LOSS_PCT}% on cart-a's side of the link"
elif command -v nft > /dev/null && in_b nft add table inet mocart_loss 2>/dev/null; then
  in_b nft add chain inet mocart_loss input '{ type filter hook input priority 0; }'
  in_b nft add rule inet mocart_loss input iifname vb ip saddr 10.77.0.1 udp dport 7667 numgen random mod 100 '<' $LOSS_PCT drop
  how="nftables dropping ${LOSS_PCT}% of the bus datagrams from cart-a arriving on cart-b (this kernel has no sch_netem)"
else
  echo "SKIP: neither tc netem nor nftables can drop packets in a namespace on this kernel"
  exit 0
fi
echo "loss: $how"
write_cart "--sim, straight_20m, --seed, 1, --speed, 2, --session, bus"
start_supervisors
in_b "$CART" run cart.yaml --interval 5 > run.out 2>&1 || { tail -20 run.out; fail "mocart-cart run failed"; }

"$BIN/mocart-simlog" --sim straight_20m --seed 1 -o truth.lcmlog > /dev/null 2>&1
"$BIN/mocart-loginfo" truth.lcmlog | awk '$1 ~ /^(ENCODERS|GYRO|MOCAP|GROUND_TRUTH)$/ {print $1, $2}' > expected.txt
"$PY" "$ROOT/tests/integration/cart_check.py" expected.txt sessions/*/ > check.out
cat check.out
for ch in ENCODERS GYRO MOCAP; do
  read -r rec miss exp <<< "$(awk -v c=$ch '$1 == c {print $3, $5, $11}' check.out)"
  (( rec + miss == exp )) || fail "$ch: recorded $rec + missing $miss != published $exp"
  awk -v m="$miss" -v e="$exp" -v lo=$MIN_PCT -v hi=$MAX_PCT 'BEGIN{p = 100 * m / e; exit !(p >= lo && p <= hi)}' ||
    fail "$ch: $miss of $exp missing, not within $MIN_PCT-$MAX_PCT %"
done
pass "losses counted by sequence number: $(awk '$1 ~ /^(ENCODERS|GYRO|MOCAP)$/ {printf "%s %d/%d  ", $1, $5, $11}' check.out)"
enc=$(awk '$1 == "ENCODERS" {print $3}' check.out); odom=$(awk '$1 == "CART_POSE_ODOM" {print $3}' check.out)
awk -v o="$odom" -v e="$enc" -v r=$MIN_POSE_RATIO 'BEGIN{exit !(o >= r * e)}' ||
  fail "the estimator produced $odom odometry poses for $enc encoder messages (< $MIN_POSE_RATIO x)"
gaps=$(grep -a "seq_gaps=" logs/cart-b/estimator.log | tail -1 | grep -o " seq_gaps=[0-9]*" | head -1 | cut -d= -f2)
(( ${gaps:-0} > 0 )) || fail "the estimator counted no sequence gaps"
dist=$(awk '/^final_odom_distance_m/ {print $2}' check.out)
awk -v d="$dist" -v t=$DIST_TOL_M 'BEGIN{exit !(d > 20 - t && d < 20 + t)}' || fail "final distance $dist m (20 +- $DIST_TOL_M)"
pass "the estimator kept producing poses: $odom for $enc encoder messages, $gaps gaps counted, final distance $dist m"
