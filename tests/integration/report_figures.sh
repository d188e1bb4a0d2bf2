#!/usr/bin/env bash
# The report links every figure: mocart-eval --report on sessions made here, with a figure the main job puts in the
# folder before (mocart-calibrate's Allan deviation) and one after (re-indexed with --index-figures): every PNG under
# the folder is linked from report.md with a caption, and a "Figures" index comes first (check_report_figures.py,
# which must also catch an unlinked figure).
source "$(dirname "$0")/lib.sh"
PY="$ROOT/.venv/bin/python"
CHECK="$ROOT/scripts/check_report_figures.py"
"$BIN/mocart-simlog" --sim straight_20m --seed 1001 -o s.lcmlog 2> /dev/null
"$BIN/mocart-offline" s.lcmlog -o s-est.lcmlog 2> /dev/null
"$BIN/mocart-simlog" --sim square_10m_cw --seed 4001 -o q.lcmlog 2> /dev/null
"$BIN/mocart-offline" q.lcmlog -o q-est.lcmlog 2> /dev/null
mkdir -p report
"$BIN/mocart-simlog" --sim still_120s --seed 7001 -o still.lcmlog 2> /dev/null
"$BIN/mocart-calibrate" --still still.lcmlog --allan-png report/allan_deviation.png -o cal.yaml > /dev/null 2> cal.err ||
  fail "mocart-calibrate failed: $(cat cal.err)"
"$BIN/mocart-eval" s-est.lcmlog q-est.lcmlog --live s-est.lcmlog --report report > eval.out 2> eval.err ||
  fail "mocart-eval failed: $(cat eval.err)"
n=$(find report -name '*.png' | wc -l)
(( n >= 4 )) || fail "only $n PNGs in the report"
"$PY" "$CHECK" report || fail "mocart-eval's report does not link every figure"
grep -q '^## Figures$' report/report.md || fail "no Figures index"
grep -q '](allan_deviation.png)' report/report.md || fail "the figure put there before is not linked"
pass "mocart-eval --report: $n figures, every one linked with a caption, index first"

# A figure added after the report (the main job appends the drill): unlinked until --index-figures.
mkdir -p report/cart
cp report/allan_deviation.png report/cart/drill_timeline.png
if "$PY" "$CHECK" report > check.out 2>&1; then fail "the check missed an unlinked figure: $(cat check.out)"; fi
grep -q 'cart/drill_timeline.png' check.out || fail "the check did not name the unlinked figure: $(cat check.out)"
printf '\n## A cart of two computers\n\nappended\n' >> report/report.md
"$BIN/mocart-eval" --index-figures report 2> index.err || fail "--index-figures failed: $(cat index.err)"
"$PY" "$CHECK" report || fail "after --index-figures a figure is still unlinked"
[[ $(grep -c '^## Figures$' report/report.md) == 1 ]] || fail "the index was written twice"
"$BIN/mocart-eval" --index-figures report 2> /dev/null
cp report/report.md once.md
"$BIN/mocart-eval" --index-figures report 2> /dev/null
cmp -s once.md report/report.md || fail "--index-figures is not idempotent"
grep -q '^## A cart of two computers$' report/report.md || fail "the appended section was lost"
pass "a figure added later: caught by the check, linked by --index-figures (idempotent, sections kept)"
