#!/usr/bin/env bash
# Given mocart-record on a private bus, when a whole simulated session is replayed at full speed (no pacing:
# stock lcm-logger's 30-message queue drops such bursts), then the log holds every message unchanged, starts with
# LOG_METADATA and ends with RECORDER_SUMMARY, the recorder's counts agree with the log; the stock lcm-logplayer
# replays it and Python decodes every mocart message in it (tools/pylib/mocart_log.py: lcm.EventLog, the log's
# chunks unpacked).
# Two ctest tests (real-time priority is one property of the recorder, not this test's point, and only a process
# allowed SCHED_RR can check it):
#   recorder.sh           integration.recorder           the recording: every check but the priority
#   recorder.sh realtime  integration.recorder.realtime  the recorder's real-time threads (Skipped without SCHED_RR)
NETNS=1
source "$(dirname "$0")/lib.sh"
PART="${1:-record}"
[[ "$PART" == record || "$PART" == realtime ]] || fail "unknown part '$PART' (record or realtime)"
# With SCHED_RR allowed (root or CAP_SYS_NICE): its receive thread (which reads its own socket) runs SCHED_RR 20, and
# so do the ping answerer and its LCM instance's receive thread (docs/processes.md, Health and clocks); main and
# writer threads do not.
if [[ "$PART" == realtime ]]; then
  chrt -r 20 true 2> /dev/null || skip "this process may not use SCHED_RR (needs root or CAP_SYS_NICE)"
  "$RECORD" rt.lcmlog --config "$ROOT/config/session.yaml" 2> rt.err & rec=$!; started "$rec"; sleep 0.5
  rr=0; for t in /proc/$rec/task/*; do chrt -p "${t##*/}" | grep -q "policy: SCHED_RR" && rr=$((rr + 1)); done
  kill -INT "$rec"; wait "$rec" || true
  [[ $rr == 3 ]] || { cat rt.err; fail "expected 3 SCHED_RR threads in the recorder, found $rr"; }
  pass "the recorder's receive thread, the ping answerer and its LCM receive thread run at real-time priority"
  exit 0
fi
"$BIN/mocart-simlog" --sim straight_20m --seed 9 -o sim.lcmlog 2>/dev/null
"$RECORD" rec.lcmlog --config "$ROOT/config/session.yaml" 2> rec.err & rec=$!; started "$rec"; sleep 0.5   # subscribed before anything is published
grep -q "its own socket, in batches" rec.err || { cat rec.err; fail "the recorder does not read the bus from its own socket"; }
"$BIN/mocart-playback" --fast sim.lcmlog > play.out 2>&1
sleep 0.5
kill -INT "$rec"; wait "$rec" || { cat rec.err; fail "the recorder reported losses (exit $?)"; }
"$BIN/mocart-logdiff" --by-seq sim.lcmlog rec.lcmlog -c 'ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|GROUND_TRUTH' > diff.out 2>&1 ||
  { cat diff.out; fail "recorded messages differ from the simulation or are missing"; }
sensors() { echo $(( $(count "$1" ENCODERS) + $(count "$1" GYRO) + $(count "$1" MOCAP_POINTS) + $(count "$1" MOCAP_LAYOUT) + $(count "$1" GROUND_TRUTH) )); }
n_sim=$(sensors sim.lcmlog)
n_rec=$(sensors rec.lcmlog)
[[ $n_rec == "$n_sim" ]] || fail "expected $n_sim sensor and truth messages, recorded $n_rec"
pass "a full-speed replay of $n_sim messages recorded with none missing and none changed"

"$BIN/mocart-loginfo" rec.lcmlog > info.out
cat info.out
grep -q "check: the files hold the .* bus messages the recorder wrote" info.out || fail "recorder count and log disagree"
grep -q "summary .*cap drops 0, unwritten 0, write errors 0, kernel drops 0" info.out || fail "summary not clean"
grep -q "^seq gaps (messages lost before the log): 0" info.out || fail "seq gaps in the recorded log"
[[ $(count rec.lcmlog LOG_METADATA) == 1 && $(count rec.lcmlog RECORDER_SUMMARY) == 1 ]] || fail "metadata/summary events"
grep -q "stopped: received" rec.err || fail "no summary on stderr"
pass "LOG_METADATA first, RECORDER_SUMMARY last, the recorder's counts equal the log's"

PY="$ROOT/.venv/bin/python"
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$PY" "$ROOT/tests/integration/decode_log.py" rec.lcmlog > py.out || { cat py.out; fail "python decode failed"; }
grep -q "^MOCAP_POINTS mocap_points_t $(count sim.lcmlog MOCAP_POINTS) " py.out || { cat py.out; fail "python: MOCAP_POINTS count"; }
grep -q "^marker_frames MOCAP $(count sim.lcmlog MOCAP_POINTS) " py.out || { cat py.out; fail "python: mocap frames with their layouts"; }
grep -q "^LOG_METADATA log_metadata_t 1 " py.out || { cat py.out; fail "python: metadata"; }
grep -q "^RECORDER_SUMMARY recorder_status_t 1 " py.out || { cat py.out; fail "python: summary"; }
grep -q "^first event LOG_METADATA file_index 0 " py.out || { cat py.out; fail "python: the first event is not the metadata"; }
grep -q "^decode errors 0" py.out || { cat py.out; fail "python decode errors"; }
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$PY" - rec.lcmlog "$ROOT/config/session.yaml" <<'PY' || fail "the metadata does not carry the config file"
import json, sys, lcm, mocart, mocart_log
m = mocart.log_metadata_t.decode(next(iter(mocart_log.events(sys.argv[1]))).data)
o = json.loads(m.options_json)
assert o["config_yaml"] == open(sys.argv[2]).read() and "--config" in m.command_line, o.keys()
assert m.session_id > 0 and m.file_index == 0 and m.lcm_version == "1.5.3" and m.host and m.user, m
PY
pass "Python (lcm.EventLog, chunks unpacked) decodes every mocart message, the metadata first (with the config file's text)"

"$RECORD" again.lcmlog 2> again.err & logger=$!; started "$logger"; sleep 0.5
"$LCM_LOGPLAYER" -s 4 rec.lcmlog
sleep 0.5
kill -INT "$logger"; wait "$logger" || { cat again.err; fail "second recorder lost messages"; }
"$BIN/mocart-logdiff" --by-seq --max-missing 0 rec.lcmlog again.lcmlog -c 'ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|GROUND_TRUTH' > diff2.out 2>&1 ||
  { cat diff2.out; fail "lcm-logplayer's replay of the recorder's log differs"; }
pass "lcm-logplayer replays the recorder's log: $(tail -1 diff2.out | sed 's/.*\] //')"
