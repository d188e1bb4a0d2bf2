#!/usr/bin/env bash
# Given real marker files (the Qualisys C3D copied into tests/data; the OpenSim TRC read from ../shared/data when
# present), when mocart-mocap replays them as a live stream, or mocart-fake-qtm streams the C3D to mocart-mocap's
# QTM client, then MOCAP_POINTS carries every frame (its labels on MOCAP_LAYOUT), in metres, in the configured cart frame.
# Two ctest tests (the TRC is one marker file of several, not the test's point; it alone needs ../shared/data):
#   mocap_files.sh        integration.mocap_files      the committed C3D, replayed and through the fake QTM server
#   mocap_files.sh trc    integration.mocap_files.trc  the OpenSim TRC of ../shared/data (Skipped when it is absent)
NETNS=1
source "$(dirname "$0")/lib.sh"
PART="${1:-c3d}"
[[ "$PART" == c3d || "$PART" == trc ]] || fail "unknown part '$PART' (c3d or trc)"
C3D="$ROOT/tests/data/c3d/Qualisys.c3d"
frames() {  # log -> "count first_label first_z_m"
  PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - "$1" <<'PY'
import sys, mocart_markers
ms = list(mocart_markers.log_frames(sys.argv[1], ("MOCAP",)))  # MOCAP_POINTS with its layouts
vis = [k for m in ms for k in m.markers if k.visible]
print(len(ms), ms[0].markers[0].label, "%.3f" % (sum(k.z_m for k in vis) / len(vis)))
PY
}
if [[ "$PART" == trc ]]; then
  need_shared_data
  TRC="$SHARED_DATA/trc/subject01_walk1_treadmill_walk.trc"
  [[ -f "$TRC" ]] || fail "$SHARED_DATA is present but has no $TRC"
  printf "drivers:\n  mocap:\n    source: trc\n    file: %s\n    file_speed: 2\n    rotation_rpy_deg: [90, 0, 0]\n" "$TRC" > trc.yaml
  "$RECORD" trc.lcmlog & logger=$!; started "$logger"; sleep 0.5   # subscribed before anything is published
  sleep 0.3
  "$BIN/mocart-mocap" --config trc.yaml > trc.out 2>&1 || { cat trc.out; fail "trc replay"; }
  sleep 0.3; kill -INT "$logger"; wait "$logger" || true
  read -r n label z < <(frames trc.lcmlog)
  [[ "$n" == 151 ]] || fail "TRC replay: $n frames, expected 151"
  # OpenSim's Y up became the cart's Z up: markers of a standing-height body are on average well above the floor.
  awk -v z="$z" 'BEGIN { exit !(z > 0.4 && z < 1.2) }' || fail "TRC axes: mean marker height $z m"
  pass "TRC replayed live: 151 frames, Y-up converted to Z-up by rotation_rpy_deg (mean height $z m)"
  exit 0
fi

printf "drivers:\n  mocap:\n    source: c3d\n    file: %s\n    file_speed: 2\n" "$C3D" > c3d.yaml
"$RECORD" c3d.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
sleep 0.3
"$BIN/mocart-mocap" --config c3d.yaml > c3d.out 2>&1 || { cat c3d.out; fail "c3d replay"; }
sleep 0.3; kill -INT "$logger"; wait "$logger" || true
read -r n label z < <(frames c3d.lcmlog)
[[ "$n" == 340 ]] || fail "C3D replay: $n frames, expected 340"
pass "C3D replayed live: 340 frames at 2x of 55 markers (first label $label, mean marker height $z m)"

coproc FAKE { exec "$BIN/mocart-fake-qtm" --c3d "$C3D" --port 0 --speed 2 2> fake.out; }
read -r _ port <&"${FAKE[0]}"
printf "drivers:\n  mocap:\n    source: qtm\n    port: %s\n    component: 3dres\n" "$port" > q.yaml
"$RECORD" q.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
sleep 0.5   # the recorder subscribes before the stream starts
"$BIN/mocart-mocap" --config q.yaml > q.out 2>&1 & drv=$!
sleep 3   # 340 frames at 2 x 200 Hz
kill -TERM "$drv"; wait "$drv" || true
kill "$FAKE_PID" 2>/dev/null; wait "$FAKE_PID" 2>/dev/null || true
kill -INT "$logger"; wait "$logger" || true
read -r n label z < <(frames q.lcmlog)
[[ "$n" == 340 ]] || { cat q.out; fail "C3D through the fake QTM server: $n frames"; }
"$BIN/mocart-logdiff" c3d.lcmlog q.lcmlog -c MOCAP_POINTS > /dev/null 2>&1 && fail "file and QTM paths cannot be byte-identical (timestamps differ)" || true
pass "C3D streamed by the fake QTM server (3DRes) to mocart-mocap: 340 frames, labels from GetParameters 3D ($label)"
