#!/usr/bin/env bash
# Given a fake encoder board speaking mocart's protocol on a pseudo-terminal, and a fake Linux counter device
# (a sysfs tree in a temporary folder; counter events written into a pipe), when mocart-encoders reads each,
# then ENCODERS carries the counts with the cart's speed and device time mapped to host time.
NETNS=1
source "$(dirname "$0")/lib.sh"
check() {  # log, expected speed m/s, tolerance
  PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - "$@" <<'PY'
import sys, math, lcm, mocart, mocart_log
log, v, tol = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
ms = [mocart.encoders_t.decode(e.data) for e in mocart_log.events(log) if e.channel == "ENCODERS"]
assert len(ms) > 20, len(ms)
assert all(y.seq == x.seq + 1 for x, y in zip(ms, ms[1:])), "sequence"
assert all(m.utime <= m.recv_utime for m in ms), "a stamp after its own receive time"
# The device-to-host map follows the lowest latency seen: a frame delayed before the map has seen a fast one (a
# loaded machine at start) is stamped late, and the offset steps down once a faster frame arrives. The speed is
# taken from where the offset has settled (within 1 ms of every later one), which must leave at least 1 s of frames.
off = [m.utime - m.device_utime for m in ms]
i = next(k for k in range(5, len(off)) if max(off[k:]) - min(off[k:]) <= 1000)
a, b = ms[i], ms[-1]
assert (b.utime - a.utime) >= 1e6, "offset settled only at frame %d of %d" % (i, len(ms))
m_per_count = math.pi * 0.2032 / 4096
speed = (b.left_count - a.left_count) * m_per_count / ((b.utime - a.utime) * 1e-6)
assert abs(speed - v) < tol, speed
print("ok: %d ENCODERS, %.3f m/s from counts over utime from frame %d (offset settled; it stepped %.1f ms before)"
      % (len(ms), speed, i, (off[0] - off[i]) / 1e3))
PY
}
cat > mcu.yaml <<YAML
drivers:
  encoders:
    source: serial
    device: $WORK/ttyENC
    baud: 115200
    raw_capture: true
YAML
"$BIN/mocart-fake-serial" --protocol mcu --link "$WORK/ttyENC" --rate 100 --speed 1.2 > fake.out 2>&1 & fake=$!
sleep 0.3
"$RECORD" mcu.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
"$BIN/mocart-encoders" --config mcu.yaml > enc.out 2>&1 & drv=$!
sleep 2.5
kill -TERM "$drv"; wait "$drv" || fail "driver exit code"
kill -TERM "$fake"; wait "$fake" || true
kill -INT "$logger"; wait "$logger" || true
check mcu.lcmlog 1.2 0.02 || { cat enc.out; fail "MCU encoder content"; }
grep -q "crc_errors=0" enc.out || fail "CRC errors on a clean link"
pass "encoder microcontroller protocol over a pty at 1.2 m/s"
"$BIN/mocart-reparse" mcu.lcmlog -o mcu_re.lcmlog --config mcu.yaml > reparse.out 2>&1
"$BIN/mocart-logdiff" mcu.lcmlog mcu_re.lcmlog -c ENCODERS > diff.out 2>&1 || { cat diff.out reparse.out; fail "re-parsed RAW_ENCODERS differs"; }
pass "re-parsing RAW_ENCODERS reproduces all $(count mcu.lcmlog ENCODERS) ENCODERS messages byte for byte"

mkdir -p sys/counter0/count0 sys/counter0/count1
echo 0 > sys/counter0/count0/count; echo 0 > sys/counter0/count1/count
cat > sysfs.yaml <<YAML
drivers:
  encoders:
    source: linux_counter
    counter_dir: $WORK/sys/counter0
    poll_hz: 50
YAML
( c=0; while true; do c=$((c + 64)); echo $c > sys/counter0/count0/count.tmp; mv sys/counter0/count0/count.tmp sys/counter0/count0/count
  echo $c > sys/counter0/count1/count.tmp; mv sys/counter0/count1/count.tmp sys/counter0/count1/count; sleep 0.01; done ) & writer=$!
"$RECORD" sysfs.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
"$BIN/mocart-encoders" --config sysfs.yaml > sysfs.out 2>&1 & drv=$!
sleep 2
kill -TERM "$drv"; wait "$drv" || true
kill "$writer"; wait "$writer" 2>/dev/null || true
kill -INT "$logger"; wait "$logger" || true
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - sysfs.lcmlog <<'PY' || { cat sysfs.out; fail "sysfs counts"; }
import sys, lcm, mocart, mocart_log
ms = [mocart.encoders_t.decode(e.data) for e in mocart_log.events(sys.argv[1]) if e.channel == "ENCODERS"]
# What the files held: multiples of 64, never decreasing, both wheels equal; polled at 50 Hz for ~2 s.
assert 70 <= len(ms) <= 110, len(ms)
assert all(m.left_count % 64 == 0 and m.right_count % 64 == 0 for m in ms)
assert all(b.left_count >= a.left_count for a, b in zip(ms, ms[1:]))
assert ms[-1].left_count > ms[0].left_count
span = (ms[-1].utime - ms[0].utime) * 1e-6
print("ok: %d ENCODERS at %.1f Hz from the sysfs count files" % (len(ms), (len(ms) - 1) / span))
PY
pass "Linux counter sysfs tree polled at 50 Hz"

mkfifo events.fifo
cat > chardev.yaml <<YAML
drivers:
  encoders:
    source: linux_counter
    chardev: $WORK/events.fifo
YAML
"$RECORD" chardev.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
"$BIN/mocart-encoders" --config chardev.yaml > chardev.out 2>&1 & drv=$!
"$ROOT/.venv/bin/python" - events.fifo <<'PY'
import struct, sys, time
# struct counter_event: u64 timestamp (CLOCK_MONOTONIC ns), u64 value, watch {u8 type, scope, parent, id, event,
# channel}, u8 status, one byte of padding: 24 bytes. 200 events at 100 Hz, both counts latched together.
with open(sys.argv[1], "wb", buffering=0) as f:
    t0 = time.monotonic_ns()
    for k in range(200):
        ts = t0 + k * 10_000_000
        for count in (0, 1):
            f.write(struct.pack("<QQBBBBBBBx", ts, 64 * k, 2, 2, count, 0, 0, 0, 0))
        time.sleep(0.01)
PY
sleep 0.5
kill -TERM "$drv"; wait "$drv" || true
kill -INT "$logger"; wait "$logger" || true
# 64 counts per 10 ms of the events' own clock = 6400 counts/s = 0.998 m/s, whatever the pipe's timing.
check chardev.lcmlog 0.998 0.01 || { cat chardev.out; fail "counter events"; }
pass "Linux counter events (24-byte records through a pipe), device clock mapped to host time"
