"""Checks a live session's log after the estimator was killed and restarted (tests/integration/estimator_resume.sh):
prints, per estimator output channel, its count, its seq gaps (sum of missing numbers), whether any seq went back or
repeated, the last CART_POSE_ODOM distance_m, the ENCODERS count, and the estimator's last STATUS counters.
MARKERS_WORLD is either form (MARKERS_WORLD or MARKERS_WORLD_POINTS, tools/pylib/mocart_markers.py), counted by its
messages' seq, layout or not.
Usage: PYTHONPATH=build/lcmtypes/gen python resume_check.py LOG"""
import os
import sys

import mocart

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "pylib"))
import mocart_log  # noqa: E402
import mocart_markers  # noqa: E402

POSES = ("CART_POSE_ODOM", "CART_POSE_GYRO", "CART_POSE_FUSED", "CART_POSE_FOOT", "CART_POSE_FOOT_RAW")
seqs = {ch: [] for ch in POSES + ("MARKERS_WORLD",)}
encoders = 0
last_odom = None
gyro_valid_after_gap = []
status = {}
for ev in mocart_log.session_events(sys.argv[1]):
    ch = ev.channel
    if ch == "ENCODERS":
        encoders += 1
    elif ch in POSES:
        m = mocart.cart_pose_t.decode(ev.data)
        seqs[ch].append(m.seq)
        if ch == "CART_POSE_ODOM":
            last_odom = m
        if ch == "CART_POSE_GYRO":
            gyro_valid_after_gap.append((m.seq, m.valid))
    elif mocart_markers.base_channel(ch) in (("MARKERS_WORLD", "frame"), ("MARKERS_WORLD", "points")):
        # seq alone: a frame whose layout was lost is still a message the estimator numbered
        seqs["MARKERS_WORLD"].append(mocart_markers.header(ev.data)[1])
    elif ch.startswith("STATUS"):
        m = mocart.status_t.decode(ev.data)
        if "estimator" in m.process:
            status = dict(zip(m.counter_names, m.counter_values))
for ch, s in seqs.items():
    gaps = sum(b - a - 1 for a, b in zip(s, s[1:]) if b > a + 1)
    back = sum(1 for a, b in zip(s, s[1:]) if b <= a)
    print(f"{ch} n={len(s)} gaps={gaps} back={back}")
print(f"ENCODERS n={encoders}")
print(f"odom_final_distance_m={last_odom.distance_m:.4f}" if last_odom else "odom_final_distance_m=nan")
# The gyro pose right after the restart (first after the largest seq jump): not valid until the next standstill.
g = gyro_valid_after_gap
if len(g) > 1:
    i = max(range(1, len(g)), key=lambda k: g[k][0] - g[k - 1][0])
    print(f"gyro_valid_after_restart={int(g[i][1])}")
    print(f"gyro_valid_at_end={int(g[-1][1])}")
for k in ("resumes", "resume_gap_us", "checkpoints_written", "checkpoint_errors", "gyro_bias_ready"):
    print(f"status_{k}={status.get(k, -1)}")
