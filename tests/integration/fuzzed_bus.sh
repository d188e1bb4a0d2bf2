#!/usr/bin/env bash
# Given a live estimator on a private bus, when the bus fuzzer (tools/mocart-fuzzbus) floods it for a few seconds
# with mutated copies of another session's messages (bit flips, truncation, extreme values and counts, swapped
# channels, stale replays: junk that decodes, with plausible numbers) and then a clean simulated session is played,
# then the estimator stays up, recognises the clean session as a new one, and gives exactly the poses a fresh
# estimator gives on it alone (the gyro method valid again after its standstill), and its log stays short: the junk
# is counted in STATUS, not written line by line.
#   fuzzed_bus.sh   (MOCART_FUZZ_RATE, msg/s, default 5000; MOCART_FUZZ_SECONDS, default 4: bench/fuzzed_bus.sh runs it
#                    with 10,000 msg/s for 100 s)
NETNS=1
source "$(dirname "$0")/lib.sh"
RATE="${MOCART_FUZZ_RATE:-5000}"
SECONDS_FUZZ="${MOCART_FUZZ_SECONDS:-4}"
T0=1700000000000000
"$BIN/mocart-simlog" --sim rectangle_cw --seed 7 --start-utime "$T0" -o other.lcmlog 2>/dev/null
"$BIN/mocart-simlog" --sim straight_20m --seed 2 --start-utime $((T0 + 3600000000)) -o clean.lcmlog 2>/dev/null
"$BIN/mocart-offline" --no-smooth clean.lcmlog -o expected.lcmlog 2>/dev/null
# --speed 4: the clean session is replayed at 4x (as hostile_input.sh), in lockstep (--ack: the playback waits for
# each message's acknowledgement), so that a busy machine cannot make an input late (processed out of its time order:
# a difference that is the load's, not the junk's).
"$BIN/mocart-estimator" --speed 4 --ack > est.out 2>&1 & est=$!
started "$est"
sleep 0.7
"$ROOT/tools/mocart-fuzzbus" other.lcmlog --rate "$RATE" --seconds "$SECONDS_FUZZ" --seed 3 > fuzz.out 2> fuzz.err ||
  { cat fuzz.err; fail "the bus fuzzer failed"; }
sent=$(awk '{ n += $3 } END { print n + 0 }' fuzz.out)
kill -0 "$est" 2>/dev/null || { tail -20 est.out; fail "the estimator died under the fuzzer"; }
pass "the estimator survived $sent mutated messages"
# The flood is over once the estimator has read all of it: two STATUS_ESTIMATOR a second apart with the same count of
# messages received (a busy machine leaves a backlog in its socket, which must not run into the clean session).
PYTHONPATH="$ROOT/build/lcmtypes/gen" timeout 30 "$ROOT/.venv/bin/python" - <<'PY' || fail "the estimator did not settle after the flood"
import lcm
from mocart import status_t
lc, last = lcm.LCM(), [None, 0]
def on(ch, data):
    m = status_t.decode(data)
    n = sum(v for k, v in zip(m.counter_names, m.counter_values) if k.startswith("received_") or k == "decode_errors")
    last[1] = last[1] + 1 if n == last[0] else 0
    last[0] = n
lc.subscribe("STATUS_ESTIMATOR", on)
while last[1] < 1:
    lc.handle()
PY
"$RECORD" rec.lcmlog & logger=$!
started "$logger"
sleep 0.5
"$BIN/mocart-playback" --lockstep --speed 4 -c 'ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|SESSION_INFO|GROUND_TRUTH' clean.lcmlog > play.out 2>&1 ||
  { cat play.out; fail "playback failed"; }
sleep 1
kill -TERM "$est"; wait "$est" || fail "estimator exit code $?"
kill -INT "$logger"; wait "$logger" || true
# The clean session's poses: those stamped within it (the junk's last outputs, flushed when the new session starts,
# carry the other session's stamps).
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - rec.lcmlog session.lcmlog $((T0 + 3600000000)) <<'PY'
import sys, lcm, mocart_log
src, dst, start = sys.argv[1], sys.argv[2], int(sys.argv[3])
out = lcm.EventLog(dst, "w", overwrite=True)
for ev in mocart_log.events(src):
    t = None
    if ev.channel.startswith(("CART_POSE_", "MARKERS_WORLD_")):
        t = int.from_bytes(ev.data[8:16], "big", signed=True)  # every mocart type's utime, after its fingerprint
    if t is not None and start <= t < start + 10**9:
        out.write_event(ev.timestamp, ev.channel, ev.data)
out.close()
PY
"$BIN/mocart-logdiff" --by-seq expected.lcmlog session.lcmlog -c 'CART_POSE_.*|MARKERS_WORLD_POINTS|MARKERS_WORLD_LAYOUT' > diff.out 2>&1 ||
  { cat diff.out; grep -o 'stopped (.*' est.out | tr ' ' '\n' | grep -E 'new_sessions|quarantined|restarts|time_jumps'; fail "the clean session's poses differ after the fuzzing"; }
pass "clean session after the fuzzing == a fresh estimator on it alone: $(tail -1 diff.out | sed 's/.*\] //')"
summary=$(grep -o 'stopped (.*' est.out)
ns=$(grep -o ' new_sessions=[0-9]*' <<< "$summary" | cut -d= -f2)
[[ -n "$ns" && "$ns" -ge 1 ]] || { echo "$summary"; fail "the clean session was not recognised as a new session"; }
gyro_valid=$(PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" -c '
import sys, lcm, mocart_log
from mocart import cart_pose_t
last = None
for ev in mocart_log.events(sys.argv[1]):
    if ev.channel == "CART_POSE_GYRO":
        last = cart_pose_t.decode(ev.data)
print(1 if last is not None and last.valid else 0)' session.lcmlog)
[[ "$gyro_valid" == 1 ]] || fail "CART_POSE_GYRO not valid at the end of the clean session"
pass "new session recognised (new_sessions=$ns); the gyro method valid at its end"
# The log: the first 5 undecodable messages per input channel, then at most a summary line a second per channel (3
# inputs), besides the estimator's own few dozen lines.
lines=$(wc -l < est.out)
limit=$((60 + 5 * 3 + 3 * ${SECONDS_FUZZ%.*} + 3))
(( lines <= limit )) || { head -40 est.out; fail "the estimator wrote $lines log lines for the junk (at most $limit)"; }
de=$(grep -o ' decode_errors=[0-9]*' <<< "$summary" | cut -d= -f2)
(( de > 1000 )) || fail "decode_errors=$de: the junk was not counted"
pass "estimator log $lines lines, $(wc -c < est.out) bytes for $sent mutated messages, $de of them undecodable (all counted in decode_errors)"
