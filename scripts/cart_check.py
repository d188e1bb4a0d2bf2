"""Account for every message of a cart session from its recording (all the files of the session folder, in order).

Usage: cart_check.py EXPECTED_COUNTS SESSION_DIR
EXPECTED_COUNTS: "CHANNEL N" lines (what the drivers publish in the whole scenario, from mocart-simlog).
For each numbered channel it prints: recorded (distinct seq), missing (holes in the seq numbering, plus numbers
beyond the last recorded for sensor channels), duplicates and seq that went back; then the last CART_POSE_ODOM's
distance, and per process (STATUS) its first and last state and how many pids it had. Output lines:
"CHANNEL recorded R missing M back B dup D expected E first F last L", "status PROCESS first S last S n N pids P",
"final_odom_distance_m X valid V".
MOCAP and MARKERS_WORLD are either form (tools/pylib/mocart_markers.py): MOCAP_POINTS and MARKERS_WORLD_POINTS are
counted under the old names by their seq (a frame is recorded whether or not its layout was); an expected count
may name either.
"""
import glob
import os
import sys

import mocart

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools", "pylib"))
import mocart_log  # noqa: E402
import mocart_markers  # noqa: E402

NUMBERED = {
    "ENCODERS": mocart.encoders_t, "GYRO": mocart.gyro_t, "MOCAP": mocart.mocap_frame_t,
    "GROUND_TRUTH": mocart.ground_truth_t, "CART_POSE_ODOM": mocart.cart_pose_t, "CART_POSE_GYRO": mocart.cart_pose_t,
    "CART_POSE_FUSED": mocart.cart_pose_t, "CART_POSE_FOOT": mocart.cart_pose_t, "MARKERS_WORLD": mocart.markers_world_t,
}


def main():
    expected = {}
    with open(sys.argv[1]) as f:
        for line in f:
            ch, n = line.split()
            base, kind = mocart_markers.base_channel(ch)
            expected[base if kind == "points" else ch] = int(n)
    files = sorted(glob.glob(os.path.join(sys.argv[2], "session*.lcmlog")))
    # session.lcmlog first, then session.00001.lcmlog, ...: the order the recorder wrote them in
    files.sort(key=lambda p: (p.count("."), p))
    seqs = {ch: [] for ch in NUMBERED}
    last_odom = None
    status = {}  # process -> [first state, last state, count, pids]
    for path in files:
        for ev in mocart_log.events(path):
            if ev.channel.startswith("STATUS"):
                m = mocart.status_t.decode(ev.data)
                st = status.setdefault(m.process, [m.state, m.state, 0, []])
                st[1] = m.state
                st[2] += 1
                if m.pid not in st[3]:
                    st[3].append(m.pid)
                continue
            base, kind = mocart_markers.base_channel(ev.channel)
            if kind == "points" and base in seqs:
                seqs[base].append(mocart_markers.header(ev.data)[1])
                continue
            t = NUMBERED.get(ev.channel)
            if t is None:
                continue
            m = t.decode(ev.data)
            seqs[ev.channel].append(m.seq)
            if ev.channel == "CART_POSE_ODOM":
                last_odom = m
    print("files", len(files))
    for ch, s in seqs.items():
        if not s:
            print(f"{ch} recorded 0 missing - back 0 dup 0 expected {expected.get(ch, '-')}")
            continue
        back = sum(1 for a, b in zip(s, s[1:]) if b < a)
        dup = len(s) - len(set(s))
        distinct = sorted(set(s))
        top = max(distinct)
        if ch in expected:
            top = expected[ch] - 1  # a sensor channel's numbering runs 0 .. N-1 over the scenario
        missing = (top + 1) - len([q for q in distinct if 0 <= q <= top])
        print(f"{ch} recorded {len(distinct)} missing {missing} back {back} dup {dup} expected {expected.get(ch, '-')}"
              f" first {distinct[0]} last {distinct[-1]}")
    for proc, (first, last, n, pids) in sorted(status.items()):
        print(f"status {proc} first {first} last {last} n {n} pids {len(pids)}")
    if last_odom is not None:
        print(f"final_odom_distance_m {last_odom.distance_m:.3f} valid {int(last_odom.valid)}")


if __name__ == "__main__":
    main()
