#!/usr/bin/env python3
"""The fiducial-spacing evaluation's arithmetic (scripts/fiducial_spacing.sh runs the sessions; docs/fiducials.md).

  fiducial_spacing.py run EXPORT_DIR OFFLINE_LOG OUT.json   one session: position error along the path against
      GROUND_TRUTH for gyro, fused and fused_smoothed (mocart-export's CSVs), and the fused filter's fiducial counters
      (mocart-offline's "estimator counters:" line)
  fiducial_spacing.py report DIR COMMAND                    every DIR/*/*.json: DIR/fiducials.md and
      DIR/fiducial_spacing.png

Error along the path: each valid pose against the ground-truth sample nearest in time (within 10 ms, as evo_ape and
mocart-eval associate), the 2-D distance; RMS and largest over the session.
"""
import csv
import glob
import json
import math
import os
import re
import sys

METHODS = ["gyro", "fused", "fused_smoothed"]
COUNTERS = ["fused_fiducial_fixes", "fused_fiducial_outliers", "fused_fiducial_unseeable", "fused_fiducial_recoveries",
            "fused_fiducial_late"]
MAX_DT_US = 10000


def read_csv(path, truth=False):
    t, x, y, d, ok = [], [], [], [], []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            t.append(int(r["utime_us"]))
            x.append(float(r["x_m"]))
            y.append(float(r["y_m"]))
            d.append(float(r["distance_m"]))
            ok.append(True if truth else r["valid"] == "1")
    return t, x, y, d, ok


def run(export_dir, offline_log, out_json):
    import bisect

    tt, tx, ty, td, _ = read_csv(os.path.join(export_dir, "ground_truth.csv"), truth=True)
    res = {"methods": {}, "counters": {}}
    for m in METHODS:
        path = os.path.join(export_dir, m + ".csv")
        if not os.path.exists(path):
            continue
        t, x, y, _, ok = read_csv(path)
        errs, dist = [], []
        for i in range(len(t)):
            if not ok[i]:
                continue
            j = bisect.bisect_left(tt, t[i])
            best = None
            for k in (j - 1, j):
                if 0 <= k < len(tt) and abs(tt[k] - t[i]) <= MAX_DT_US:
                    if best is None or abs(tt[k] - t[i]) < abs(tt[best] - t[i]):
                        best = k
            if best is None:
                continue
            errs.append(math.hypot(x[i] - tx[best], y[i] - ty[best]))
            dist.append(td[best])
        if not errs:
            continue
        # The error along the path every 0.5 m of true travel (for the figure).
        along, next_d = [], 0.0
        for e, dd in zip(errs, dist):
            if dd >= next_d:
                along.append([round(dd, 3), round(e, 5)])
                next_d = dd + 0.5
        res["methods"][m] = {
            "rms_m": math.sqrt(sum(e * e for e in errs) / len(errs)),
            "max_m": max(errs),
            "pairs": len(errs),
            "along": along,
        }
    with open(offline_log) as f:
        text = f.read()
    line = re.search(r"estimator counters: (.*)", text)
    if line:
        for kv in line.group(1).split():
            k, _, v = kv.partition("=")
            if k in COUNTERS:
                res["counters"][k] = int(v)
    with open(out_json, "w") as f:
        json.dump(res, f)


def mean(v):
    return sum(v) / len(v) if v else float("nan")


def fmt_cm(v):
    return "—" if not math.isfinite(v) else f"{100 * v:.1f}"


