"""Checks mocart-export's files with the readers users run (tests/integration/export_readers.sh):
ezc3d's Python binding and the independent pure-Python `c3d` reader on markers.c3d (labels, frame count, rate, every
marker value against MARKERS_WORLD_SMOOTHED decoded from the log, missing samples, the EVENT group against
events.csv), OpenSim's own TRC reader on markers.trc (Z up) and markers_y.trc (Y up), and evo on the TUM files (the
end-point and RMS position errors mocart-eval wrote in summary.json, within 1 mm). The log's smoothed markers are
either form (MARKERS_WORLD_SMOOTHED or MARKERS_WORLD_SMOOTHED_POINTS with its layouts: tools/pylib/mocart_markers.py).

A reader that cannot be imported prints "SKIP reader X: why" and the others still run; the check then fails, since
scripts/setup.sh pins all four into the venv (a missing one is a broken set-up, not a pass).
Usage: PYTHONPATH=build/lcmtypes/gen python export_check.py LOG OUT_DIR Y_UP_TRC EVAL_SUMMARY_JSON"""
import csv
import json
import math
import os
import sys

import mocart
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "pylib"))
import mocart_log  # noqa: E402
import mocart_markers  # noqa: E402

LOG, OUT, TRC_Y, SUMMARY = sys.argv[1:5]
MM = 1000.0
FLOAT_MM = 0.01        # C3D float32 storage of mm (a 20 m walk: 0.001 mm resolution); TRC has 1e-5 mm
TIME_S = 1e-4          # event times (float32 seconds)
EVO_M = 0.001          # evo vs mocart-eval, m (the 1 mm)

failures = []
used = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


# ---- what the log holds: the smoothed world markers, frame by frame ----
frames = {}        # frame number -> {label: (x, y, z) m or None}
labels = []
# GROUND_TRUTH's stance (0 none, 1 left, 2 right, 3 both): its changes are the true events.
TRUE_EVENT = {(2, 3): ("Foot Strike", "Left"), (3, 2): ("Foot Off", "Left"),
              (1, 3): ("Foot Strike", "Right"), (3, 1): ("Foot Off", "Right")}
true_events = []   # (label, context, utime)
stance = None
smoothed = mocart_markers.MarkerFrames(("MARKERS_WORLD_SMOOTHED",))
for ev in mocart_log.session_events(LOG):
    if ev.channel == "GROUND_TRUTH":
        g = mocart.ground_truth_t.decode(ev.data)
        if stance is not None and (stance, g.stance) in TRUE_EVENT:
            true_events.append(TRUE_EVENT[(stance, g.stance)] + (g.utime,))
        stance = g.stance
    for m in smoothed.feed(ev.channel, ev.data):
        row = {}
        for k in m.markers:
            lab = k.label if k.label else "M%d" % k.id
            if lab not in labels:
                labels.append(lab)
            row[lab] = (k.x_m, k.y_m, k.z_m) if k.visible and all(map(math.isfinite, (k.x_m, k.y_m, k.z_m))) else None
        frames[m.frame_number] = row
for line in smoothed.losses():
    check(False, "the log's smoothed markers all read (%s)" % line)
first, last = min(frames), max(frames)
n_frames = last - first + 1
expected = np.full((n_frames, len(labels), 3), np.nan)
for fn, row in frames.items():
    for j, lab in enumerate(labels):
        if row.get(lab) is not None:
            expected[fn - first, j] = np.array(row[lab]) * MM
missing = int(np.isnan(expected[:, :, 0]).sum())
print("log: %d frames (%d..%d), %d markers, %d missing samples" % (n_frames, first, last, len(labels), missing))
check(n_frames > 100 and len(labels) >= 6, "the log has a session's worth of markers")

events = []  # (label, context, time_s) from mocart's events.csv
event_utimes = []
with open(os.path.join(OUT, "events.csv")) as f:
    for r in csv.DictReader(f):
        events.append((r["event"], r["foot"], float(r["time_s"])))
        event_utimes.append(int(r["utime_us"]))
print("events.csv: %d events" % len(events))
# The detected events against the simulation's true stance changes (a loose check of the time base: the detector's
# own accuracy is core's test, tests/unit/test_gait.cpp).
EVENT_MATCH_S, EVENT_MEAN_S, MATCHED_FRACTION = 0.1, 0.06, 0.85
errs = []
for (lab, ctx, _), ut in zip(events, event_utimes):
    cand = [abs(ut - t) * 1e-6 for (l, c, t) in true_events if l == lab and c == ctx]
    if cand and min(cand) <= EVENT_MATCH_S:
        errs.append(min(cand))
