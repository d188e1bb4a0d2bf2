#!/usr/bin/env bash
# Two independent decoders agreeing: given mocart's fake QTM server streaming a simulated walk (with an unknown
# extra component in every frame), Qualisys' own Python client qtm-rt decodes it to frames, and mocart-mocap's
# QTM client receives identical frames (positions, NaN for not seen, labels from GetParameters 3D). The driver
# reconnects when the server goes away, and re-parsing its raw capture reproduces its MOCAP_POINTS and MOCAP_LAYOUT messages.
NETNS=1
source "$(dirname "$0")/lib.sh"
PY="$ROOT/.venv/bin/python"
coproc FAKE { exec "$BIN/mocart-fake-qtm" --sim straight_20m --seed 2 --port 0 --frames 300 --extra-component 2> fake.out; }
read -r _ port <&"${FAKE[0]}"
[[ -n "$port" ]] || fail "fake server did not start"
"$PY" - "$port" > qtmrt.json <<'PY' || fail "qtm-rt client failed"
import asyncio, json, math, sys
import qtm_rt
async def main():
    conn = await qtm_rt.connect("127.0.0.1", port=int(sys.argv[1]), version="1.25")
    assert conn is not None, "qtm-rt could not connect"
    xml = await conn.get_parameters(parameters=["3d"])
    labels = [n.split("</Name>")[0] for n in xml.decode().split("<Name>")[1:]]
    frames, done = [], asyncio.get_event_loop().create_future()
    def on_packet(p):
        _, markers = p.get_3d_markers()
        frames.append({"frame": p.framenumber, "markers": [[None if math.isnan(v) else v for v in (m.x, m.y, m.z)] for m in markers]})
        if len(frames) == 200 and not done.done():
            done.set_result(True)
    await conn.stream_frames(components=["3d"], on_packet=on_packet)
    await asyncio.wait_for(done, 10)
    await conn.stream_frames_stop()
    conn.disconnect()
    print(json.dumps({"labels": labels, "frames": frames}))
asyncio.run(main())
PY
pass "qtm-rt decoded $("$PY" -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["frames"]))' qtmrt.json) frames from the fake server"

cat > qtm.yaml <<YAML
drivers:
  mocap:
    source: qtm
    host: 127.0.0.1
    port: $port
    component: 3d
    raw_capture: true
YAML
"$RECORD" rec.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
sleep 0.5   # the recorder subscribes before the stream starts
"$BIN/mocart-mocap" --config qtm.yaml > mocap.out 2>&1 & drv=$!
sleep 3.6   # 300 frames at 100 Hz
kill "$FAKE_PID" 2>/dev/null; wait "$FAKE_PID" 2>/dev/null || true
# The server comes back on the same port: the driver must reconnect by itself.
"$BIN/mocart-fake-qtm" --sim straight_20m --seed 2 --port "$port" --frames 50 > /dev/null 2> fake2.out & fake2=$!
sleep 3
kill -TERM "$drv"; wait "$drv" || fail "driver exit code"
kill "$fake2"; wait "$fake2" 2>/dev/null || true
kill -INT "$logger"; wait "$logger" || true
grep -q "reconnects=1" mocap.out || { cat mocap.out; fail "no reconnect counted"; }
grep -q "skipped_components=[1-9]" mocap.out || { cat mocap.out; fail "unknown components not counted as skipped"; }
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$PY" - rec.lcmlog qtmrt.json <<'PY' || fail "frames differ"
import json, math, sys, mocart_markers
ref = json.load(open(sys.argv[2]))
ours = {}
for m in mocart_markers.log_frames(sys.argv[1], ("MOCAP",)):  # MOCAP_POINTS with its layouts
    ours.setdefault(m.frame_number, m)   # the first session's frames 1..300
n = 0
for f in ref["frames"]:
    m = ours[f["frame"]]
    assert [k.label for k in m.markers] == ref["labels"], "labels"
    for k, r in zip(m.markers, f["markers"]):
        if r[0] is None:
            assert not k.visible, (f["frame"], k.label)
        else:
            assert k.visible
            for a, b in zip((k.x_m, k.y_m, k.z_m), r):  # mm; on the wire in micrometres (within half of one)
                assert abs(a * 1000.0 - b) < 5e-4 + 1e-4, (f["frame"], k.label, a, b)
    n += 1
hidden = sum(1 for f in ref["frames"] for r in f["markers"] if r[0] is None)
print("ok: %d frames identical between qtm-rt and mocart-mocap (%d markers not seen in both)" % (n, hidden))
PY
pass "mocart-mocap and qtm-rt agree; the driver reconnected when the server came back"
"$BIN/mocart-reparse" rec.lcmlog -o reparsed.lcmlog --config qtm.yaml > reparse.out 2>&1
"$BIN/mocart-logdiff" rec.lcmlog reparsed.lcmlog -c 'MOCAP_POINTS|MOCAP_LAYOUT' > diff.out 2>&1 || { cat diff.out reparse.out; fail "re-parsed RAW_MOCAP differs"; }
pass "re-parsing RAW_MOCAP reproduces all $(count rec.lcmlog MOCAP_POINTS) MOCAP_POINTS and $(count rec.lcmlog MOCAP_LAYOUT) MOCAP_LAYOUT messages"
