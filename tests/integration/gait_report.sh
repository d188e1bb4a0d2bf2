#!/usr/bin/env bash
# mocart-eval's gait section end to end: a simulated walk (mocart-simlog) through mocart-offline (smoothed world
# markers), then mocart-eval --report: the table, the two plots, the per-session line and the CSV, whose mean step
# length and cadence match the simulation's own strides (GROUND_TRUTH) within the issue's 1 %.
source "$(dirname "$0")/lib.sh"
TOL_PCT=1.0
"$BIN/mocart-simlog" --sim straight_20m --seed 3 -o walk.lcmlog > /dev/null 2>&1 || fail "mocart-simlog"
"$BIN/mocart-offline" walk.lcmlog -o walk_off.lcmlog > /dev/null 2>&1 || fail "mocart-offline"
"$BIN/mocart-eval" walk_off.lcmlog --report rep > eval.out 2> eval.err || { cat eval.err >&2; fail "mocart-eval"; }
grep -q '^## Gait' rep/report.md || fail "report.md has no Gait section"
grep -q '^| step length | m |' rep/report.md || fail "the gait table has no step length row"
grep -q 'MARKERS_WORLD_SMOOTHED' rep/report.md || fail "the gait section does not use the smoothed markers"
for f in gait_stride_length_walk_off.png gait_speed_walk_off.png gait_walk_off.csv; do
  [[ -s rep/$f ]] || fail "rep/$f missing"
  grep -q "($f)" rep/report.md || fail "report.md does not link $f"
done
grep -q '^gait (mean of both feet):' eval.out || fail "stdout has no gait block"
pass "report: table, plots, per-session line, CSV"
# The CSV: detected strides and the truth's, every metric; means compared by column name.
awk -F, -v tol="$TOL_PCT" '
  NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  { n[$1]++; s[$1] += $col["step_length_m"]; c[$1] += $col["step_time_s"] }
  END {
    if (n["detected"] < 20 || n["truth"] < 20) { print "FAIL: too few strides: " n["detected"] " / " n["truth"]; exit 1 }
    ds = s["detected"] / n["detected"]; ts = s["truth"] / n["truth"]
    dc = 60 * n["detected"] / c["detected"]; tc = 60 * n["truth"] / c["truth"]  # cadence: 60 / mean step time
    es = 100 * (ds - ts) / ts; ec = 100 * (dc - tc) / tc
    printf "strides %d (truth %d); step length %.4f m vs %.4f (%+.2f %%); cadence %.2f vs %.2f steps/min (%+.2f %%)\n",
           n["detected"], n["truth"], ds, ts, es, dc, tc, ec
    if (es > tol || es < -tol || ec > tol || ec < -tol) { print "FAIL: beyond " tol " %"; exit 1 }
  }' rep/gait_walk_off.csv || fail "gait CSV against the truth"
pass "gait CSV matches the simulation's strides within $TOL_PCT %"