if events:
    print("events vs GROUND_TRUTH stance changes: %d of %d events within %.0f ms of a true one (%d true), "
          "mean |error| %.1f ms, largest %.1f ms" % (len(errs), len(events), EVENT_MATCH_S * 1e3, len(true_events),
                                                      1e3 * np.mean(errs) if errs else float("nan"),
                                                      1e3 * max(errs) if errs else float("nan")))
    check(len(errs) >= MATCHED_FRACTION * len(events), "events matching a true stance change: %d of %d" % (
        len(errs), len(events)))
    check(not errs or np.mean(errs) <= EVENT_MEAN_S, "events' mean error %.1f ms" % (1e3 * np.mean(errs)))
check(len(events) >= 8, "events.csv has the walk's foot strikes and foot offs")
for kind in ("Foot Strike", "Foot Off"):
    for foot in ("Left", "Right"):
        check(any(e[0] == kind and e[1] == foot for e in events), "an event %s %s" % (foot, kind))
RATE = None


def compare_points(name, got, tol):
    """got: frames x markers x 3, mm, NaN where missing."""
    check(got.shape == expected.shape, "%s: shape %s, expected %s" % (name, got.shape, expected.shape))
    if got.shape != expected.shape:
        return
    same_missing = np.array_equal(np.isnan(got[:, :, 0]), np.isnan(expected[:, :, 0]))
    check(same_missing, "%s: the missing samples are the log's" % name)
    ok = ~np.isnan(expected[:, :, 0])
    err = np.abs(got[ok] - expected[ok]).max() if ok.any() else 0.0
    check(err <= tol, "%s: largest marker difference %.5f mm (tolerance %.3f mm)" % (name, err, tol))
    print("%s: %d x %d markers, largest difference %.5f mm, %d missing" % (
        name, got.shape[0], got.shape[1], err, int(np.isnan(got[:, :, 0]).sum())))


def compare_events(name, got):
    check(len(got) == len(events), "%s: %d events, events.csv %d" % (name, len(got), len(events)))
    for g, e in zip(got, events):
        check(g[0] == e[0] and g[1] == e[1] and abs(g[2] - e[2]) <= TIME_S,
              "%s: event %s, events.csv %s" % (name, g, e))


# ---- ezc3d ----
try:
    import ezc3d
except Exception as e:  # noqa: BLE001 - any import failure is a skip, reported
    print("SKIP reader ezc3d: %s" % e)
else:
    c = ezc3d.c3d(os.path.join(OUT, "markers.c3d"))
    p = c["parameters"]
    lab = [s.strip() for s in p["POINT"]["LABELS"]["value"]]
    check(lab == labels, "ezc3d: labels %s, log %s" % (lab, labels))
    RATE = float(p["POINT"]["RATE"]["value"][0])
    check(p["POINT"]["UNITS"]["value"][0].strip() == "mm", "ezc3d: units mm")
    pts = c["data"]["points"]  # 4 x markers x frames
    got = np.transpose(pts[:3], (2, 1, 0)).copy()
    res = c["data"]["meta_points"]["residuals"][0].T  # frames x markers
    got[res < 0] = np.nan
    compare_points("ezc3d", got, FLOAT_MM)
    ev = p["EVENT"]
    got_ev = []
    if int(ev["USED"]["value"][0]) > 0:
        t = np.asarray(ev["TIMES"]["value"]).reshape(2, -1)
        got_ev = [(l.strip(), x.strip(), 60 * t[0, i] + t[1, i])
                  for i, (l, x) in enumerate(zip(ev["LABELS"]["value"], ev["CONTEXTS"]["value"]))]
    compare_events("ezc3d", got_ev)
    first_utime = int(p["MOCART"]["FIRST_UTIME"]["value"][0])
    check(all(abs(first_utime + e[2] * 1e6 - u) <= 1 for e, u in zip(events, event_utimes)),
          "events.csv's utime_us is MOCART:FIRST_UTIME + time_s")
    print("ezc3d: rate %.3f Hz, %d events" % (RATE, len(got_ev)))
    used.append("ezc3d")

# ---- c3d (pure Python, independent) ----
try:
    import c3d
except Exception as e:  # noqa: BLE001
    print("SKIP reader c3d: %s" % e)
else:
    with open(os.path.join(OUT, "markers.c3d"), "rb") as f:
        r = c3d.Reader(f)
        lab = [s.strip() for s in r.point_labels]
        check(lab == labels, "c3d: labels %s, log %s" % (lab, labels))
        rate = float(r.point_rate)
        check(RATE is None or abs(rate - RATE) < 1e-6, "c3d: rate %.6f, ezc3d %s" % (rate, RATE))
        check(abs(rate - 100.0) < 1e-6, "c3d: rate %.6f Hz, the simulated mocap's 100 Hz" % rate)
        rows = []
        for _, points, _ in r.read_frames():
            xyz = points[:, :3].astype(float).copy()
            xyz[points[:, 3] < 0] = np.nan
            rows.append(xyz)
        compare_points("c3d", np.array(rows), FLOAT_MM)
        n = int(r.get("EVENT:USED").int16_value)
        times = r.get("EVENT:TIMES").float_array.reshape(-1, 2) if n else np.zeros((0, 2))
        ev_l = [s.strip() for s in r.get("EVENT:LABELS").string_array] if n else []
        ev_c = [s.strip() for s in r.get("EVENT:CONTEXTS").string_array] if n else []
        compare_events("c3d", [(ev_l[i], ev_c[i], 60 * times[i, 0] + times[i, 1]) for i in range(n)])
        print("c3d: rate %.3f Hz, %d frames, %d events" % (rate, len(rows), n))
    used.append("c3d")

