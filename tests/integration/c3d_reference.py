"""mocart's reading of a C3D file against the independent pure-Python `c3d` reader (tests/integration/c3d_org.sh).

The `c3d` package shares no code with mocart (mocart reads through ezc3d and its own processor converter). Its
reading of FILE: POINT:USED points per frame, the first POINT:USED labels, coordinates scaled by POINT:SCALE (integer
data) in POINT:UNITS, a point valid when its 4th word is not negative, the residual its low byte x |POINT:SCALE|.

    c3d_reference.py dump DUMP FILE [DUMP FILE ...]   mocart-c3d dump's text (metres) against FILE, each pair
    c3d_reference.py log LOG FILE     the MOCAP frames of an LCM log (mocart-import's output, or mocart-mocap's
                                      replay of FILE as recorded), the file's frame = the cart frame
    c3d_reference.py export LOG C3D   mocart-export's C3D against the log's MARKERS_WORLD_SMOOTHED (what it wrote)

The log's frames are read in either form (tools/pylib/mocart_markers.py): MOCAP or MOCAP_POINTS, and so on; the
compact form's integer micrometres and 50 um residual steps widen the log mode's limits by half a step.

Prints what it compared and the largest differences; exit 1 on a difference beyond float precision (a float32 of a
value in mm: 2^-24 of it, twice for the mm -> m product), a different validity, label or count.
"""
import math
import os
import sys
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "pylib"))

REL = 2.0 ** -22  # float32 storage (2^-24 relative), its mm -> m scaling and printing: a few float32 ulps


def reference(path):
    """(labels, rate, unit scale to m, frames: list of (xyz m [n x 3] NaN if invalid, residual m [n])) by c3d."""
    import c3d
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = c3d.Reader(f)
        used = r.point_used
        labels = [s.strip() for s in r.point_labels][:used]
        units = r.get("POINT:UNITS").string_value.strip() if r.get("POINT:UNITS") else "mm"
        to_m = {"mm": 1e-3, "m": 1.0, "cm": 1e-2}[units]
        frames = []
        for _, pts, _ in r.read_frames(check_nan=False):
            xyz = pts[:used, :3].astype(float) * to_m
            res = pts[:used, 3].astype(float) * to_m
            xyz[pts[:used, 3] < 0] = np.nan
            res[pts[:used, 3] < 0] = np.nan
            frames.append((xyz, res))
        return labels, float(r.point_rate), frames


def parse_dump(path):
    labels, frames, rate = [], [], None
    for line in open(path):
        w = line.split()
        if not w:
            continue
        if w[0] == "rate":
            rate = float(w[1])
        elif w[0] == "label":
            labels.append(line.rstrip("\n")[len("label "):].strip())
        elif w[0] == "frame":
            frames.append([])
        elif w[0][0].isdigit() and frames is not None and len(w) == 5:
            frames[-1].append([float(v) for v in w[1:]])
    return labels, rate, [(np.array(f)[:, :3], np.array(f)[:, 3]) for f in frames]


def parse_log(path, channel):
    """(labels of the first frame, frames as reference() gives them, whether any frame was of the compact form) of
    a base channel's frames (MOCAP, MARKERS_WORLD_SMOOTHED), old form or compact."""
    import mocart_markers
    r = mocart_markers.MarkerFrames((channel,))
    labels, frames, compact = None, [], False
    for f in mocart_markers.log_frames(path, reader=r):
        if labels is None:
            labels = list(f.labels)
        compact |= f.compact
        x, y, z, vis, res = f.columns()
        hidden = ~np.array(vis, dtype=bool)
        xyz = np.array([x, y, z], dtype=float).T.reshape(-1, 3)
        xyz[hidden] = np.nan
        res = np.array(res, dtype=float)
        res[hidden] = np.nan
        frames.append((xyz, res))
    for line in r.losses():
        print("note: %s frames lost or refused: %s" % (channel, line))
    return labels or [], frames, compact


