#!/usr/bin/env bash
# The real closed loop: the MBot square against OptiTrack through scripts/real_loop.sh (mocart-import,
# mocart-calibrate --reference, mocart-offline nominal and calibrated, mocart-eval). The robot came back 0.034 m
# from its start after turning +262.7 deg: the end constraint must take the position only (the heading is not
# known) and never make the RMS along the path worse. The figures are deterministic (one log, no seeds); each is
# asserted at the value measured (docs/real_data.md, "The MBot square: closed path and consistency") within 5 % (or
# 3 mm) of it, so a regression of a few per cent fails: closed RMS 0.106-0.107 m, closed end 0.064-0.066 m from
# OptiTrack's (the issue's goal of 0.05 m is not reached; docs/real_data.md says why), fused inside its 2-sigma
# ellipse with the reference's timing uncertainty 18.5 % (nominal) and 26.8 % (calibrated) of the path (goal 80 %:
# not reached). Reference-only data: skipped (ctest Skipped) without ../shared/data.
source "$(dirname "$0")/lib.sh"
need_shared_data
bash "$ROOT/scripts/real_loop.sh" --data "$SHARED_DATA" --out "$WORK/rl" > "$WORK/out.txt" 2>&1 || { cat "$WORK/out.txt"; fail "scripts/real_loop.sh"; }
grep -q "position only" "$WORK/out.txt" || { cat "$WORK/out.txt"; fail "the end heading was constrained"; }
! grep -q "heading constrained" "$WORK/out.txt" || fail "a closed method constrained the heading of a 262.7 deg turn"
"$ROOT/.venv/bin/python" - "$WORK/rl/report/summary.json" <<'EOF' || fail "figures (above)"
import json, sys
j = json.load(open(sys.argv[1]))
bad = []
def near(what, got, want, rel=0.05, floor=0.003):
    ok = abs(got - want) <= max(rel * abs(want), floor)
    print(f"{what}: {got:.4f} (measured {want:.4f}){'' if ok else '  <-- FAIL'}")
    if not ok: bad.append(what)
# (parameters, after): RMS after, end after; every row: never worse than before.
want = {("nominal", "gyro_closed"): (0.1074, 0.0661), ("nominal", "fused_closed"): (0.1060, 0.0650),
        ("calibrated", "gyro_closed"): (0.1070, 0.0638), ("calibrated", "fused_closed"): (0.1064, 0.0661)}
for row in j["closed_paths"]:
    what = f'{row["parameters"]} {row["before"]} -> {row["after"]}'
    if row["rms_after_m"] > row["rms_before_m"]: bad.append(what + ": the correction made the RMS worse")
    if row["end_after_m"] > row["end_before_m"]: bad.append(what + ": the closed end is further from OptiTrack's")
    rms, end = want[(row["parameters"], row["after"])]
    near(what + " RMS after", row["rms_after_m"], rms)
    near(what + " end after", row["end_after_m"], end)
for key, frac in (("groups", 0.1847), ("calibrated_groups", 0.2675)):
    c = j[key]["closed"]["methods"]["fused"]["consistency"]
    near(f"{key} fused inside 2 sigma with the reference's timing", c["inside_2sigma_with_reference_timing"], frac,
         rel=0.05, floor=0.01)
    near(f"{key} reference timing s.d. (s)", c["reference_timing_sd_s"], 0.4246, rel=0.01, floor=0.001)
for b in bad: print("FAIL:", b)
sys.exit(1 if bad else 0)
EOF
pass "MBot square: position-only end constraint, never worse, the closed and consistency figures as measured"
