#!/usr/bin/env bash
# Given mocart-record recording a paced stream (2000 msg/s, with sequence numbers), when it is killed with
# SIGKILL mid-stream and a new recorder is started 0.5 s later, then the first log reads cleanly up to within
# 0.5 s of the kill (the buffer goes to the kernel every 0.1 s; the sync interval is 1 s), the second log starts with its own metadata, and mocart-loginfo on both logs
# accounts for every missing message as lost between the recordings (none inside either).
NETNS=1
source "$(dirname "$0")/lib.sh"
PUB="$BIN/mocart-bench-publisher"
RATE=2000; SECONDS_=6; N=$(( RATE * SECONDS_ ))
"$RECORD" a.lcmlog --fsync-s 1 2> a.err & ra=$!; sleep 0.5
"$PUB" --rate $RATE --seconds $SECONDS_ --channel BENCH > pub.out & pub=$!
sleep 3
kill_us=$(date +%s%6N)
kill -KILL "$ra"; wait "$ra" 2>/dev/null || true
sleep 0.5
"$RECORD" b.lcmlog 2> b.err & rb=$!
wait "$pub"; cat pub.out
grep -q "published BENCH $N " pub.out || fail "publisher did not publish $N messages"
sleep 0.5
kill -INT "$rb"; wait "$rb" || { cat b.err; fail "the second recorder reported losses"; }

# "BENCH recorded R distinct D duplicates X lost L outside O first_us T0 last_us T1"
field() { awk -v k="$2" '{ for (i = 1; i < NF; ++i) if ($i == k) print $(i + 1) }' "$1"; }
"$PUB" --count --channel BENCH --expect $N a.lcmlog > ca.out
"$PUB" --count --channel BENCH --expect $N b.lcmlog > cb.out
ra_n=$(field ca.out recorded); ra_d=$(field ca.out distinct); a_last=$(field ca.out last_us)
rb_n=$(field cb.out recorded); rb_d=$(field cb.out distinct); rb_dup=$(field cb.out duplicates)
[[ $ra_n == "$ra_d" && $rb_n == "$rb_d" && $rb_dup == 0 ]] || fail "duplicates inside a log"
lag_ms=$(( (kill_us - a_last) / 1000 ))
echo "first log: $ra_n messages, the last $lag_ms ms before the kill; second log: $rb_n messages"
# The buffer goes to the kernel every 0.1 s (synced every 1 s): what was received up to 0.1 s before the kill
# is in the log; 0.4 s more is allowed for scheduling on a shared machine (well inside the 1 s sync interval).
[[ $lag_ms -ge 0 && $lag_ms -le 500 ]] || fail "first log ends $lag_ms ms before the kill (allowed: 500)"
pass "after SIGKILL the first log reads up to $lag_ms ms before the kill (hand-over every 0.1 s, sync every 1 s)"

PYTHONPATH="$ROOT/build/lcmtypes/gen" "$ROOT/.venv/bin/python" "$ROOT/tests/integration/decode_log.py" b.lcmlog > pyb.out || fail "python decode b"
grep -q "^first event LOG_METADATA file_index 0 " pyb.out || { cat pyb.out; fail "second log does not start with its metadata"; }
pass "the restarted recorder's log starts with its own LOG_METADATA"

rc=0; "$BIN/mocart-loginfo" a.lcmlog b.lcmlog > info.out || rc=$?
cat info.out
[[ $rc == 1 ]] || fail "loginfo exit $rc on the killed recorder's logs (1 expected: messages were lost)"
missing=$(( N - ra_d - rb_d ))
[[ $missing -gt 0 ]] || fail "nothing was lost between the recordings: the test did not test"
grep -q "^lost between recordings: $missing$" info.out || fail "loginfo does not account for the $missing messages lost"
grep -q "^  lost BENCH: $missing messages" info.out || fail "no per-channel account of the gap"
grep -q "^seq gaps (messages lost before the log): 0$" info.out || fail "losses inside a recording"
grep -q "no closing summary: the recorder did not stop cleanly" info.out || fail "killed recording not flagged"
[[ $(grep -c "check: the files hold" info.out) == 1 ]] || fail "the second recording's summary does not match its log"
pass "loginfo on both logs: $ra_d + $rb_d recorded, $missing lost between the recordings, every message accounted for"
