#!/usr/bin/env bash
# Bad input gets a clear error and loses nothing: a bad config stops a process at start naming the file and key;
# a truncated log replays up to the damage and says where; a real foreign log's unknown channels are skipped
# and counted without a crash.
source "$(dirname "$0")/lib.sh"
printf 'cart:\n  wheel_separation_m: -0.6\n' > bad.yaml
set +e
"$BIN/mocart-gyro" --sim straight_20m --config bad.yaml > gyro.out 2>&1; rc=$?
set -e
[[ $rc == 2 ]] || fail "driver exit code $rc for a bad config (expected 2)"
grep -q "bad.yaml: key 'cart.wheel_separation_m': expected a number in (0, 10] (m), got -0.6" gyro.out || { cat gyro.out; fail "error does not name file and key"; }
pass "bad config: $(grep -o "bad.yaml.*" gyro.out | head -1)"
printf 'estimator:\n  stale_timeot_s: 1\n' > typo.yaml
set +e
"$BIN/mocart-estimator" --config typo.yaml > est.out 2>&1; rc=$?
set -e
[[ $rc == 2 ]] && grep -q "estimator.stale_timeot_s': unknown key" est.out || { cat est.out; fail "typo not reported"; }
pass "unknown key reported: $(grep -o "typo.yaml.*" est.out | head -1)"
set +e
"$BIN/mocart-mocap" --sim figure_eight > mocap.out 2>&1; rc=$?
set -e
[[ $rc == 2 ]] && grep -q "unknown scenario 'figure_eight'" mocap.out || { cat mocap.out; fail "bad scenario not reported"; }
pass "unknown scenario reported"

"$BIN/mocart-simlog" --sim straight_20m --seed 2 -o full.lcmlog 2>/dev/null
size=$(stat -c %s full.lcmlog)
head -c $(( size / 2 )) full.lcmlog > cut.lcmlog
"$BIN/mocart-offline" cut.lcmlog -o cut_est.lcmlog > off.out 2>&1 || { cat off.out; fail "offline failed on a truncated log"; }
grep -q "truncated: the event at byte" off.out || { cat off.out; fail "truncation not reported"; }
[[ $(count cut_est.lcmlog CART_POSE_ODOM) -gt 1000 ]] || fail "nothing processed before the damage"
pass "truncated log: $(grep -o 'truncated: .*' off.out)"

maebot="$ROOT/tests/data/maebot2016/convex_tsnowak.log"
"$BIN/mocart-loginfo" "$maebot" > info.out
grep -q "unknown-channel events: 5714" info.out || { cat info.out; fail "maebot channels not counted"; }
"$BIN/mocart-offline" "$maebot" -o mae_out.lcmlog > mae_off.out 2>&1 || { cat mae_off.out; fail "offline crashed on the maebot log"; }
grep -q "3422 messages on MAEBOT_ENCODERS (not an estimator input): left in the input" mae_off.out || { cat mae_off.out; fail "maebot passthrough not counted"; }
"$BIN/mocart-offline" "$maebot" -o mae_all.lcmlog --with-inputs > mae_all.out 2>&1 || { cat mae_all.out; fail "offline --with-inputs on the maebot log"; }
grep -q "3422 messages on MAEBOT_ENCODERS (not an estimator input): passed through" mae_all.out || { cat mae_all.out; fail "maebot passthrough not counted"; }
"$BIN/mocart-logdiff" "$maebot" mae_all.lcmlog > mae_diff.out 2>&1 || fail "offline --with-inputs changed the maebot messages"
"$BIN/mocart-eval" "$maebot" > mae_eval.out 2>&1 || { cat mae_eval.out; fail "eval crashed on the maebot log"; }
grep -q "3422 messages on unknown channel MAEBOT_ENCODERS skipped" mae_eval.out || { cat mae_eval.out; fail "eval did not count skipped channels"; }
pass "maebot2016 log: 4 unknown channels, 5714 events skipped and counted by loginfo, offline and eval"

# Exit codes (docs/tools.md): 2 bad command line, 3 an input missing or not what was expected, 1 a bad verdict.
expect_rc() {
  local want=$1; shift
  set +e; "$@" > rc.out 2>&1; local rc=$?; set -e
  [[ $rc == "$want" ]] || { cat rc.out; fail "$(basename "$1"): exit $rc (expected $want): $*"; }
}
expect_rc 3 "$BIN/mocart-loginfo" missing.lcmlog
expect_rc 3 "$BIN/mocart-logdiff" full.lcmlog missing.lcmlog
expect_rc 2 "$BIN/mocart-logdiff" -c 'CART_POSE_(' full.lcmlog full.lcmlog
expect_rc 1 "$BIN/mocart-logdiff" full.lcmlog cut.lcmlog
expect_rc 0 "$BIN/mocart-logdiff" full.lcmlog full.lcmlog
expect_rc 3 "$BIN/mocart-simlog" --like "$maebot" -o like.lcmlog
expect_rc 2 "$BIN/mocart-simlog" --sim straight_20m
expect_rc 2 "$BIN/mocart-playback" -x '[' full.lcmlog
expect_rc 3 "$BIN/mocart-playback" missing.lcmlog
expect_rc 3 "$BIN/mocart-offline" missing.lcmlog -o x.lcmlog
expect_rc 3 "$BIN/mocart-import" missing.lcmlog -o x.lcmlog
expect_rc 3 "$BIN/mocart-import" full.lcmlog -o x.lcmlog   # a mocart log: not a known robot's
expect_rc 2 "$BIN/mocart-import" "$maebot"
expect_rc 0 "$BIN/mocart-import" "$maebot" -o imported.lcmlog --session imported.yaml
expect_rc 2 "$BIN/mocart-eval"
expect_rc 3 "$BIN/mocart-eval" missing.lcmlog
expect_rc 2 "$BIN/mocart-loginfo" --no-such-option full.lcmlog
expect_rc 3 "$BIN/mocart-calibrate" --loop missing.lcmlog -o cal.yaml
expect_rc 3 "$BIN/mocart-calibrate" --loop full.lcmlog -o cal.yaml    # a straight run is not a loop
expect_rc 3 "$BIN/mocart-calibrate" --turns full.lcmlog -o cal.yaml   # no turns
expect_rc 3 "$BIN/mocart-calibrate" --still full.lcmlog -o cal.yaml   # no 100 s standstill
expect_rc 2 "$BIN/mocart-calibrate" -o cal.yaml                       # nothing to calibrate
expect_rc 0 "$BIN/mocart-calibrate" --straight full.lcmlog -o cal.yaml
pass "exit codes: 0 same, 1 differ, 2 bad command line, 3 missing or wrong input"
