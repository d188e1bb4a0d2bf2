#!/usr/bin/env bash
# Given a cart of two computers (scripts/cart_drill.sh: network namespaces joined by a veth pair, one supervisord
# each configured by mocart-cart from one cart file; drivers on cart-a, recorder and estimator on cart-b), when
# `mocart-cart run` records a straight 20 m session and every kind of process is killed with SIGKILL, by PID, half a
# second apart (the recorder and the gyro at once; the estimator's successor again in its start-up, before it sent
# anything), with nothing polling the supervisors meanwhile, then: each is on the bus again within 50 ms of its
# respawner's record of the exit (its first STATUS, as a listener received it; mocart-respawn, docs/cart.md
# Restarts; one re-run of the drill if a restart is over, below); the recording (every file of the session folder) accounts for every sensor message
# (recorded + missing = published, none duplicated, no seq going back, each channel missing at most what two
# outages can lose); the estimator's poses continue where they stopped (seq never goes back, the final distance is
# within 0.5 m of 20 m); the bring-up order is recorder first, the tear-down order recorder last; the supervisors'
# control port refuses a client without the cart's credentials; and mocart-loginfo flags the session (exit 1).
source "$(dirname "$0")/lib.sh"
MAX_RESTART_MS=50        # the respawner's exit record to the new process's first message on the bus
MAX_MISSING_PER_KILL=20  # one 100 Hz channel per outage: a killed recorder's unflushed 0.1 s, a restart <= 50 ms
DIST_TOL_M=0.5
KILLS="estimator@0:startup encoders@0.5 recorder@1 gyro@1 mocap@1.5"
drill() {
  local rc=0; bash "$ROOT/scripts/cart_drill.sh" --out "$1" --kill "$KILLS" || rc=$?
  [[ $rc == 77 ]] && skip "the cart drill needs root (named network namespaces, veth pairs)"   # ctest: Skipped
  (( rc == 0 )) || fail "the drill did not run (exit $rc)"
  cat "$1/drill.txt"; cat "$1/kill.out"; cat "$1/restarts.out" 2>/dev/null || true
}
slow() { awk -v m=$MAX_RESTART_MS '$1 == "restart" && $4 > m {printf "%s%s %s ms", sep, $2, $4; sep=", "}' "$1/drill.txt"; }
D="$WORK/drill"; drill "$D"
# A timing test on a machine shared with other work (and a virtual machine's CPUs the host can take away): a restart
# over the limit runs the drill once more, and the checks below are that run's. A slower restart path is slow in both.
if [[ -n "$(slow "$D")" ]]; then
  echo "restart over $MAX_RESTART_MS ms: $(slow "$D") (CPU taken by the host meanwhile: $(awk '$1 == "cpu_steal_ms_during_kills" {print $2}' "$D/drill.txt") ms); the drill once more"
  D="$WORK/drill2"; drill "$D"
fi
val() { awk -v k="$1" '$1 == k { $1 = ""; sub(/^ /, ""); print }' "$D/drill.txt"; }
[[ $(val run_rc) == 0 ]] || { tail -20 "$D/run.out"; fail "mocart-cart run failed"; }
[[ $(val credentials_refused) == 1 ]] || { cat "$D/credentials.out"; fail "the control port did not refuse a client without the credentials"; }
pass "the control port refuses a client without the credentials: $(tr '\n' ';' < "$D/credentials.out")"
[[ $(val kills) == 6 && $(val startup_kills) == 1 && $(val kill_failures) == 0 ]] ||
  fail "$(val kills) kills ($(val startup_kills) in start-up), $(val kill_failures) failed (expected 6, 1, 0)"
# Every restart timed by its successor's first message; the estimator's successor killed before it sent anything.
[[ $(val restarts_timed) == 5 && $(val restarts_silent) == 1 && $(val restarts_untimed) == 0 ]] ||
  fail "$(val restarts_timed) restarts timed, $(val restarts_silent) silent, $(val restarts_untimed) untimed (expected 5, 1, 0)"
grep -q '^restart estimator .*(killed in start-up)$' "$D/restarts.out" || fail "the estimator's successor was not killed in its start-up"
while read -r _ name n mx md _; do
  awk -v w="$mx" -v m=$MAX_RESTART_MS 'BEGIN{exit !(w <= m)}' || fail "$name: a restart took $mx ms (> $MAX_RESTART_MS ms)"
done < <(grep '^restart ' "$D/drill.txt")
pass "every process on the bus again within $(val restart_max_ms) ms of its exit record (<= $MAX_RESTART_MS ms): $(awk '$1 == "restart" {printf "%s%s %s ms", sep, $2, $4; sep=", "}' "$D/drill.txt")"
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
  # The estimator's successor, killed in its start-up, may or may not have counted its start before it died.
  want=1; [[ $p == estimator ]] && want="[12]"
  grep -qE " $p=$want " <<< " $(val status_restarts) " || { cat "$D/status.out"; fail "the status table does not show $p restarted"; }
done
pass "the status table shows every process restarted (the estimator once or twice): $(val status_restarts)"
sup=($(val supervisord_pids))
(( ${#sup[@]} == 2 )) || fail "the drill did not record its two supervisords' PIDs"
for p in "${sup[@]}"; do ! kill -0 "$p" 2>/dev/null || fail "supervisord (pid $p) still runs after the drill"; done
pass "the drill stopped both supervisords (pids ${sup[*]})"
