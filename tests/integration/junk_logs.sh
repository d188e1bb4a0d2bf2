#!/usr/bin/env bash
# Logs with junk between their messages (tools/mocart-fuzzbus, fixed seeds: bit flips, truncations, extreme values,
# array counts, swapped channels, stale replays): every tool that reads logs processes the good part, counts and
# reports the rest per channel, and no counter overflows; the figures are the clean session's (docs/tools.md,
# "Damaged logs: junk between the messages"). Offline tools only: no bus.
#
# Tolerances, from what this session measures (straight_20m seed 2; 100,000 junk messages in the raw log, 30,000 on
# the estimator's and the truth's channels of mocart-offline's output): every figure below came out equal to the
# clean session's. Junk can only change a figure where a copy of a channel's very next message, changed in a way
# its numbers do not show, takes that message's place; the tolerances leave room for a few such:
#   export: the good frames within 0.5 % of the clean session's (12 of 2504) in markers.c3d and markers.trc
#   eval: every method's RMS position error within 1 mm, the gait's cadence within 0.5 steps/min and step length
#         within 2 mm of the clean session's
#   calibrate --straight: the distance scale within 1e-4 of the clean session's
source "$(dirname "$0")/lib.sh"
FUZZ="$ROOT/tools/mocart-fuzzbus"
export MOCART_PYTHONPATH="${MOCART_PYTHONPATH:-$(cd "$BIN/.." && pwd)/lcmtypes/gen}"  # this build's types and table
PY="$ROOT/.venv/bin/python"

# No counter overflowed: in a tool's output no integer of 13 digits or more (10^12) and no negative count (the
# reasons quoted from the wire check, which name the junk's own values, and LCM fingerprints left out; the
# estimator's own counters line, whose *_end_gap_mm = -1 means "none", only for the first).
sane() {
  local t
  t=$(sed -E 's/\(first: [^;]*;/(first: ;/; s/[0-9a-f]{16}/FP/g' "$1")
  if grep -qE '(^|[^0-9.])[0-9]{13,}' <<<"$t"; then
    grep -E '[0-9]{13,}' <<<"$t" | head -3
    fail "$1: a count of 10^12 or more"
  fi
  t=$(grep -v 'estimator counters:' <<<"$t" || true)
  if grep -qE '(^|[ (=:,])-[0-9]+([^0-9.]|$)' <<<"$t"; then
    grep -E '(^|[ (=:,])-[0-9]+([^0-9.]|$)' <<<"$t" | head -3
    fail "$1: a negative count"
  fi
}
# |a - b| <= tol
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }'; }

"$BIN/mocart-simlog" --sim straight_20m --seed 2 -o clean.lcmlog 2>/dev/null
"$FUZZ" clean.lcmlog --count 100000 --seed 11 -o junk.lcmlog > fuzz.out 2>&1 || { cat fuzz.out; fail "mocart-fuzzbus"; }
# --with-inputs: one log of the whole session, into which the junk on the truth and the mocap goes.
"$BIN/mocart-offline" clean.lcmlog -o clean_off.lcmlog --with-inputs > off_clean.out 2>&1 || { cat off_clean.out; fail "offline"; }
"$FUZZ" clean_off.lcmlog --count 30000 --seed 12 -o junk_off.lcmlog \
  --channels 'CART_POSE_.*|MARKERS_WORLD.*|MOCAP_.*|GROUND_TRUTH' > fuzz_off.out 2>&1 || { cat fuzz_off.out; fail "fuzzbus"; }

# mocart-loginfo: the clean session is clean; the junk is a bad verdict (exit 1) and counted, never a gap.
"$BIN/mocart-loginfo" clean.lcmlog > info_clean.out || { cat info_clean.out; fail "loginfo: the clean session is not clean"; }
rc=0; "$BIN/mocart-loginfo" junk.lcmlog > info.out || rc=$?
[[ $rc == 1 ]] || { cat info.out; fail "loginfo exit $rc on the junk log (1: a bad verdict)"; }
sane info.out
grep -q "^seq gaps (messages lost before the log): 0$" info.out || { cat info.out; fail "loginfo counts junk as gaps"; }
for c in ENCODERS GYRO MOCAP_POINTS GROUND_TRUTH; do
  grep -qE "^JUNK: $c: [0-9]+ messages with implausible seq/stamps \(first at [0-9.]+ s, last at [0-9.]+ s\)" info.out ||
    { cat info.out; fail "loginfo does not report $c's junk"; }
  # The stream's own messages are all still there: events - junk = the clean session's events.
  ev=$(awk -v c="$c" '$1 == c { print $2 }' info.out)
  bad=$(grep -E "^JUNK: $c: " info.out | awk '{ s += $3 } END { print s }')
  want=$(awk -v c="$c" '$1 == c { print $2 }' info_clean.out)
  (( ev - bad == want )) || { cat info.out; fail "loginfo: $c has $ev events, $bad junk: not the clean $want"; }
done
junk=100000  # every mutated copy the fuzzer wrote
grep -q "verdict: FAULTY: 0 seq gap(s), 0 seq back, .*, $junk junk message(s)" info.out ||
  { tail -3 info.out; fail "loginfo's verdict does not count the $junk junk messages"; }
