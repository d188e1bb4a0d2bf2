"""Publishes malformed and absurd messages on ENCODERS, GYRO and MOCAP, one at a time, and measures how long the
live estimator (started with --ack) takes to acknowledge each: a message that crashes or stalls it shows as a
missing or late acknowledgement. Then a burst of random junk. Exit 1 if the estimator stopped answering or any
message stalled it. The compact marker channels (MOCAP_POINTS, MOCAP_LAYOUT: issue 27) get their own cases and
burst share once a well-formed message of each is acknowledged (an estimator that does not read them yet: skipped,
said so).

usage: hostile_input.py [--stall-ms 10] [--tries 3]   (LCM_DEFAULT_URL selects the bus; PYTHONPATH has mocart)
"""
import argparse
import math
import random
import struct
import sys
import time

import lcm
from mocart import encoders_t, estimator_ack_t, gyro_t, marker_layout_t, marker_t, mocap_frame_t, mocap_points_t


def fingerprint(cls):
    return cls._get_packed_fingerprint()


def encoder(utime, seq, left=0, right=0):
    m = encoders_t()
    m.utime, m.seq, m.recv_utime, m.left_count, m.right_count = utime, seq, utime, left, right
    return m.encode()


def gyro(utime, seq, rate, delta=float("nan"), dt=0.01):
    m = gyro_t()
    m.utime, m.seq, m.recv_utime = utime, seq, utime
    m.yaw_rate_radps, m.delta_angle_rad, m.dt_s, m.valid, m.temperature_c = rate, delta, dt, True, float("nan")
    return m.encode()


def frame(utime, seq, markers):
    m = mocap_frame_t()
    m.utime, m.seq, m.frame_number, m.recv_utime = utime, seq, seq, utime
    m.markers = markers
    m.num_markers = len(markers)
    return m.encode()


def marker(label, x=0.1, y=0.2, z=0.0):
    k = marker_t()
    k.label, k.id, k.x_m, k.y_m, k.z_m, k.visible, k.residual_m = label, 1, x, y, z, True, 0.0
    return k


def frame_header(utime, seq, num_markers):
    """The fixed part of a mocap_frame_t, claiming num_markers markers (none follow unless appended)."""
    return fingerprint(mocap_frame_t) + struct.pack(">qqqqqi", utime, seq, seq, 0, utime, num_markers)


def layout_msg(labels, ids, layout_id=None):
    m = marker_layout_t()
    m.utime, m.seq, m.num_markers, m.labels, m.ids = 0, 0, len(labels), list(labels), list(ids)
    m.layout_id = layout_hash(labels, ids) if layout_id is None else layout_id
    return m.encode()


def layout_hash(labels, ids):
    """compact_markers.cpp's layout_id: FNV-1a 64 over the count, the labels with their NUL and the ids (LE)."""
    h = 14695981039346656037
    raw = struct.pack("<I", len(labels)) + b"".join(s.encode() + b"\0" for s in labels) + \
        struct.pack("<%di" % len(ids), *ids)
    for b in raw:
        h = ((h ^ b) * 1099511628211) & (2**64 - 1)
    return h - 2**64 if h >> 63 else h


def points(utime, seq, layout_id, xs, ys=None, zs=None, res=None):
    m = mocap_points_t()
    n = len(xs)
    m.utime, m.seq, m.frame_number, m.recv_utime, m.layout_id, m.num_markers = utime, seq, seq, utime, layout_id, n
    m.x_um, m.y_um, m.z_um = list(xs), list(ys or [0] * n), list(zs or [0] * n)
    m.residual_50um = bytes(res or [0] * n)
    return m.encode()


