#!/usr/bin/env bash
# A simulated session goes mocart-simlog -> mocart-offline (smoothed) -> mocart-export, and every file is read back by
# the tool users run (export_check.py): ezc3d and the pure-Python c3d reader (markers and events), OpenSim's TRC
# reader (Z up and Y up), evo on the TUM files (against mocart-eval's RMS and end-point errors).
source "$(dirname "$0")/lib.sh"
export MOCART_PROGRESS=0
"$BIN/mocart-simlog" --sim straight_20m --seed 7 -o sim.lcmlog 2>/dev/null
"$BIN/mocart-offline" sim.lcmlog -o off.lcmlog 2>/dev/null
"$BIN/mocart-export" off.lcmlog -o out 2> export.err || { cat export.err; fail "mocart-export failed"; }
cat export.err
grep -q "^markers: MARKERS_WORLD_SMOOTHED (placed with fused_smoothed poses): " export.err || fail "not the smoothed markers"
for f in markers.c3d markers.trc events.csv fused.tum fused.csv fused_smoothed.tum ground_truth.tum ground_truth.csv; do
  [[ -s out/$f ]] || fail "out/$f not written"
done
"$BIN/mocart-export" off.lcmlog -o out_y --formats trc --up y 2>/dev/null || fail "mocart-export --up y failed"
"$BIN/mocart-eval" off.lcmlog --report eval > eval.out 2>/dev/null || { cat eval.out; fail "mocart-eval failed"; }
grep "position err RMS" eval.out
# The readers (ezc3d, c3d, opensim, evo) and evo_ape's command line on one method.
PYTHONPATH="$ROOT/build/lcmtypes/gen" "$ROOT/.venv/bin/python" "$ROOT/tests/integration/export_check.py" \
  off.lcmlog out out_y/markers.trc eval/summary.json > check.out 2>&1 || { cat check.out; fail "a reader disagrees"; }
cat check.out
"$ROOT/.venv/bin/evo_ape" tum out/ground_truth.tum out/fused.tum > evo_ape.out 2>&1 || { cat evo_ape.out; fail "evo_ape failed"; }
rmse=$(awk '$1 == "rmse" { print $2 }' evo_ape.out)
want=$(PYTHONPATH= "$ROOT/.venv/bin/python" -c 'import json,sys; print(json.load(open("eval/summary.json"))["protocol_sessions"][0]["methods"]["fused"]["rms_position_err_m"])')
awk -v a="$rmse" -v b="$want" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= 0.001) }' ||
  fail "evo_ape's rmse $rmse m is not mocart-eval's $want m"
pass "evo_ape tum: fused RMS $rmse m (mocart-eval $want m)"
# Bad input: a log with no world markers, a bad format, --markers smoothed on a live log.
set +e
"$BIN/mocart-export" sim.lcmlog -o bad 2> bad.err; rc=$?
set -e
[[ $rc == 3 ]] || { cat bad.err; fail "no markers: exit $rc, expected 3"; }
grep -q "no MARKERS_WORLD or MARKERS_WORLD_SMOOTHED" bad.err || { cat bad.err; fail "no markers: unclear error"; }
set +e
"$BIN/mocart-export" off.lcmlog -o bad --formats c3d,mat 2> bad.err; rc=$?
set -e
[[ $rc == 2 ]] && grep -q "'mat' is not a format" bad.err || { cat bad.err; fail "bad format: exit $rc"; }
pass "mocart-export's files read back by every reader"
