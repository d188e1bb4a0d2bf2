"""Per marker label of a log's MOCAP frames (MOCAP, or MOCAP_POINTS with its layouts: tools/pylib/mocart_markers.py):
how many frames carry it and in how many it is visible, and the labels visible in the first frame.
Usage: PYTHONPATH=build/lcmtypes/gen python scene_labels.py LOG"""
import os
import sys
from collections import Counter

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "pylib"))
import mocart_markers  # noqa: E402

carried, seen, first, frames = Counter(), Counter(), None, 0
for f in mocart_markers.log_frames(sys.argv[1], ("MOCAP",)):
    frames += 1
    vis = f.columns()[3]
    for label, v in zip(f.labels, vis):
        carried[label] += 1
        seen[label] += bool(v)
    if first is None:
        first = sorted(label for label, v in zip(f.labels, vis) if v)
print("frames", frames)
for label in sorted(carried):
    print("label", label, carried[label], seen[label])
print("first_frame_visible", " ".join(first or []))