def compact_cases(now):
    """The compact channels' cases: (name, channel, bytes), for an estimator that reads them."""
    lid = layout_hash(["L_HEEL"], [1])
    good = points(now, 20, lid, [100000], [200000])
    header_at = 8 + 6 * 8  # the count after the fixed part of a mocap_points_t
    return [
        ("random bytes (MOCAP_POINTS)", "MOCAP_POINTS", bytes(random.getrandbits(8) for _ in range(300))),
        ("random bytes (MOCAP_LAYOUT)", "MOCAP_LAYOUT", bytes(random.getrandbits(8) for _ in range(300))),
        ("points fingerprint, random body", "MOCAP_POINTS", fingerprint(mocap_points_t) + random.randbytes(400)),
        ("layout fingerprint, random body", "MOCAP_LAYOUT", fingerprint(marker_layout_t) + random.randbytes(400)),
        ("layout whose id is not its content's", "MOCAP_LAYOUT", layout_msg(["L_HEEL"], [1], lid + 1)),
        ("layout claiming 2^31 markers", "MOCAP_LAYOUT",
         fingerprint(marker_layout_t) + struct.pack(">qqqi", now, 1, lid, 2**31 - 1)),
        ("layout label length INT32_MIN", "MOCAP_LAYOUT",
         fingerprint(marker_layout_t) + struct.pack(">qqqii", now, 2, lid, 1, -2**31) + b"\0" * 8),
        ("layout of 4096 6-byte labels", "MOCAP_LAYOUT", layout_msg(["M%04d" % i for i in range(4096)],
                                                                     list(range(4096)))),
        ("the layout, then points of it", "MOCAP_LAYOUT", layout_msg(["L_HEEL"], [1])),
        ("points of the layout", "MOCAP_POINTS", good),
        ("points of an unknown layout", "MOCAP_POINTS", points(now, 21, lid ^ 1, [1])),
        ("points, 2 markers under a 1-marker layout", "MOCAP_POINTS", points(now, 22, lid, [1, 2])),
        ("points claiming 2^31 markers", "MOCAP_POINTS",
         good[:header_at] + struct.pack(">i", 2**31 - 1) + good[header_at + 4:]),
        ("points at int32 extremes", "MOCAP_POINTS", points(now, 23, lid, [2**31 - 1], [-2**31 + 1], [2**31 - 1],
                                                            [254])),
        ("truncated points", "MOCAP_POINTS", good[:-1]),
    ]


def cases(now):
    one = frame(now, 1, [marker("L_HEEL")])
    # The label-length field of the first marker sits right after the frame's fixed part (8 + 5*8 + 4 bytes).
    label_at = 8 + 5 * 8 + 4
    int32_min_label = one[:label_at] + struct.pack(">i", -2**31) + one[label_at + 4:]
    int32_min_label = int32_min_label[:96].ljust(96, b"\0")
    zero_label = one[:label_at] + struct.pack(">i", 0) + one[label_at + 4:]
    return [
        ("random bytes (ENCODERS)", "ENCODERS", bytes(random.getrandbits(8) for _ in range(64))),
        ("random bytes (MOCAP)", "MOCAP", bytes(random.getrandbits(8) for _ in range(300))),
        ("encoders fingerprint, random body", "ENCODERS", fingerprint(encoders_t) + random.randbytes(52)),
        ("gyro fingerprint, random body", "GYRO", fingerprint(gyro_t) + random.randbytes(61)),
        ("mocap fingerprint, random body", "MOCAP", fingerprint(mocap_frame_t) + random.randbytes(400)),
        ("encoders utime 1e18, huge seq", "ENCODERS", encoder(10**18, 6943070277882193460, 2**62, -2**62)),
        ("encoders int64 extremes", "ENCODERS", encoder(-2**63, 2**63 - 1, -2**63, 2**63 - 1)),
        ("gyro NaN rate", "GYRO", gyro(now, 5, float("nan"))),
        ("gyro Inf rate and delta", "GYRO", gyro(now, 6, float("inf"), float("-inf"))),
        ("gyro rate 1e300", "GYRO", gyro(now, 7, 1e300, 1e300)),
        ("frame claiming 2^31 markers", "MOCAP", frame_header(now, 9, 2**31 - 1)),
        ("frame claiming 50 M markers in 99 bytes", "MOCAP", frame_header(now, 10, 50_000_000).ljust(99, b"\1")),
        ("marker label length INT32_MIN (96 bytes)", "MOCAP", int32_min_label),
        ("marker label length 0", "MOCAP", zero_label),
        ("6 kB label", "MOCAP", frame(now, 11, [marker("x" * 6000)])),
        ("marker at 1e308 m", "MOCAP", frame(now, 12, [marker("L_TOE", 1e308, -1e308, math.inf)])),
        ("truncated frame", "MOCAP", one[:-7]),
        ("empty message", "GYRO", b""),
    ]