def compare(name, got_labels, got, ref_labels, ref, tol_rel=REL, tol_abs=0.0, residuals=True, res_abs=0.0,
            res_max=math.inf):
    """Marker by marker; returns a list of failures. res_abs, res_max: the residuals' step and largest value (the
    compact form's 50 um and 12.7 mm)."""
    bad = []
    if got_labels != ref_labels:
        bad.append("%s: labels %s, the c3d reader's %s" % (name, got_labels, ref_labels))
    if len(got) != len(ref):
        bad.append("%s: %d frames, the c3d reader's %d" % (name, len(got), len(ref)))
        return bad
    worst, worst_res, seen, n = 0.0, 0.0, 0, 0
    for i, ((gx, gr), (rx, rr)) in enumerate(zip(got, ref)):
        if gx.shape != rx.shape:
            bad.append("%s: frame %d has %d markers, the c3d reader's %d" % (name, i, len(gx), len(rx)))
            break
        if not np.array_equal(np.isnan(gx[:, 0]), np.isnan(rx[:, 0])):
            bad.append("%s: frame %d: visibility differs" % (name, i))
            break
        ok = ~np.isnan(rx[:, 0])
        seen += int(ok.sum())
        n += len(rx)
        d = np.abs(gx[ok] - rx[ok])
        lim = tol_rel * np.maximum(np.abs(rx[ok]), 1e-3) + tol_abs
        if d.size and (d > lim).any():
            bad.append("%s: frame %d: a coordinate differs by %.3g m" % (name, i, float(d.max())))
            break
        worst = max(worst, float(d.max()) if d.size else 0.0)
        if residuals:
            dr = np.abs(gr[ok] - np.minimum(rr[ok], res_max))
            if dr.size and (dr > tol_rel * np.maximum(np.abs(rr[ok]), 1e-3) + tol_abs + res_abs).any():
                bad.append("%s: frame %d: a residual differs by %.3g m" % (name, i, float(dr.max())))
                break
            worst_res = max(worst_res, float(dr.max()) if dr.size else 0.0)
    if not bad:
        print("%s: %d frames x %d markers (%d of %d samples seen) as the c3d reader reads them: largest coordinate "
              "difference %.3g m%s" % (name, len(ref), len(ref_labels), seen, n, worst,
                                      ", residual %.3g m" % worst_res if residuals else ""))
    return bad


def compare_dump(a, b):
    labels, rate, frames = parse_dump(a)
    ref_labels, ref_rate, ref = reference(b)
    bad = compare("mocart-c3d dump " + b.split("/")[-1], labels, frames, ref_labels, ref)
    if rate != ref_rate:
        bad.append("rate %s, the c3d reader's %s" % (rate, ref_rate))
    return bad


def main():
    mode, a, b = sys.argv[1:4]
    if mode == "dump":
        pairs = sys.argv[2:]
        if len(pairs) % 2:
            raise SystemExit("dump takes DUMP FILE pairs")
        bad = [x for i in range(0, len(pairs), 2) for x in compare_dump(pairs[i], pairs[i + 1])]
    elif mode == "log":
        labels, frames, compact = parse_log(a, "MOCAP")
        ref_labels, _, ref = reference(b)
        # Compact frames: positions rounded to 1 um, residuals to 50 um steps up to 12.7 mm (mocap_points_t).
        step = dict(tol_abs=0.5e-6 + 1e-12, res_abs=25e-6 + 1e-12, res_max=254 * 50e-6) if compact else {}
        bad = compare("MOCAP of " + a.split("/")[-1], labels, frames, ref_labels, ref, **step)
    elif mode == "export":
        labels, frames, _ = parse_log(a, "MARKERS_WORLD_SMOOTHED")
        ref_labels, _, ref = reference(b)
        # Written as float32 mm: the world frame's coordinates to 2^-24 of them (of the log's values, either form).
        # The residuals are not compared: the log's are float32 m (or 50 um steps), the file's a byte x |POINT:SCALE|.
        bad = compare("mocart-export " + b.split("/")[-1] + " vs MARKERS_WORLD_SMOOTHED", labels, frames,
                      ref_labels, ref, residuals=False)
    else:
        raise SystemExit("unknown mode %r (dump, log, export)" % mode)
    for x in bad:
        print("FAIL:", x)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
