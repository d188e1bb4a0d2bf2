#!/usr/bin/env bash
# Given mocart-record (the clock reference), the estimator with its clock skewed +5 ms (MOCART_CLOCK_SKEW_US, the
# documented test hook) and two simulated drivers on a private bus, when they run for a few seconds, then every
# process pings over the bus and is answered, each one's STATUS_<NAME> reports its offset to the reference (the
# estimator 5000 +- 500 us, the drivers within 500 us), the log keeps the pings, answers and STATUS, and
# mocart-loginfo warns about exactly the skewed process (a warning: its verdict on the session stays clean).
NETNS=1
source "$(dirname "$0")/lib.sh"
readonly SKEW_US=5000 TOLERANCE_US=500 SPEED=8   # straight_20m: ~30 s simulated, ~4 s at speed 8
"$RECORD" rec.lcmlog 2> rec.err & rec=$!; started "$rec"; sleep 0.5
MOCART_CLOCK_SKEW_US=$SKEW_US "$BIN/mocart-estimator" --speed $SPEED 2> est.err & est=$!; started "$est"
start=$(( ($(date +%s) + 1) * 1000000 ))
drivers=()
for d in encoders gyro; do
  "$BIN/mocart-$d" --sim straight_20m --seed 3 --speed $SPEED --start-utime "$start" 2> "$d.err" & drivers+=($!); started $!
done
for p in "${drivers[@]}"; do wait "$p" || fail "a driver failed"; done
sleep 0.5
kill -TERM "$est"; wait "$est" || fail "the estimator failed"
kill -TERM "$rec"; wait "$rec" || { cat rec.err; fail "the recorder reported losses"; }

rc=0; "$BIN/mocart-loginfo" rec.lcmlog > info.out || rc=$?
cat info.out
[[ $rc == 0 ]] || fail "loginfo exit $rc: a clock warning is not a failed verdict, and the session was clean"
for c in CLOCK_PING CLOCK_PONG STATUS_ESTIMATOR STATUS_ENCODERS STATUS_GYRO STATUS_RECORD; do
  [[ $(awk -v c=$c '$1 == c { print $2 }' info.out) -ge 3 ]] || fail "fewer than 3 $c events in the log"
done
pass "the log keeps the pings, the answers and every process's STATUS"
# "  estimator    mocart-estimator@host pid N: +5012 us (rtt 61 us, 4 samples)"
offset() { awk -v n="$1" '$1 == n && $6 == "us" { print $5 + 0 }' info.out; }
est_off=$(offset estimator); enc_off=$(offset encoders); gyr_off=$(offset gyro)
[[ -n "$est_off" && -n "$enc_off" && -n "$gyr_off" ]] || fail "a process reports no clock offset"
(( est_off > SKEW_US - TOLERANCE_US && est_off < SKEW_US + TOLERANCE_US )) ||
  fail "the skewed estimator reports $est_off us (expected $SKEW_US +- $TOLERANCE_US)"
for o in "$enc_off" "$gyr_off"; do (( ${o#-} < TOLERANCE_US )) || fail "a driver reports $o us (expected |offset| < $TOLERANCE_US)"; done
grep -q "record .*the clock reference" info.out || fail "the recorder is not listed as the reference"
pass "offsets: estimator $est_off us (skewed +$SKEW_US), encoders $enc_off us, gyro $gyr_off us"
[[ $(grep -c "^CLOCK WARNING" info.out) == 1 ]] || fail "expected exactly one clock warning"
grep -q "^CLOCK WARNING: estimator's clock is +" info.out || fail "the warning does not name the estimator"
pass "loginfo warns about the skewed estimator alone"
