#!/usr/bin/env bash
# Given a mocart log (its events in log chunks, lcmtypes/README.md), when the stock lcm-logplayer replays it and
# mocart-record records it again, then every message arrives unchanged (mocart logs are ordinary LCM logs: the chunks
# go as LOG_CHUNK messages) and the recorder records each chunk's messages as messages of their own, counted, at the
# chunk's receive time; when lcm-logplayer replays it to a live mocart-estimator,
# the estimator unpacks the chunks and its poses are mocart-offline's; and mocart-playback with a channel filter and
# a time window publishes only what was asked.
NETNS=1
source "$(dirname "$0")/lib.sh"
"$BIN/mocart-simlog" --sim straight_20m --seed 9 -o sim.lcmlog 2>/dev/null
"$RECORD" rec.lcmlog > rec.out 2>&1 & logger=$!; sleep 0.5   # subscribed before anything is published
sleep 0.5
"$LCM_LOGPLAYER" -s 10 sim.lcmlog
sleep 0.5
kill -INT "$logger"; wait "$logger" || true
"$BIN/mocart-logdiff" -c "ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|GROUND_TRUTH|SESSION_INFO" sim.lcmlog rec.lcmlog > diff.out 2>&1 || { cat diff.out; fail "lcm-logplayer replay differs"; }
pass "lcm-logplayer replayed $(count sim.lcmlog MOCAP_POINTS) mocap frames and all other channels unchanged"
# The recorder took each chunk's messages as messages: counted (its own count is the files'), at their receive times
# (the recording spans the replay's few seconds at -s 10, not the session's 25 s).
"$BIN/mocart-loginfo" sim.lcmlog > sim.info; "$BIN/mocart-loginfo" rec.lcmlog > rec.info || true
events=$(awk 'NR == 1 { print $2 }' sim.info)
chunks=$(awk '$1 == "log" && $2 == "chunks:" { print $3 }' sim.info)
grep -q "\] $chunks log chunks from the bus (LOG_CHUNK) recorded as their $events messages at their receive times" rec.out ||
  { cat rec.out; fail "the recorder did not say it recorded the $chunks chunks as their $events messages"; }
grep -q "^  check: the files hold the [0-9]* bus messages the recorder wrote" rec.info || { cat rec.info; fail "mocart-loginfo: the recorder's count is not the files'"; }
span=$(awk 'NR == 1 { print $(NF - 1) }' rec.info); session=$(awk 'NR == 1 { print $(NF - 1) }' sim.info)
awk -v a="$span" -v b="$session" 'BEGIN { exit !(a < b / 3) }' || fail "the recording spans $span s, the session $session s: not the receive times"
pass "mocart-record recorded the $chunks chunks as their $events messages, at their receive times ($span s of the session's $session s)"
# --channels applies to a chunk's messages (the chunk is taken whatever it says).
"$RECORD" recg.lcmlog --channels 'GYRO' > recg.out 2>&1 & logger=$!; sleep 1
"$LCM_LOGPLAYER" -s 10 sim.lcmlog
sleep 0.5
kill -INT "$logger"; wait "$logger" || true
gyro=$(count sim.lcmlog GYRO)
[[ "$(count recg.lcmlog GYRO)" == "$gyro" && -z "$(count recg.lcmlog ENCODERS)" && -z "$(count recg.lcmlog LOG_CHUNK)" ]] ||
  { "$BIN/mocart-loginfo" recg.lcmlog; fail "--channels GYRO: expected the $gyro GYRO messages only"; }
grep -q "recorded as their $gyro messages at their receive times ($(( events - gyro )) not among --channels left out)" recg.out ||
  { cat recg.out; fail "the recorder did not count the chunks' messages left out by --channels"; }
pass "--channels GYRO over lcm-logplayer's chunks: the $gyro GYRO messages, the other $(( events - gyro )) left out"
# A chunk that does not unpack (one byte of its packed data flipped: its CRC fails) is recorded as it came, counted.
"$RECORD" recb.lcmlog > recb.out 2>&1 & logger=$!; sleep 1
"$ROOT/.venv/bin/python" - sim.lcmlog <<'PY'
import sys, lcm
for e in lcm.EventLog(sys.argv[1], "r"):
    if e.channel == "LOG_CHUNK":
        b = bytearray(e.data); b[-1] ^= 0xFF
        lcm.LCM().publish("LOG_CHUNK", bytes(b))
        break
PY
sleep 0.5
kill -INT "$logger"; wait "$logger" || true
grep -q "\] 1 log chunks from the bus did not unpack: recorded as they came" recb.out || { cat recb.out; fail "the recorder did not count the damaged chunk"; }
"$BIN/mocart-loginfo" recb.lcmlog > recb.info 2>&1 || true
grep -qi "damaged log chunk" recb.info || { cat recb.info; fail "the damaged chunk is not in the recording as it came"; }
pass "a damaged chunk on the bus: recorded as it came, counted ($(grep -oi '[0-9]* damaged log chunk[^,;]*' recb.info | head -1))"

"$BIN/mocart-offline" --no-smooth sim.lcmlog -o expected.lcmlog 2>/dev/null
"$RECORD" rec1.lcmlog & logger=$!
"$BIN/mocart-estimator" > est.out 2>&1 & est=$!
sleep 1   # both subscribed before anything is published
"$LCM_LOGPLAYER" -s 4 sim.lcmlog
sleep 1
kill -TERM "$est"; wait "$est"
kill -INT "$logger"; wait "$logger" || true
# Its closing line has its STATUS counters.
taken=$(grep -o ' log_chunks=[0-9]*' est.out | cut -d= -f2); bad=$(grep -o ' log_chunks_bad=[0-9]*' est.out | cut -d= -f2)
[[ ${taken:-0} -gt 0 && $bad == 0 ]] || fail "the estimator's STATUS: $taken log chunks taken, $bad bad"
"$BIN/mocart-logdiff" expected.lcmlog rec1.lcmlog -c 'CART_POSE_.*|MARKERS_WORLD_POINTS' > diff1.out 2>&1 || { cat diff1.out; fail "the estimator's poses from lcm-logplayer's chunks differ from mocart-offline's"; }
pass "lcm-logplayer's $taken log chunks to a live estimator: its poses and markers == mocart-offline's"

"$RECORD" rec2.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
sleep 0.5
# Paced (the old recorder, lcm-logger, dropped bursts beyond its 30-message queue; tests/integration/recorder.sh replays --fast).
"$BIN/mocart-playback" -s 4 -c 'GYRO' --start 10 --end 12 sim.lcmlog > play.out 2>&1
sleep 0.5
kill -INT "$logger"; wait "$logger" || true
n=$(count rec2.lcmlog GYRO)
[[ -z "$(count rec2.lcmlog ENCODERS)" ]] || fail "channel filter let ENCODERS through"
# 2 s of a 100 Hz gyro (inclusive window): 200 or 201 samples.
[[ "$n" -ge 200 && "$n" -le 201 ]] || fail "expected ~200 gyro messages in a 2 s window, got $n"
pass "mocart-playback channel filter and time window: $n gyro messages, nothing else"
