#!/usr/bin/env bash
# Given the three drivers, the estimator and mocart-record as separate processes on a private bus,
# when a simulated straight walk runs through them,
# then the logged sensor messages equal the simulation's bytes (a driver stalled shorter than the reorder window changes
# nothing), the estimator loses nothing, every process reports STATUS,
# and the logged poses equal the offline tool's output on the same sensor messages.
NETNS=1
source "$(dirname "$0")/lib.sh"
"$ROOT/tools/mocart-session" --sim straight_20m --seed 4 --speed 5 --out "$WORK/live" > session.out 2>&1 & session=$!
started "$session"
# A driver that stalls for less than estimator.reorder_window_s (0.2 s) on the wall clock changes no pose: the
# session runs the estimator with --speed 5, so the window is 1 s of input time, not 40 ms of wall time (CI once
# failed here on a stall of that order). The gyro driver (the session's child, found by its parent's PID) is
# stopped for 60 ms 1.5 s into the run.
gyro=""
for _ in $(seq 50); do
  for c in $(pgrep -P "$session" || true); do grep -qa mocart-gyro "/proc/$c/cmdline" 2>/dev/null && gyro=$c; done
  [[ -n "$gyro" ]] && break
  sleep 0.1
done
if [[ -z "$gyro" ]]; then
  kill -TERM "$session"; wait "$session" || true   # the launcher stops what it started
  fail "the session started no gyro driver"
fi
sleep 3.5
kill -STOP "$gyro" 2>/dev/null || true; sleep 0.06; kill -CONT "$gyro" 2>/dev/null || true
wait "$session" || { cat session.out; fail "session failed"; }
log="$WORK/live/session.lcmlog"
[[ -s "$log" ]] || fail "no log"
# The same scenario regenerated in full: the bus must have carried exactly these bytes, and the live estimator's
# poses must equal the offline estimator's on them. The recorder (mocart-record) must lose nothing.
"$BIN/mocart-simlog" --like "$log" -o sim.lcmlog 2>/dev/null
"$BIN/mocart-offline" --no-smooth sim.lcmlog -o reference.lcmlog 2>/dev/null
"$BIN/mocart-logdiff" --by-seq --max-missing 0 reference.lcmlog "$log" \
  -c 'ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|GROUND_TRUTH|CART_POSE_.*|MARKERS_WORLD_POINTS|MARKERS_WORLD_LAYOUT' > diff.out 2>&1 || { cat diff.out; fail "live pipeline differs from offline"; }
pass "bus carried the simulation's messages and the live estimator's poses equal the offline tool's: $(tail -1 diff.out | sed 's/.*\] //')"
"$BIN/mocart-loginfo" "$log" > info.out || { cat info.out; fail "loginfo finds a fault in a clean session"; }
grep -q "^verdict: clean" info.out || fail "loginfo's verdict is not clean"
gaps=$(awk '/^seq gaps/ { print $NF }' info.out)
grep -q "seq_gaps=0" "$WORK/live/estimator.out" || fail "the estimator itself missed messages"
for p in ENCODERS GYRO MOCAP ESTIMATOR RECORD; do   # each process on its own STATUS channel
  n=$(awk -v c="STATUS_$p" '$1 == c { print $2 }' info.out)
  [[ ${n:-0} -ge 2 ]] || fail "too few STATUS_$p messages: ${n:-0}"
done
[[ $(count "$log" CART_POSE_GYRO) -ge $(( $(count "$log" ENCODERS) - 5 )) ]] || fail "one gyro pose per encoder sample expected"
[[ $gaps == 0 ]] || fail "the recorded log has $gaps sequence gaps"
grep -q "no closing summary" <("$BIN/mocart-loginfo" "$log") && fail "the recorder did not stop cleanly"
pass "estimator received every message, and so did the recorder"
grep -q "stopped" "$WORK/live/estimator.out" || fail "estimator did not stop cleanly on SIGTERM"
pass "every process stopped cleanly"