pass "loginfo: exit 1, $junk junk messages counted per channel, no gap, no seq back; $(grep -c '^JUNK' info.out) JUNK lines"

# mocart-offline runs on it and reports what it skipped per input channel.
"$BIN/mocart-offline" junk.lcmlog -o junk_est.lcmlog > off.out 2>&1 || { cat off.out; fail "offline on the junk log"; }
sane off.out
for c in ENCODERS GYRO MOCAP_POINTS; do
  grep -qE "input $c: [0-9]+ messages with implausible seq/stamps .*first at [0-9.]+ s, last at [0-9.]+ s" off.out &&
    grep -qE "input $c: [0-9]+ messages that do not decode, skipped \(first at" off.out ||
    { cat off.out; fail "offline does not report $c's junk"; }
done
pass "offline: runs, reports each input's undecodable and implausible messages with their first and last time"

# mocart-export: the good frames, in files the readers read; a warning, exit 0.
"$BIN/mocart-export" clean_off.lcmlog -o exp_clean > exp_clean.out 2>&1 || { cat exp_clean.out; fail "export (clean)"; }
"$BIN/mocart-export" junk_off.lcmlog -o exp > exp.out 2>&1 || { cat exp.out; fail "export on the junk log"; }
sane exp.out
grep -q "^WARNING: junk in the log: MARKERS_WORLD_SMOOTHED_POINTS: [0-9]* messages (.*first at .*) left out: the files hold" \
  exp.out || { cat exp.out; fail "export does not say what it left out"; }
frames() { awk '/^markers:/ { for (i = 1; i <= NF; ++i) if ($(i + 1) == "frames") print $i }' "$1"; }
f0=$(frames exp_clean.out); f=$(frames exp.out)
near "$f" "$f0" "$(( f0 / 200 ))" || fail "export: $f frames, the clean session $f0"
read -r c3d_frames trc_frames < <("$PY" - exp/markers.c3d exp/markers.trc <<'EOF'
import sys, ezc3d
c = ezc3d.c3d(sys.argv[1])
lines = open(sys.argv[2]).read().splitlines()
print(c["data"]["points"].shape[2], int(lines[2].split("\t")[2]))
EOF
)
[[ $c3d_frames == "$f" && $trc_frames == "$f" ]] || fail "export: markers.c3d has $c3d_frames frames, markers.trc $trc_frames, not $f"
pass "export: exit 0, $f good frames (clean: $f0) read back by ezc3d and from the TRC header; $(grep -c '^WARNING' exp.out) warnings"

# mocart-eval: the figures of the clean session.
"$BIN/mocart-eval" clean_off.lcmlog > eval_clean.out 2>&1 || { cat eval_clean.out; fail "eval (clean)"; }
"$BIN/mocart-eval" junk_off.lcmlog > eval.out 2>&1 || { cat eval.out; fail "eval on the junk log"; }
sane eval.out
grep -qE "junk_off.lcmlog: GROUND_TRUTH: [0-9]+ implausible messages \(.*first at .*\), skipped" eval.out ||
  { cat eval.out; fail "eval does not report the truth's junk"; }
rms() { awk '/position err RMS/ { for (i = 1; i <= NF; ++i) if ($i == "RMS") print $1, $(i + 1) }' "$1"; }
n=0
while read -r m v0; do
  v=$(rms eval.out | awk -v m="$m" '$1 == m { print $2 }')
  near "$v" "$v0" 0.001 || fail "eval: $m RMS position error $v m, the clean session's $v0 m"
  n=$((n + 1))
done < <(rms eval_clean.out)
(( n >= 7 )) || fail "eval: only $n methods scored"
gait() { awk '/ strides  step length/ { print $6, $9 }' "$1"; }
read -r s0 c0 < <(gait eval_clean.out); read -r s c < <(gait eval.out)
near "$s" "$s0" 0.002 && near "$c" "$c0" 0.5 || fail "eval: gait step $s m cadence $c, the clean session's $s0 m $c0"
pass "eval: $n methods' RMS position errors within 1 mm of the clean session's, gait step $s m cadence $c steps/min (clean $s0, $c0)"

# mocart-calibrate --straight: the clean session's distance scale.
"$BIN/mocart-calibrate" --straight clean.lcmlog -o cal_clean.yaml > cal_clean.out 2>&1 || { cat cal_clean.out; fail "calibrate (clean)"; }
"$BIN/mocart-calibrate" --straight junk.lcmlog -o cal.yaml > cal.out 2>&1 || { cat cal.out; fail "calibrate on the junk log"; }
sane cal.out
grep -qE "skipped in junk.lcmlog: channel ENCODERS: [0-9]+ implausible messages" cal.out || { cat cal.out; fail "calibrate does not list the junk"; }
k0=$(awk '/^distance scale/ { print $3 }' cal_clean.out); k=$(awk '/^distance scale/ { print $3 }' cal.out)
near "$k" "$k0" 1e-4 || fail "calibrate: distance scale $k, the clean session's $k0"
pass "calibrate --straight: distance scale $k (clean $k0), the junk listed per channel"
