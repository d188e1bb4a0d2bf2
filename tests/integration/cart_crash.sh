#!/usr/bin/env bash
# Given a cart of two computers (scripts/cart_drill.sh: network namespaces joined by a veth pair, one supervisord
# each configured by mocart-cart from one cart file; drivers on cart-a, recorder and estimator on cart-b), when
# `mocart-cart run` records a straight 20 m session and every kind of process is killed with SIGKILL in turn, then:
# each runs again within 1 s; the recording (every file of the session folder) accounts for every sensor message
# (recorded + missing = published, none duplicated, no seq going back, each channel missing at most what two
# outages can lose); the estimator's poses continue where they stopped (seq never goes back, the final distance is
# within 0.5 m of 20 m); the bring-up order is recorder first, the tear-down order recorder last; the supervisors'
# control port refuses a client without the cart's credentials; and mocart-loginfo flags the session (exit 1).
source "$(dirname "$0")/lib.sh"
MAX_RESTART_S=1.0        # "running again within about 1 s"
MAX_MISSING_PER_KILL=60  # messages of one 100 Hz channel lost per outage (< 0.6 s down, start-up included)
DIST_TOL_M=0.5
rc=0; bash "$ROOT/scripts/cart_drill.sh" --out "$WORK/drill" --kill "estimator@0 encoders@3 recorder@6 gyro@9 mocap@12" || rc=$?
[[ $rc == 77 ]] && skip "the cart drill needs root (named network namespaces, veth pairs)"   # ctest: Skipped
(( rc == 0 )) || fail "the drill did not run (exit $rc)"
D="$WORK/drill"; cat "$D/drill.txt"; cat "$D/kill.out"
val() { awk -v k="$1" '$1 == k { $1 = ""; sub(/^ /, ""); print }' "$D/drill.txt"; }
[[ $(val run_rc) == 0 ]] || { tail -20 "$D/run.out"; fail "mocart-cart run failed"; }
[[ $(val credentials_refused) == 1 ]] || { cat "$D/credentials.out"; fail "the control port did not refuse a client without the credentials"; }
pass "the control port refuses a client without the credentials: $(tr '\n' ';' < "$D/credentials.out")"
[[ $(val kills) == 5 && $(val kill_failures) == 0 ]] || fail "$(val kills) kills, $(val kill_failures) not restarted"
worst=$(val longest_restart_s)
awk -v w="$worst" -v m=$MAX_RESTART_S 'BEGIN{exit !(w <= m)}' || fail "a restart took $worst s (> $MAX_RESTART_S s)"
pass "every process was running again within $worst s of its kill"
[[ "$(val up_order)" == "cart-b/recorder cart-b/estimator "* ]] || fail "bring-up order: $(val up_order)"
[[ "$(val down_order)" == *"cart-b/estimator cart-b/recorder" ]] || fail "tear-down order: $(val down_order)"
pass "bring-up: $(val up_order); tear-down: $(val down_order)"
[[ $(val files) == 2 ]] || fail "expected 2 files (the recorder restarted once), got $(val files)"
while read -r _ ch rec miss back dup exp; do
  (( back == 0 && dup == 0 )) || fail "$ch: $back seq back, $dup duplicates"
  [[ $exp == - ]] && continue
  (( rec + miss == exp )) || fail "$ch: recorded $rec + missing $miss != published $exp"
  (( miss > 0 && miss <= 2 * MAX_MISSING_PER_KILL )) || fail "$ch: $miss missing (expected 1..$((2 * MAX_MISSING_PER_KILL)): its driver's and the recorder's outage)"
done < <(grep '^channel' "$D/drill.txt")
pass "every sensor message is accounted for (recorded + missing = published), and no channel's seq went back or repeated"
dist=$(val final_odom_distance_m)
awk -v d="$dist" -v t=$DIST_TOL_M 'BEGIN{exit !(d > 20 - t && d < 20 + t)}' || fail "final distance $dist m (20 +- $DIST_TOL_M)"
pass "the estimator resumed: final distance $dist m"
[[ $(val loginfo_rc) == 1 ]] || fail "mocart-loginfo did not flag the losses (exit $(val loginfo_rc))"
restarts=$(grep -c '^RESTART: ' "$D/loginfo.txt" || true)
(( restarts == 5 )) || { grep RESTART "$D/loginfo.txt"; fail "mocart-loginfo names $restarts restarts, not 5"; }
pass "mocart-loginfo flags the session (exit 1) and names each restart: $(grep -o '^RESTART: [a-z]* restarted at t=[0-9.]* s' "$D/loginfo.txt" | cut -d' ' -f2,5 | tr '\n' ',')"
for p in recorder estimator encoders gyro mocap; do
  grep -q " $p=1 " <<< " $(val status_restarts) " || { cat "$D/status.out"; fail "the status table does not show $p restarted once"; }
done
pass "the status table shows every process restarted once: $(val status_restarts)"
sup=($(val supervisord_pids))
(( ${#sup[@]} == 2 )) || fail "the drill did not record its two supervisords' PIDs"
for p in "${sup[@]}"; do ! kill -0 "$p" 2>/dev/null || fail "supervisord (pid $p) still runs after the drill"; done
pass "the drill stopped both supervisords (pids ${sup[*]})"
