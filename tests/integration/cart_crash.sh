#!/usr/bin/env bash
# Given a cart of two computers (network namespaces joined by a veth pair, one supervisord each, configured by
# mocart-cart from one cart file: drivers on cart-a, recorder and estimator on cart-b), when `mocart-cart run` brings
# it up for a straight 20 m session and every kind of process is killed with SIGKILL in turn mid-session, then:
# each is running again within 1 s; the recording (every file of the session folder) accounts for every sensor
# message (recorded + missing = published, no duplicate, no seq going back); the estimator's poses continue where
# they stopped (seq never goes back, the final distance is within 0.5 m of 20 m); the bring-up order is recorder
# first and the tear-down order recorder last; and the supervisors' control port refuses a client without the
# cart's credentials.
source "$(dirname "$0")/lib.sh"
source "$ROOT/tests/integration/cart_lib.sh"
PY="$ROOT/.venv/bin/python"
export PYTHONPATH="$ROOT/tools/cart:$ROOT/build/lcmtypes/gen"
MAX_RESTART_S=1.0      # "running again within about 1 s"
MAX_MISSING_PER_KILL=60  # messages of one 100 Hz channel lost per kill (< 0.6 s down, start-up included)
DIST_TOL_M=0.5

make_namespaces
write_cart "--sim, straight_20m, --seed, 1, --speed, 1, --session, bus"
start_supervisors

# Credentials: none, or a wrong password, is refused (HTTP 401); the port listens only on the host's address.
in_b "$PY" - <<'PY' || fail "the control port did not refuse a client without the credentials"
import socket, sys, xmlrpc.client
for url in ("http://10.77.0.2:9001/RPC2", "http://mocart:wrong-password@10.77.0.2:9001/RPC2"):
    try:
        xmlrpc.client.ServerProxy(url).supervisor.getState()
        sys.exit(f"{url}: answered")
    except xmlrpc.client.ProtocolError as e:
        assert e.errcode == 401, e.errcode
s = socket.socket()
assert s.connect_ex(("127.0.0.1", 9001)) != 0, "listening on 127.0.0.1 too"
print("ok: the control port refuses a client without the credentials (401) and listens only on 10.77.0.2")
PY

in_b "$CART" run cart.yaml --interval 5 > run.out 2>&1 & runp=$!; started $runp
sleep 7   # 3 s to the start, then about 4 s into the 25 s session
in_b "$PY" "$ROOT/tests/integration/cart_kill.py" cart.yaml estimator@0 encoders@3 recorder@6 gyro@9 mocap@12 \
  > kill.out || { cat kill.out; fail "a killed process was not restarted"; }
cat kill.out
worst=$(awk '/^longest restart/ {print $3}' kill.out)
awk -v w="$worst" -v m=$MAX_RESTART_S 'BEGIN{exit !(w <= m)}' || fail "a restart took $worst s (> $MAX_RESTART_S s)"
pass "every process was running again within $worst s of its kill"
wait $runp || { tail -20 run.out; fail "mocart-cart run failed"; }

# Bring-up and tear-down order.
grep -o 'started [a-z-]*/[a-z]*\|stopped [a-z-]*/[a-z]*' run.out > order.txt || true
up_order=$(grep -o "cart-[ab]/[a-z]* running" run.out | awk '{print $1}' | tr '\n' ' ')
[[ "$up_order" == "cart-b/recorder cart-b/estimator "* ]] || fail "bring-up order: $up_order"
down_order=$(grep -o "stopped cart-[ab]/[a-z]*" run.out | awk '{print $2}' | tr '\n' ' ')
[[ "$down_order" == *"cart-b/estimator cart-b/recorder " ]] || fail "tear-down order: $down_order"
pass "bring-up: $up_order; tear-down: $down_order"

"$BIN/mocart-simlog" --sim straight_20m --seed 1 -o truth.lcmlog > /dev/null 2>&1
"$BIN/mocart-loginfo" truth.lcmlog | awk '$1 ~ /^(ENCODERS|GYRO|MOCAP|GROUND_TRUTH)$/ {print $1, $2}' > expected.txt
session=$(ls -d sessions/*/)
"$PY" "$ROOT/tests/integration/cart_check.py" expected.txt "$session" > check.out
cat check.out
nfiles=$(awk '/^files/ {print $2}' check.out)
[[ $nfiles == 2 ]] || fail "expected 2 files (the recorder restarted once), got $nfiles"
for ch in ENCODERS GYRO MOCAP GROUND_TRUTH; do
  read -r rec miss back dup exp <<< "$(awk -v c=$ch '$1 == c {print $3, $5, $7, $9, $11}' check.out)"
  (( back == 0 && dup == 0 )) || fail "$ch: $back seq back, $dup duplicates"
  (( rec + miss == exp )) || fail "$ch: recorded $rec + missing $miss != published $exp"
  # each channel lost at most: its own driver's kill, the recorder's kill
  (( miss > 0 && miss <= 2 * MAX_MISSING_PER_KILL )) || fail "$ch: $miss missing (expected 1..$((2 * MAX_MISSING_PER_KILL)))"
done
pass "every sensor message is accounted for: recorded + missing = published, none duplicated"
for ch in CART_POSE_ODOM CART_POSE_GYRO CART_POSE_FUSED CART_POSE_FOOT MARKERS_WORLD; do
  read -r back dup <<< "$(awk -v c=$ch '$1 == c {print $7, $9}' check.out)"
  (( back == 0 && dup == 0 )) || fail "$ch: the estimator's restart sent seq back ($back) or repeated it ($dup)"
done
dist=$(awk '/^final_odom_distance_m/ {print $2}' check.out)
awk -v d="$dist" -v t=$DIST_TOL_M 'BEGIN{exit !(d > 20 - t && d < 20 + t)}' || fail "final distance $dist m (20 +- $DIST_TOL_M)"
pass "the estimator resumed: poses never went back, final distance $dist m"
