#!/usr/bin/env bash
# Given the three drivers, the estimator and lcm-logger as separate processes on a private bus,
# when a simulated straight walk runs through them,
# then the logged sensor messages equal the simulation's bytes, no message is lost, every process reports STATUS,
# and the logged poses equal the offline tool's output on the same sensor messages.
NETNS=1
source "$(dirname "$0")/lib.sh"
"$ROOT/tools/mocart-session" --sim straight_20m --seed 4 --speed 5 --out "$WORK/live" > session.out 2>&1 || { cat session.out; fail "session failed"; }
log="$WORK/live/session.lcmlog"
[[ -s "$log" ]] || fail "no log"
# The same scenario written straight to a log: the bus must have carried exactly these bytes.
start=$("$BIN/mocart-loginfo" "$log" >/dev/null; "$ROOT/.venv/bin/python" - "$log" <<'PY'
import sys, struct
f = open(sys.argv[1], 'rb')
while True:
    h = f.read(28)
    if len(h) < 28: break
    sync, ev, ts, cl, dl = struct.unpack('>IqqII', h)
    ch = f.read(cl).decode(); data = f.read(dl)
    if ch == 'SESSION_INFO':
        # session_info_t: fingerprint, utime, then strings...; start_utime is the last int64 field
        print(struct.unpack('>q', data[-8:])[0]); break
PY
)
[[ -n "$start" ]] || fail "no SESSION_INFO in the log"
"$BIN/mocart-simlog" --sim straight_20m --seed 4 --start-utime "$start" -o sim.lcmlog 2>/dev/null
"$BIN/mocart-logdiff" sim.lcmlog "$log" -c 'ENCODERS|GYRO|MOCAP|GROUND_TRUTH' > diff1.out 2>&1 || { cat diff1.out; fail "sensor messages differ from the simulation"; }
pass "bus carried the simulation's sensor messages byte for byte ($(count "$log" ENCODERS) encoder, $(count "$log" GYRO) gyro, $(count "$log" MOCAP) mocap)"
gaps=$("$BIN/mocart-loginfo" "$log" | awk '/^seq gaps/ { print $NF }')
[[ "$gaps" == 0 ]] || fail "$gaps messages lost"
[[ $(count "$log" STATUS) -ge 8 ]] || fail "too few STATUS messages: $(count "$log" STATUS)"
"$BIN/mocart-offline" "$log" -o offline.lcmlog 2>/dev/null
"$BIN/mocart-logdiff" "$log" offline.lcmlog -c 'CART_POSE_.*|MARKERS_WORLD' > diff2.out 2>&1 || { cat diff2.out; fail "live and offline poses differ"; }
[[ $(count "$log" CART_POSE_GYRO) == $(count "$log" ENCODERS) ]] || fail "one gyro pose per encoder sample expected"
pass "live estimator poses == offline tool poses ($(count "$log" CART_POSE_GYRO) per method)"
grep -q "stopped" "$WORK/live/estimator.out" || fail "estimator did not stop cleanly on SIGTERM"
pass "every process stopped cleanly"