class Acks:
    def __init__(self, bus):
        self.bus = bus
        self.handled = None
        # Unlimited queue: LCM's default (30) drops the newest acknowledgements while a round is being sent.
        bus.subscribe("ESTIMATOR_ACK", self.on_ack).set_queue_capacity(0)

    def on_ack(self, channel, data):
        self.handled = estimator_ack_t.decode(data).handled

    def roundtrip(self, channel, data, timeout_s=2.0, also=0):
        """Publish once; seconds until the estimator acknowledges it (and `also` messages published before it
        that were not yet acknowledged), None if it never does."""
        target = None if self.handled is None else self.handled + also + 1
        t0 = time.perf_counter()
        self.bus.publish(channel, data)
        while time.perf_counter() - t0 < timeout_s:
            self.bus.handle_timeout(5)
            if self.handled is not None and (target is None or self.handled >= target):
                return time.perf_counter() - t0
        return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stall-ms", type=float, default=10.0, help="longest acceptable acknowledgement time, ms")
    ap.add_argument("--tries", type=int, default=3, help="publications per case; the fastest counts (scheduling noise)")
    ap.add_argument("--burst", type=int, default=300, help="random junk messages per channel after the cases")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    random.seed(a.seed)
    bus = lcm.LCM()
    acks = Acks(bus)
    now = int(time.time() * 1e6)
    # A first harmless message: the estimator is up and acknowledging.
    if acks.roundtrip("GYRO", b"hello", timeout_s=5.0) is None:
        print("FAIL: the estimator does not acknowledge (is it running with --ack?)")
        return 1
    # The compact channels, where the estimator reads them: a well-formed layout and a frame of it acknowledged.
    lid = layout_hash(["L_HEEL"], [1])
    compact = [ch for ch, data in (("MOCAP_LAYOUT", layout_msg(["L_HEEL"], [1])),
                                   ("MOCAP_POINTS", points(now, 0, lid, [100000])))
               if acks.roundtrip(ch, data, timeout_s=2.0) is not None]
    if len(compact) < 2:
        print(f"compact marker channels: {'only ' + ', '.join(compact) if compact else 'neither'} of MOCAP_LAYOUT, "
              f"MOCAP_POINTS acknowledged: their cases skipped (an estimator that does not read them yet)")
    extra = compact_cases(now) if len(compact) == 2 else []
    worst, bad = 0.0, 0
    print(f"{'case':44s} {'bytes':>6s} {'ack ms (fastest of %d)' % a.tries:>22s}")
    for name, channel, data in cases(now) + extra:
        times = [acks.roundtrip(channel, data) for _ in range(a.tries)]
        if any(t is None for t in times):
            print(f"{name:44s} {len(data):6d} {'NO ACK: estimator dead or stalled':>22s}")
            return 1
        best = min(times) * 1e3
        worst = max(worst, best)
        flag = "" if best <= a.stall_ms else "  STALL"
        bad += best > a.stall_ms
        print(f"{name:44s} {len(data):6d} {best:22.2f}{flag}")
    # A burst: random bodies behind each sensor type's fingerprint, and plain random bytes, in rounds of 60
    # (a round fits the socket buffers; the acknowledgement of its last message closes it).
    sent, slowest_round = 0, 0.0
    for _ in range(a.burst // 10):
        t0 = time.perf_counter()
        n = 0
        for _ in range(10):
            burst = [("ENCODERS", encoders_t, 52), ("GYRO", gyro_t, 61), ("MOCAP", mocap_frame_t, 300)]
            if extra:
                burst += [("MOCAP_POINTS", mocap_points_t, 700), ("MOCAP_LAYOUT", marker_layout_t, 700)]
            for channel, cls, size in burst:
                bus.publish(channel, fingerprint(cls) + random.randbytes(random.randrange(size)))
                bus.publish(channel, random.randbytes(random.randrange(1, 200)))
                n += 2
        if acks.roundtrip("GYRO", b"end of round", timeout_s=10.0, also=n) is None:
            print(f"FAIL: no acknowledgement after a round of {n} junk messages ({sent} before it; "
                  f"the estimator acknowledged {acks.handled} inputs in all)")
            return 1
        sent += n + 1
        slowest_round = max(slowest_round, time.perf_counter() - t0)
    print(f"burst of {sent} random messages in rounds of {n + 1}: slowest round acknowledged in {slowest_round * 1e3:.1f} ms")
    print(f"slowest case {worst:.2f} ms (limit {a.stall_ms} ms); {bad} case(s) over the limit")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