def report(d, command):
    groups = {}  # label -> list of (sim, seed, result)
    for p in sorted(glob.glob(os.path.join(d, "*", "*.json"))):
        label = os.path.basename(os.path.dirname(p))
        sim, _, seed = os.path.basename(p)[:-5].rpartition("-")
        with open(p) as f:
            groups.setdefault(label, []).append((sim, seed, json.load(f)))

    def order(label):
        if label == "none":
            return (0, 0.0)
        if label.startswith("s"):
            return (1, -float(label[1:]))
        return (2, 0.0)

    labels = sorted(groups, key=order)
    clean = [l for l in labels if l == "none" or re.fullmatch(r"s[0-9.]+", l)]
    other = [l for l in labels if l not in clean]

    def row(label):
        runs = groups[label]
        cells = [label if label in ("none",) else (label[1:] + " m" if label in clean else label), str(len(runs))]
        for c in COUNTERS[:4]:
            cells.append(str(sum(r["counters"].get(c, 0) for _, _, r in runs)))
        for m in METHODS:
            rms = [r["methods"][m]["rms_m"] for _, _, r in runs if m in r["methods"]]
            mx = [r["methods"][m]["max_m"] for _, _, r in runs if m in r["methods"]]
            cells.append(f"{fmt_cm(mean(rms))} / {fmt_cm(max(mx) if mx else float('nan'))}")
        return "| " + " | ".join(cells) + " |"

    sims = sorted({s for l in labels for s, _, _ in groups[l]})
    seeds = sorted({s for l in labels for _, s, _ in groups[l]})
    out = ["## Fiducials: error along the path against fiducial spacing", ""]
    out.append(
        "One fiducial location (a cluster of three surveyed markers) every N metres along the path "
        f"({', '.join(sims)}; seeds {', '.join(seeds)}); the fused filter takes every fiducial it sees as an absolute "
        "fix (docs/fiducials.md). Position error along the whole path against GROUND_TRUTH, cm: the mean over the "
        "sessions of each session's RMS / the largest error in any session. Counters (fiducial markers): the total over the sessions."
    )
    out.append("")
    header = [
        "| spacing | sessions | fixes | outliers | unseeable | recoveries | gyro RMS / max | fused RMS / max | "
        "fused_smoothed RMS / max |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    out += header
    for l in clean:
        out.append(row(l))
    if other:
        out.append("")
        out.append(
            "With a knocked fiducial (`mocart-scene --misplace`: one marker's true position moved, its survey not), "
            "same spacing and sessions:"
        )
        out.append("")
        out += header
        for l in other:
            out.append(row(l))
    goal = groups.get("s20")
    if goal:
        rms = mean([r["methods"]["fused_smoothed"]["rms_m"] for _, _, r in goal if "fused_smoothed" in r["methods"]])
        rmsf = mean([r["methods"]["fused"]["rms_m"] for _, _, r in goal if "fused" in r["methods"]])
        out.append("")
        out.append(
            f"Goal: one every 20 m, RMS <= 2 cm along the whole loop: fused {fmt_cm(rmsf)} cm, "
            f"fused_smoothed {fmt_cm(rms)} cm ({'met' if rms <= 0.02 else 'not met'} by the smoother, "
            f"{'met' if rmsf <= 0.02 else 'not met'} by the live filter)."
        )
    out.append("")
    out.append("![error along the path against fiducial spacing](fiducial_spacing.png)")
    out.append("")
    out.append("```sh")
    out.append(command)
    out.append("```")
    with open(os.path.join(d, "fiducials.md"), "w") as f:
        f.write("\n".join(out) + "\n")
    figure(d, groups, clean, other)


def figure(d, groups, clean, other):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    for l in clean + other:
        runs = groups[l]
        sim, seed, r = runs[0]
        m = r["methods"].get("fused_smoothed") or r["methods"].get("fused")
        if not m:
            continue
        xs = [p[0] for p in m["along"]]
        ys = [100 * p[1] for p in m["along"]]
        name = "no fiducials" if l == "none" else f"every {l[1:]} m"
        if l not in clean:
            name = f"every {l.rpartition('_s')[2]} m, one knocked"
        a.plot(xs, ys, label=name, ls="-" if l in clean else "--")
    a.set_xlabel("true distance along the path, m")
    a.set_ylabel("fused_smoothed position error, cm")
    a.set_yscale("log")
    a.set_title(f"error along the path ({groups[clean[0]][0][0]} seed {groups[clean[0]][0][1]})")
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    spaced = [l for l in clean if l != "none"]
    xs = [float(l[1:]) for l in spaced]
    for m in METHODS:
        ys = [100 * mean([r["methods"][m]["rms_m"] for _, _, r in groups[l] if m in r["methods"]]) for l in spaced]
        line = b.plot(xs, ys, "o-", label=m)[0]
        if "none" in groups:
            none = 100 * mean([r["methods"][m]["rms_m"] for _, _, r in groups["none"] if m in r["methods"]])
            b.axhline(none, color=line.get_color(), ls=":", lw=1)
    b.axhline(2.0, color="k", ls="--", lw=1, label="goal: 2 cm at 20 m")
    b.set_xlabel("fiducial spacing, m")
    b.set_ylabel("RMS position error along the path, cm")
    b.set_yscale("log")
    b.set_title("RMS against spacing (dotted: no fiducials)")
    b.grid(True, which="both", alpha=0.3)
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "fiducial_spacing.png"), dpi=110)


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "run":
        run(sys.argv[2], sys.argv[3], sys.argv[4])
    elif len(sys.argv) == 4 and sys.argv[1] == "report":
        report(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)
