#!/usr/bin/env bash
# Given a mocart log, when the stock lcm-logplayer replays it and mocart-record records it again, then every
# message arrives unchanged (mocart logs are ordinary LCM logs), and mocart-playback with a channel filter and a
# time window publishes only what was asked.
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
