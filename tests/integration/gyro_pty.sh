#!/usr/bin/env bash
# Given a fake KVH gyro writing real Format A frames on a pseudo-terminal, when mocart-gyro reads it
# (process -> pty -> parser -> LCM -> mocart-record), then GYRO carries the device's rate, the driver survives the
# device being unplugged and plugged back, and re-parsing the raw capture reproduces the GYRO messages exactly.
# Then a fake DSP-3000 receives the mode command the configuration asks for.
NETNS=1
source "$(dirname "$0")/lib.sh"
cat > gyro.yaml <<YAML
drivers:
  gyro:
    protocol: kvh_format_a
    device: $WORK/ttyGYRO
    rate_hz: 200
    axis: z
    raw_capture: true
YAML
"$BIN/mocart-fake-serial" --protocol kvh_format_a --link "$WORK/ttyGYRO" --rate 200 --yaw-rate 0.1 --replug-delay 1 > fake.out 2>&1 & fake=$!
sleep 0.3
"$RECORD" rec.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
"$BIN/mocart-gyro" --config gyro.yaml > gyro.out 2>&1 & drv=$!
sleep 1.5
kill -USR1 "$fake"   # unplug for 1 s
sleep 2.5
kill -TERM "$drv"; wait "$drv" || fail "driver exit code"
kill -TERM "$fake"; wait "$fake" || true
kill -INT "$logger"; wait "$logger" || true
n=$(count rec.lcmlog GYRO)
[[ "$n" -ge 400 ]] || { cat gyro.out; fail "only $n GYRO messages"; }
grep -q "reconnects=1" gyro.out || { cat gyro.out; fail "the reconnect was not counted"; }
grep -q "crc_errors=0" gyro.out || { cat gyro.out; fail "unexpected CRC errors"; }
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - rec.lcmlog <<'PY' || fail "GYRO content"
import sys, lcm, mocart, mocart_log
rates = [mocart.gyro_t.decode(e.data) for e in mocart_log.events(sys.argv[1]) if e.channel == "GYRO"]
assert all(abs(m.yaw_rate_radps - 0.1) < 1e-6 and m.valid for m in rates), "rate"
lat = sorted(m.recv_utime - m.utime for m in rates)
assert all(b.utime > a.utime for a, b in zip(rates, rates[1:])), "stamps not strictly increasing"
# The device clock (counter x 5 ms) mapped to host time. The map's observation is the receive minus the frame's
# 0.39 ms on the wire; a lower latency found after the first second is slewed in, with stamps at most 1 ms
# (StamperOptions::max_lag_us) after that bound meanwhile: receive - stamp >= 0.39 - 1 ms (10 us for rounding).
# How much later the receive is depends on how late the fake device and the driver were scheduled.
assert lat[0] >= -620, "a stamp %d us after its receive time" % -lat[0]
assert all((b.device_utime - a.device_utime) % 5000 == 0 for a, b in zip(rates, rates[1:]) if b.device_utime > a.device_utime)
print("ok: %d GYRO messages at 0.1 rad/s, stamps increasing, receive - stamp: min %d, median %d, max %d us" % (len(rates), lat[0], lat[len(lat) // 2], lat[-1]))
PY
pass "KVH Format A over a pty: $n messages, unplugged and back (reconnects=1)"
"$BIN/mocart-reparse" rec.lcmlog -o reparsed.lcmlog --config gyro.yaml > reparse.out 2>&1
"$BIN/mocart-logdiff" rec.lcmlog reparsed.lcmlog -c GYRO > diff.out 2>&1 || { cat diff.out reparse.out; fail "re-parsed raw capture differs"; }
pass "re-parsing RAW_GYRO reproduces all $n GYRO messages byte for byte"

cat > dsp.yaml <<YAML
drivers:
  gyro:
    protocol: dsp3000
    device: $WORK/ttyDSP
    dsp3000_mode: incremental
    zero_on_start: true
YAML
"$BIN/mocart-fake-serial" --protocol dsp3000 --link "$WORK/ttyDSP" --rate 100 --yaw-rate 0.2 --command-log cmds.bin > fake2.out 2>&1 & fake=$!
sleep 0.3
"$RECORD" rec2.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
"$BIN/mocart-gyro" --config dsp.yaml > dsp.out 2>&1 & drv=$!
sleep 2
kill -TERM "$drv"; wait "$drv" || true
kill -TERM "$fake"; wait "$fake" || true
kill -INT "$logger"; wait "$logger" || true
[[ "$(cat cmds.bin)" == "AZ" ]] || fail "the device got '$(cat cmds.bin)', expected the incremental-angle command A and zero Z"
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - rec2.lcmlog <<'PY' || fail "DSP-3000 content"
import sys, lcm, mocart, mocart_log
ms = [mocart.gyro_t.decode(e.data) for e in mocart_log.events(sys.argv[1]) if e.channel == "GYRO"]
late = ms[20:]  # after the device switched to incremental mode
assert len(late) > 100
assert all(abs(m.delta_angle_rad - 0.002) < 1e-6 for m in late), [m.delta_angle_rad for m in late[:5]]
print("ok: %d DSP-3000 incremental-angle samples of 0.002 rad" % len(ms))
PY
pass "DSP-3000 over a pty: mode command A and Z sent, incremental angles decoded"

printf 'drivers:\n  gyro:\n    baud: 12345\n' > badbaud.yaml
set +e; "$BIN/mocart-gyro" --config badbaud.yaml > bad.out 2>&1; rc=$?; set -e
[[ $rc == 2 ]] && grep -q "badbaud.yaml: key 'drivers.gyro.baud': unsupported baud 12345" bad.out || { cat bad.out; fail "bad baud"; }
printf 'drivers:\n  gyro:\n    protocol: kvh_format_b\n' > badproto.yaml
set +e; "$BIN/mocart-gyro" --config badproto.yaml > bad2.out 2>&1; rc=$?; set -e
[[ $rc == 2 ]] && grep -q "drivers.gyro.protocol': expected one of kvh_format_a, dsp3000" bad2.out || { cat bad2.out; fail "bad protocol"; }
pass "bad baud and unknown device protocol stop the driver at start naming the key"
