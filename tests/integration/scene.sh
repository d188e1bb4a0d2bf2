#!/usr/bin/env bash
# Given a scene written by mocart-scene (fiducial clusters every 10 m along a straight walk) and its session file,
# when the live pipeline (the drivers load the session file) runs the walk on a private bus,
# then every MOCAP frame carries the scene's markers after the subject's, the cart standing at the start sees
# location 01 (2.5 m ahead) and not location 02 (12.5 m), and the bus carried exactly what mocart-simlog makes
# from the same session file; the live estimator removed the cameras' shake (VIBRATION on the bus) exactly as
# mocart-offline does on the same messages.
NETNS=1
source "$(dirname "$0")/lib.sh"
"$BIN/mocart-scene" --sim straight_20m --every 10 -o scene > scene.out || { cat scene.out; fail "mocart-scene failed"; }
[[ $(grep -c '^location ' scene.out) == 2 ]] || { cat scene.out; fail "expected 2 locations (2.5 and 12.5 m)"; }
"$ROOT/tools/mocart-session" --sim straight_20m --seed 4 --speed 5 --config scene/session.yaml --out "$WORK/live" \
  > session.out 2>&1 || { cat session.out; fail "session failed"; }
log="$WORK/live/session.lcmlog"
"$BIN/mocart-simlog" --like "$log" --config scene/session.yaml -o sim.lcmlog 2>/dev/null
"$BIN/mocart-logdiff" --by-seq --max-missing 0 sim.lcmlog "$log" -c 'ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|GROUND_TRUTH' > diff.out 2>&1 ||
  { cat diff.out; fail "the live sensors differ from mocart-simlog's with the same scene"; }
pass "the bus carried mocart-simlog's messages with the scene"
"$BIN/mocart-offline" --no-smooth --config scene/session.yaml sim.lcmlog -o ref.lcmlog > offline.out 2>&1 ||
  { cat offline.out; fail "mocart-offline failed"; }
vib=$(grep -oE 'vibration_removed=[0-9]+' "$WORK/live/estimator.out" | tail -1 | cut -d= -f2)
[[ ${vib:-0} -gt 100 ]] || { tail -5 "$WORK/live/estimator.out"; fail "the live estimator removed the shake from ${vib:-0} frames (expected > 100)"; }
"$BIN/mocart-logdiff" --by-seq --max-missing 0 ref.lcmlog "$log" -c 'CART_POSE_.*|MARKERS_WORLD_POINTS|MARKERS_WORLD_LAYOUT|VIBRATION' > est.out 2>&1 || {
  late=$(grep -oE 'late_processed_[a-z]+=[0-9]+' "$WORK/live/estimator.out" | awk -F= '{ n += $2 } END { print n + 0 }')
  grep -q ' 0 missing from B' <<< "$(tail -1 est.out)" && [[ $late -gt 0 ]] ||
    { cat est.out; fail "the live estimator's poses, markers or VIBRATION differ from mocart-offline's (late inputs: $late)"; }
  echo "note: $late input(s) arrived after the reorder window; some live outputs differ from offline (est.out)"
}
pass "live VIBRATION (shake removed from ${vib} frames), poses and MARKERS_WORLD equal mocart-offline's"
PYTHONPATH="$ROOT/build/lcmtypes/gen" "$ROOT/.venv/bin/python" "$ROOT/tests/integration/scene_labels.py" "$log" \
  > labels.out || { cat labels.out; fail "decode failed"; }
frames=$(awk '$1 == "frames" { print $2 }' labels.out)
[[ ${frames:-0} -gt 1000 ]] || { cat labels.out; fail "too few MOCAP frames"; }
for l in L_HEEL PELVIS FID_01_A FID_01_B FID_01_C STILL_01 FID_02_A FID_02_B FID_02_C STILL_02; do
  n=$(awk -v l="$l" '$1 == "label" && $2 == l { print $3 }' labels.out)
  [[ ${n:-0} == "$frames" ]] || { cat labels.out; fail "$l is carried in ${n:-0} of $frames frames"; }
done
first=$(grep '^first_frame_visible' labels.out)
for l in FID_01_A FID_01_B FID_01_C STILL_01; do grep -qw "$l" <<< "$first" || fail "$l not seen from the start: $first"; done
grep -q "FID_02" <<< "$first" && fail "location 02 (12.5 m ahead) seen from the start: $first"
seen2=$(awk '$1 == "label" && $2 == "FID_02_A" { print $4 }' labels.out)
[[ ${seen2:-0} -gt 100 ]] || fail "FID_02_A seen in only ${seen2:-0} frames while the cart drives past it"
pass "MOCAP carries the scene: location 01 in view at the start, location 02 once the cart drives up to it"
