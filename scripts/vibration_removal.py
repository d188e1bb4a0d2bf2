"""The cameras' shake, removed (docs/vibration_removal.md): how still the unsurveyed check markers are and how noisy
the foot method's speed is, with the removal on and off.

Usage: vibration_removal.py ON.lcmlog OFF.lcmlog
ON, OFF: mocart-offline's output of one simulated session with estimator.vibration.enabled true and false.

For every check marker STILL_* (never a reference): its world position (MARKERS_WORLD: live; MARKERS_WORLD_SMOOTHED:
offline) high-pass filtered (4th-order Butterworth, 5 Hz, forward-backward, as mocart-eval, per stretch of at least 3 s in view),
the s.d. per axis, with the cart still (true speed < 0.01 m/s) and moving (> 0.5 m/s); raw = the OFF log's. The
*_truth_placed rows place the same cart-frame positions with GROUND_TRUTH's pose instead of the estimated one: the
shake alone (the estimated pose's own motion, e.g. a filter update while the cart stands, left out).
Then the foot method's speed noise: CART_POSE_FOOT_RAW forward speed minus GROUND_TRUTH's, s.d., on frames with a
reference in view (ON's VIBRATION valid). Output lines: "still_sd_mm STATE SOURCE x y z max n" and
"foot_speed_sd_mps on|off SD n". The world markers are either form (MARKERS_WORLD or MARKERS_WORLD_POINTS with its
layouts, and the smoothed ones alike: tools/pylib/mocart_markers.py).
"""
import os
import sys
from collections import defaultdict

import mocart
import numpy as np
from scipy.signal import butter, sosfiltfilt

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools", "pylib"))
import mocart_log  # noqa: E402
import mocart_markers  # noqa: E402

RATE_HZ = 100.0
CUTOFF_HZ = 5.0
ORDER = 4  # the same filter as mocart-eval's vibration section (docs/vibration.md)
MIN_STRETCH_S = 3.0


def read(path):
    d = {"speed": {}, "truth": {}, "foot": {}, "vib": {}, "vib_s": {}}
    for k in ("live", "offline", "live_truth", "offline_truth"):
        d[k] = defaultdict(list)
    frames = []
    world = mocart_markers.MarkerFrames(("MARKERS_WORLD", "MARKERS_WORLD_SMOOTHED"))
    for ev in mocart_log.session_events(path):
        if ev.channel in world.channels:
            frames.extend((f.channel, f) for f in world.feed(ev.channel, ev.data))
        elif ev.channel == "GROUND_TRUTH":
            m = mocart.ground_truth_t.decode(ev.data)
            d["speed"][m.utime] = m.forward_speed_mps
            d["truth"][m.utime] = (m.x_m, m.y_m, m.yaw_rad)
        elif ev.channel == "CART_POSE_FOOT_RAW":
            m = mocart.cart_pose_t.decode(ev.data)
            if m.valid:
                d["foot"][m.utime] = m.forward_speed_mps
        elif ev.channel in ("VIBRATION", "VIBRATION_SMOOTHED"):
            m = mocart.vibration_t.decode(ev.data)
            d["vib" if ev.channel == "VIBRATION" else "vib_s"][m.utime] = m
    for line in world.losses():
        print("note: %s: world marker frames lost or refused: %s" % (path, line), file=sys.stderr)
    for ch, m in frames:
        key = "live" if ch == "MARKERS_WORLD" else "offline"
        truth = d["truth"].get(m.utime)
        c, s = np.cos(m.cart_yaw_rad), np.sin(m.cart_yaw_rad)
        xs, ys, zs, vis, _ = m.columns()  # positions by column: no object per marker
        for label, x, y, z, v in zip(m.labels, xs, ys, zs, vis):
            if not (label.startswith("STILL_") and v):
                continue
            d[key][label].append((m.utime, x, y, z))
            if truth is None:
                continue
            # The same cart-frame position placed with the true pose: the shake (and what removing it left) alone,
            # without the estimated pose's own error.
            dx, dy = x - m.cart_x_m, y - m.cart_y_m
            px, py = c * dx + s * dy, -s * dx + c * dy
            tc, ts = np.cos(truth[2]), np.sin(truth[2])
            d[key + "_truth"][label].append((m.utime, truth[0] + tc * px - ts * py, truth[1] + ts * px + tc * py, z))
    return d


def highpassed(samples, speed):
    """{state: [N x 3 high-passed positions]} over the stretches of one marker."""
    out = {"still": [], "moving": []}
    if not samples:
        return out
    a = np.array(samples)
    t = a[:, 0]
    breaks = np.where(np.diff(t) > 1.5e6 / RATE_HZ)[0] + 1
    sos = butter(ORDER, CUTOFF_HZ, btype="highpass", fs=RATE_HZ, output="sos")
    for seg in np.split(np.arange(len(t)), breaks):
        if len(seg) < MIN_STRETCH_S * RATE_HZ:
            continue
        hp = sosfiltfilt(sos, a[seg, 1:4], axis=0)
        v = np.array([speed.get(int(u), np.nan) for u in t[seg]])
        # Leave out a second at each end (the filter's edge effects).
        edge = int(RATE_HZ)
        keep = np.zeros(len(seg), bool)
        keep[edge:len(seg) - edge] = True
        out["still"].append(hp[keep & (np.abs(v) < 0.01)])
        out["moving"].append(hp[keep & (np.abs(v) > 0.5)])
    return out


def sds(d, key, speed):
    res = {"still": [], "moving": []}
    for label, s in d[key].items():
        for state, parts in highpassed(s, speed).items():
            res[state].extend(parts)
    return {st: (np.concatenate(p) if p else np.zeros((0, 3))) for st, p in res.items()}


def main():
    on, off = read(sys.argv[1]), read(sys.argv[2])
    speed = on["speed"]
    for state in ("still", "moving"):
        for name, d, key in (("raw_live", off, "live"), ("live", on, "live"), ("raw_offline", off, "offline"),
                             ("offline", on, "offline"), ("raw_truth_placed", off, "live_truth"),
                             ("live_truth_placed", on, "live_truth"), ("offline_truth_placed", on, "offline_truth")):
            x = sds(d, key, speed)[state]
            if len(x) < 2:
                print(f"still_sd_mm {state} {name} - - - - 0")
                continue
            s = 1e3 * x.std(axis=0, ddof=1)
            print(f"still_sd_mm {state} {name} {s[0]:.3f} {s[1]:.3f} {s[2]:.3f} {s.max():.3f} {len(x)}")
    in_view = {u for u, m in on["vib"].items() if m.valid}
    for name, d in (("on", on), ("off", off)):
        e = [v - speed[u] for u, v in d["foot"].items() if u in in_view and u in speed and abs(speed[u]) > 0.5]
        print(f"foot_speed_sd_mps {name} {np.std(e, ddof=1):.4f} {len(e)}" if len(e) > 1 else f"foot_speed_sd_mps {name} - 0")
    n_live = sum(1 for m in on["vib"].values() if m.applied)
    n_off = sum(1 for m in on["vib_s"].values() if m.applied)
    print(f"vibration_messages live {len(on['vib'])} applied {n_live} offline {len(on['vib_s'])} applied {n_off}")


if __name__ == "__main__":
    main()
