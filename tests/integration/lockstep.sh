#!/usr/bin/env bash
# Given a simulated log with backward cart motion (shuttle), when mocart-playback --lockstep --fast feeds it to a
# live estimator over the bus while mocart-record records, then the recorded poses equal mocart-offline's exactly.
NETNS=1
source "$(dirname "$0")/lib.sh"
"$BIN/mocart-simlog" --sim shuttle --seed 3 -o sim.lcmlog 2>/dev/null
"$BIN/mocart-offline" --no-smooth sim.lcmlog -o expected.lcmlog 2>/dev/null
"$RECORD" rec.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
"$BIN/mocart-estimator" --ack > est.out 2>&1 & est=$!
sleep 0.5
"$BIN/mocart-playback" --lockstep --fast sim.lcmlog > play.out 2>&1 || { cat play.out; fail "playback reported acknowledgement timeouts"; }
sleep 0.5
kill -TERM "$est"; wait "$est"
kill -INT "$logger"; wait "$logger" || true
grep -q "0 acknowledgement timeouts" play.out || { cat play.out; fail "no acknowledgement summary"; }
"$BIN/mocart-logdiff" expected.lcmlog rec.lcmlog -c 'CART_POSE_.*|MARKERS_WORLD_POINTS|MARKERS_WORLD_LAYOUT' > diff.out 2>&1 || { cat diff.out; fail "lockstep replay differs from offline"; }
pass "lockstep replay of $(count sim.lcmlog ENCODERS) encoder / $(count sim.lcmlog MOCAP_POINTS) mocap messages == offline, pose for pose"
