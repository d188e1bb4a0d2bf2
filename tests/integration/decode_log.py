"""Decode every mocart message of an LCM log with the generated Python bindings; print counts per channel, and the
marker frames of MOCAP, MARKERS_WORLD and MARKERS_WORLD_SMOOTHED in either form (tools/pylib/mocart_markers.py:
"marker_frames BASE N", with the frames lost or refused for want of their layout).
Usage: PYTHONPATH=build/lcmtypes/gen python decode_log.py LOG"""
import os
import sys
from collections import Counter

import mocart

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "pylib"))
import mocart_log  # noqa: E402
import mocart_markers  # noqa: E402

types = {t._get_packed_fingerprint(): t for t in (
    mocart.encoders_t, mocart.gyro_t, mocart.mocap_frame_t, mocart.cart_pose_t, mocart.markers_world_t,
    mocart.ground_truth_t, mocart.session_info_t, mocart.status_t, mocart.estimator_ack_t, mocart.raw_bytes_t,
    mocart.log_metadata_t, mocart.recorder_status_t, mocart.clock_ping_t, mocart.clock_pong_t,
    mocart.marker_layout_t, mocart.mocap_points_t, mocart.markers_world_points_t, mocart.log_source_t)}
counts, errors, last, first = Counter(), 0, {}, None
markers = mocart_markers.MarkerFrames()
frames = Counter()
for ev in mocart_log.session_events(sys.argv[1]):
    if first is None:
        first = ev
    for f in markers.feed(ev.channel, ev.data):
        frames[f.channel] += 1
    t = types.get(ev.data[:8])
    if t is None:
        continue
    try:
        msg = t.decode(ev.data)
    except Exception:  # noqa: BLE001 - a bad message is counted, not fatal
        errors += 1
        continue
    counts[(ev.channel, t.__name__)] += 1
    last[ev.channel] = msg
for (ch, name), n in sorted(counts.items()):
    print(ch, name, n, "")
for base in mocart_markers.BASES:
    if frames[base]:
        print("marker_frames", base, frames[base], "")
for line in markers.losses():
    print("marker_losses", line)
g = last.get("CART_POSE_GYRO")
if g is not None:
    print("last gyro pose x=%.3f y=%.3f yaw=%.3f distance=%.2f" % (g.x_m, g.y_m, g.yaw_rad, g.distance_m))
if first is not None and first.channel == "LOG_METADATA":
    m = mocart.log_metadata_t.decode(first.data)
    print("first event LOG_METADATA file_index %d session %016x host %s revision %s" % (
        m.file_index, m.session_id, m.host, m.mocart_revision))
print("decode errors", errors)
