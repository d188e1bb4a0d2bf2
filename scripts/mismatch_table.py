#!/usr/bin/env python3
"""The model-mismatch table (scripts/mismatch.sh): for each column, mocart-eval's summary.json of the protocol's 10
loops under those simulated models; rows: the return error (Eq. 7) and heading error at return (Eq. 8) of the gyro
and fused methods, nominal (the estimator's shipped defaults) and calibrated, and the fused filter's consistency
(NEES / 3 and the fraction of the path inside its 2-sigma ellipse). Nothing is recomputed: every number is
mocart-eval's.

    mismatch_table.py OUT VARIANT... [--default SUMMARY_JSON]

prints the markdown section; exit 0 (the verdicts are in the table)."""
import json
import sys


def figures(summary, key):
    g = summary.get(key, {}).get("closed", {}).get("methods", {})
    out = {}
    for m in ("gyro", "fused"):
        f = g.get(m, {})
        out[m] = (f.get("return_err_pct", {}).get("mean"), f.get("heading_err_deg", {}).get("mean"))
    c = g.get("fused", {}).get("consistency", {})
    out["consistency"] = (c.get("nees_per_dim"), c.get("inside_2sigma"))
    return out


def fmt(v, d=2, unit=""):
    return "-" if v is None else f"{v:.{d}f}{unit}"


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    out, rest = argv[1], argv[2:]
    default = None
    if "--default" in rest:
        i = rest.index("--default")
        default = rest[i + 1]
        rest = rest[:i] + rest[i + 2:]
    columns = []
    if default:
        with open(default) as f:
            columns.append(("default models", json.load(f)))
    for v in rest:
        with open(f"{out}/{v}/summary.json") as f:
            columns.append((v, json.load(f)))
    lines = ["## Under model mismatch: the protocol's loops with error models the estimator was not told about", "",
             "The 10 loops (rectangle_cw 2001-2005, rectangle_ccw 3001-3005) simulated with other error models "
             "(scripts/mismatch.sh: `noise_x0.5` / `noise_x2` every random error at half / twice its default s.d., "
             "`scale` the gyro 1.0 % and both wheels 0.5 % off where the calibration saw 0.4 % and the default "
             "wheels), processed with the estimator's shipped defaults (nominal) and with the calibration made on "
             "the default models. Mean over the 10 loops; the verdict: fused's return error at most gyro's, and its "
             "NEES / 3 within 0.5-2 (consistent), below (conservative: the shipped defaults are meant to be) or above "
             "(over-confident: the covariance claims more than the filter knows).", ""]
    head = "| parameters | figure | " + " | ".join(c[0] for c in columns) + " |"
    lines += [head, "|" + "---|" * (2 + len(columns))]
    for key, label in (("groups", "nominal"), ("calibrated_groups", "calibrated")):
        fig = [figures(s, key) for _, s in columns]
        for m in ("gyro", "fused"):
            lines.append(f"| {label} | {m}: return error % / heading deg | " +
                         " | ".join(f"{fmt(f[m][0])} / {fmt(f[m][1])}" for f in fig) + " |")
        lines.append(f"| {label} | fused: NEES / 3, inside 2 sigma | " +
                     " | ".join(f"{fmt(f['consistency'][0])}, {fmt(None if f['consistency'][1] is None else 100 * f['consistency'][1], 0, ' %')}"
                                for f in fig) + " |")
        verdicts = []
        for f in fig:
            g, u, n = f["gyro"][0], f["fused"][0], f["consistency"][0]
            if g is None or u is None:
                verdicts.append("-")
                continue
            ok = u <= g
            cons = ("-" if n is None else "consistent" if 0.5 <= n <= 2.0 else
                    "conservative" if n < 0.5 else "**over-confident**")
            verdicts.append(("fused <= gyro" if ok else "**fused worse**") + ", " + cons)
        lines.append(f"| {label} | verdict | " + " | ".join(verdicts) + " |")
    print("\n".join(lines) + "\n")


if __name__ == "__main__":
    main(sys.argv)
