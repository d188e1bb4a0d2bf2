#!/usr/bin/env bash
# Given mocart-record writing to a 64 kB tmpfs (mounted by this test in its own mount namespace), when 2000 msg/s
# of 40 B-4 kB messages (~1.8 MB/s; packed in log chunks ~60 kB/s) run for 3 s, then the recorder reports "No space left on device" on stderr
# and in RECORDER_STATUS on the bus, keeps running and counting, the log on the full disk reads cleanly (no
# damage: the failed write is cut back to the last complete event) and holds exactly the messages the recorder
# says it wrote, and received = written + unwritten. Then a recorder that cannot write its first event
# (/dev/full) refuses to start with exit code 1.
NETNS=1
if [[ "${MOCART_IN_MNTNS:-}" != 1 && $(id -u) == 0 ]]; then
  exec unshare -m env MOCART_IN_MNTNS=1 bash "$(realpath "$0")" "$@"
fi
source "$(dirname "$0")/lib.sh"
# Without root (or where a tmpfs cannot be mounted) the whole test cannot run: ctest shows it Skipped.
[[ $(id -u) == 0 ]] || skip "needs root to mount a tmpfs"
PUB="$BIN/mocart-bench-publisher"
mkdir full
mount -t tmpfs -o size=64k mocart-it-full full 2> mount.err || skip "cannot mount a tmpfs here: $(cat mount.err)"
rd="" rw=""
# The recorders too, by PID, if a check fails while they run.
trap 'kill $rd $rw 2>/dev/null || true; wait $rd $rw 2>/dev/null || true; umount "$WORK/full" 2>/dev/null || true; rm -rf "$WORK"' EXIT
RATE=2000; SECONDS_=3; N=$(( RATE * SECONDS_ ))
"$RECORD" full/d.lcmlog --status-s 0.5 2> d.err & rd=$!
"$RECORD" watch.lcmlog --channels RECORDER_STATUS 2> watch.err & rw=$!
sleep 0.7
"$PUB" --rate $RATE --seconds $SECONDS_ --channel BENCH > pub.out
grep -q "published BENCH $N " pub.out || fail "publisher did not publish $N messages"
sleep 1.2
kill -0 "$rd" || { cat d.err; fail "the recorder stopped when the disk filled"; }
kill -INT "$rd"; wait "$rd" && fail "the recorder exited 0 although messages were not written"
kill -INT "$rw"; wait "$rw" || true
cat d.err
grep -q "No space left on device" d.err || fail "no disk-full error on stderr"
line=$(grep "stopped with losses: received" d.err) || fail "no summary on stderr"
num() { sed -E "s/.*[ (]$1 ([0-9-]+).*/\1/" <<< "$line"; }
received=$(num received); written=$(num written); unwritten=$(num unwritten); cap=$(num "cap drops")
echo "received $received written $written unwritten $unwritten cap drops $cap"
[[ $unwritten -gt 0 ]] || fail "nothing counted as unwritten on a full disk"
[[ $(( written + unwritten + cap )) == "$received" ]] || fail "received $received != written + unwritten + cap drops"
[[ $received -ge $N ]] || fail "the recorder stopped receiving: $received of $N"
"$BIN/mocart-loginfo" full/d.lcmlog > info.out || [[ $? == 1 ]] || fail "loginfo failed"   # 1: the unwritten tail
grep -q "^DAMAGE" info.out && { cat info.out; fail "the log on the full disk is damaged"; }
field() { awk -v k="$2" '{ for (i = 1; i < NF; ++i) if ($i == k) print $(i + 1) }' "$1"; }
"$PUB" --count --channel BENCH --expect $N full/d.lcmlog > c.out
in_log=$(field c.out recorded)
bus=$(sed -nE 's/^  events: ([0-9]+) bus messages.*/\1/p' info.out)
[[ $in_log -gt 0 && $bus == "$written" ]] || { cat info.out; fail "log holds $bus bus messages, the recorder says it wrote $written"; }
pass "disk full: received $received = written $written + unwritten $unwritten; the log reads cleanly with $in_log BENCH messages"
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - watch.lcmlog > st.out <<'PY' || { cat st.out; fail "no write error in RECORDER_STATUS"; }
import sys, lcm, mocart, mocart_log
seen = 0
for ev in mocart_log.events(sys.argv[1]):
    if ev.channel != "RECORDER_STATUS":
        continue
    s = mocart.recorder_status_t.decode(ev.data)
    if s.state == "write_error" and s.unwritten > 0 and "No space left on device" in s.last_error:
        seen += 1
print("write_error statuses on the bus:", seen)
sys.exit(0 if seen else 1)
PY
cat st.out
pass "RECORDER_STATUS on the bus says write_error with the error and the unwritten count"

set +e
timeout 10 "$RECORD" /dev/full --force 2> devfull.err; rc=$?
set -e
[[ $rc == 1 ]] || { cat devfull.err; fail "recorder on /dev/full: exit $rc (expected 1)"; }
grep -q "No space left on device" devfull.err || { cat devfull.err; fail "no clear error for /dev/full"; }
pass "a recorder that cannot write its first event refuses to start: $(tail -1 devfull.err | sed 's/.*\] //')"
