#!/usr/bin/env bash
# Given a live estimator on a private bus, when malformed and absurd messages arrive on ENCODERS, GYRO and MOCAP
# (random bytes, valid fingerprints with random bodies, stamps of 10^18 and int64 extremes, NaN/Inf/1e300 gyro
# values, frames claiming 2^31 or 50 M markers, label lengths of INT32_MIN and 0, a 6 kB label, a marker at 1e308 m)
# each published on its own, then a burst of random junk, then a clean 20 m session replayed at 4x,
# then the estimator acknowledges every one of them within 10 ms, stays up, and its poses of the clean session equal
# those of mocart-offline on the clean log alone: the junk changed nothing.
NETNS=1
source "$(dirname "$0")/lib.sh"
"$BIN/mocart-simlog" --sim straight_20m --seed 2 -o clean.lcmlog 2>/dev/null
"$BIN/mocart-offline" --no-smooth clean.lcmlog -o expected.lcmlog 2>/dev/null
"$RECORD" rec.lcmlog & logger=$!
# --speed 4: the clean session is replayed at 4x (below); the reorder window is stretched alike, so an input held up
# by a busy machine gets the wall-clock allowance it has at the real rate (as tools/mocart-session does).
"$BIN/mocart-estimator" --ack --speed 4 > est.out 2>&1 & est=$!
started "$logger" "$est"
sleep 0.7
PYTHONPATH="$ROOT/build/lcmtypes/gen" "$ROOT/.venv/bin/python" "$(dirname "$(realpath "$0")")/hostile_input.py" \
  --stall-ms 10 > hostile.out 2>&1 || { cat hostile.out; cat est.out; fail "junk crashed or stalled the estimator"; }
kill -0 "$est" 2>/dev/null || { cat est.out; fail "the estimator died"; }
sed 's/^/  /' hostile.out
pass "every malformed message acknowledged within 10 ms; $(tail -2 hostile.out | head -1)"
"$BIN/mocart-playback" --speed 4 -c 'ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|SESSION_INFO|GROUND_TRUTH' clean.lcmlog > play.out 2>&1 || { cat play.out; fail "playback failed"; }
sleep 1
kill -TERM "$est"; wait "$est" || fail "estimator exit code $?"
kill -INT "$logger"; wait "$logger" || true
"$BIN/mocart-logdiff" --by-seq expected.lcmlog rec.lcmlog -c 'CART_POSE_.*|MARKERS_WORLD_POINTS|MARKERS_WORLD_LAYOUT' > diff.out 2>&1 || { cat diff.out; grep -oE "late_processed_[a-z]+=[0-9]+" est.out | sort | uniq -c; fail "the clean session's poses differ after the junk"; }
pass "clean session after the junk == offline on the clean log alone: $(tail -1 diff.out | sed 's/.*\] //')"
summary=$(grep -o 'stopped (.*' est.out)
for k in decode_errors quarantined_encoders quarantined_gyro quarantined_mocap; do
  v=$(grep -o " $k=[0-9]*" <<< "$summary" | cut -d= -f2)
  [[ -n "$v" && "$v" -gt 0 ]] || { echo "$summary"; fail "counter $k not counted (${v:-missing})"; }
done
pass "junk counted: $(grep -oE ' (decode_errors|quarantined_[a-z]+)=[0-9]+' <<< "$summary" | tr -d '\n')"
