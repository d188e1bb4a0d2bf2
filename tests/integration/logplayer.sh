#!/usr/bin/env bash
# Given a mocart log (its events in log chunks, lcmtypes/README.md), when the stock lcm-logplayer replays it and
# mocart-record records it again, then every message arrives unchanged (mocart logs are ordinary LCM logs: the chunks
# go as LOG_CHUNK messages, mocart's readers unpack them); when lcm-logplayer replays it to a live mocart-estimator,
# the estimator unpacks the chunks and its poses are mocart-offline's; and mocart-playback with a channel filter and
# a time window publishes only what was asked.
NETNS=1
source "$(dirname "$0")/lib.sh"
"$BIN/mocart-simlog" --sim straight_20m --seed 9 -o sim.lcmlog 2>/dev/null
"$RECORD" rec.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
sleep 0.5
"$LCM_LOGPLAYER" -s 10 sim.lcmlog
sleep 0.5
kill -INT "$logger"; wait "$logger" || true
"$BIN/mocart-logdiff" -c "ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|GROUND_TRUTH|SESSION_INFO" sim.lcmlog rec.lcmlog > diff.out 2>&1 || { cat diff.out; fail "lcm-logplayer replay differs"; }
pass "lcm-logplayer replayed $(count sim.lcmlog MOCAP_POINTS) mocap frames and all other channels unchanged"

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