# ---- OpenSim's TRC reader ----
try:
    import opensim
except Exception as e:  # noqa: BLE001
    print("SKIP reader opensim: %s" % e)
else:
    def trc(path, up):
        tab = opensim.TimeSeriesTableVec3(path)
        lab = list(tab.getColumnLabels())
        check(lab == labels, "opensim %s: labels %s" % (up, lab))
        check(tab.getNumRows() == n_frames, "opensim %s: %d rows, %d frames" % (up, tab.getNumRows(), n_frames))
        rate = float(tab.getTableMetaDataAsString("DataRate"))
        check(abs(rate - 100.0) < 1e-6, "opensim %s: DataRate %s" % (up, rate))
        check(tab.getTableMetaDataAsString("Units") == "mm", "opensim %s: units mm" % up)
        got = np.full((tab.getNumRows(), len(lab), 3), np.nan)
        for i in range(tab.getNumRows()):
            row = tab.getRowAtIndex(i)
            for j in range(len(lab)):
                v = row[j]
                got[i, j] = (v[0], v[1], v[2])
        times = np.array(tab.getIndependentColumn())
        check(abs(times[1] - times[0] - 0.01) < 1e-9, "opensim %s: rows 10 ms apart" % up)
        if up == "y":  # (X, Y, Z) = (x, z, -y)
            got = np.stack([got[:, :, 0], -got[:, :, 2], got[:, :, 1]], axis=2)
        compare_points("opensim TRC (%s up)" % up, got, 1e-4)
        md = opensim.MarkerData(path)
        check(md.getNumFrames() == n_frames and abs(md.getDataRate() - 100.0) < 1e-6,
              "opensim MarkerData %s: %d frames at %s Hz" % (up, md.getNumFrames(), md.getDataRate()))
        check(md.getUnits().getAbbreviation() == "mm", "opensim MarkerData %s: units" % up)
    trc(os.path.join(OUT, "markers.trc"), "z")
    trc(TRC_Y, "y")
    used.append("opensim")

# ---- evo on the TUM files, against mocart-eval ----
try:
    from evo.core import metrics, sync
    from evo.tools import file_interface
except Exception as e:  # noqa: BLE001
    print("SKIP reader evo: %s" % e)
else:
    with open(SUMMARY) as f:
        summary = json.load(f)
    methods = summary["protocol_sessions"][0]["methods"]
    ref = file_interface.read_tum_trajectory_file(os.path.join(OUT, "ground_truth.tum"))
    checked = 0
    for name, m in sorted(methods.items()):
        path = os.path.join(OUT, name + ".tum")
        if not os.path.exists(path) or m.get("rms_position_err_m") is None:
            continue
        est = file_interface.read_tum_trajectory_file(path)
        r, e = sync.associate_trajectories(ref, est, max_diff=0.01)
        ape = metrics.APE(metrics.PoseRelation.translation_part)
        ape.process_data((r, e))
        rmse = ape.get_statistic(metrics.StatisticsType.rmse)
        end = float(np.linalg.norm(e.positions_xyz[-1] - r.positions_xyz[-1]))
        d_rms, d_end = abs(rmse - m["rms_position_err_m"]), abs(end - m["end_point_err_m"])
        print("evo %-15s APE RMS %.6f m (mocart-eval %.6f), end %.6f m (mocart-eval %.6f), %d pairs (%d): "
              "differences %.1e m, %.1e m" % (name, rmse, m["rms_position_err_m"], end, m["end_point_err_m"],
                                              r.num_poses, m["aligned_pairs"], d_rms, d_end))
        check(d_rms <= EVO_M and d_end <= EVO_M, "evo %s: RMS differs by %.6f m, end by %.6f m" % (name, d_rms, d_end))
        check(r.num_poses == m["aligned_pairs"], "evo %s: %d pairs, mocart-eval %d" % (
            name, r.num_poses, m["aligned_pairs"]))
        checked += 1
    check(checked >= 4, "evo checked %d methods (at least 4 expected)" % checked)
    used.append("evo")

print("readers used: %s (%d of 4)" % (", ".join(used), len(used)))
check(len(used) == 4, "only %d of the 4 pinned readers could be imported (scripts/setup.sh installs them all)" % len(used))
if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("ok: every reader agrees with the log")
