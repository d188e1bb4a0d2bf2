"""Per marker label of a log's MOCAP frames: how many frames carry it and in how many it is visible, and the labels
visible in the first frame. Usage: PYTHONPATH=build/lcmtypes/gen python scene_labels.py LOG"""
import sys
from collections import Counter

import lcm
import mocart

carried, seen, first, frames = Counter(), Counter(), None, 0
fp = mocart.mocap_frame_t._get_packed_fingerprint()
for ev in lcm.EventLog(sys.argv[1], "r"):
    if ev.channel != "MOCAP" or ev.data[:8] != fp:
        continue
    msg = mocart.mocap_frame_t.decode(ev.data)
    frames += 1
    for m in msg.markers:
        carried[m.label] += 1
        seen[m.label] += bool(m.visible)
    if first is None:
        first = sorted(m.label for m in msg.markers if m.visible)
print("frames", frames)
for label in sorted(carried):
    print("label", label, carried[label], seen[label])
print("first_frame_visible", " ".join(first or []))
