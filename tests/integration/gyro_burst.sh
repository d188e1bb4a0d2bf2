#!/usr/bin/env bash
# Given a fake KVH Format A gyro at 1000 Hz on a pseudo-terminal that writes its frames in bursts (16 frames per
# write every 16 ms, like a USB adapter's 16 ms latency timer) with random garbage and bad-CRC frames mixed in,
# when mocart-gyro reads it (pty -> parser -> device clock map -> LCM -> recorder), then every good frame is
# published, every bad one is counted, and the GYRO stamps are strictly increasing with a spacing within 5 us of
# the device's 1 ms period (x the frames the counter says were lost) once the map has converged (1 s).
# (BURST=1 SEED=n for single-frame writes and other garbage, by hand.)
NETNS=1
source "$(dirname "$0")/lib.sh"
cat > gyro.yaml <<YAML
drivers:
  gyro:
    protocol: kvh_format_a
    device: $WORK/ttyGYRO
    rate_hz: 1000
    axis: z
YAML
"$BIN/mocart-fake-serial" --protocol kvh_format_a --link "$WORK/ttyGYRO" --rate 1000 --yaw-rate 0.1 \
  --burst "${BURST:-16}" --garbage-every 7 --bad-crc-every 97 --seed "${SEED:-3}" > fake.out 2>&1 & fake=$!
sleep 0.3
"$RECORD" rec.lcmlog & logger=$!; sleep 0.5   # subscribed before anything is published
"$BIN/mocart-gyro" --config gyro.yaml > gyro.out 2>&1 & drv=$!
sleep 4
kill -TERM "$drv"; wait "$drv" || fail "driver exit code"
kill -TERM "$fake"; wait "$fake" || true
kill -INT "$logger"; wait "$logger" || true
echo "driver counters: $(grep -o 'stopped (.*' gyro.out | tail -1)"
grep -q "clock_rejected=0" gyro.out || { cat gyro.out; fail "stamps rejected by the clock map"; }
crc=$(grep -o "crc_errors=[0-9]*" gyro.out | tail -1 | cut -d= -f2)
gaps=$(grep -o "device_seq_gaps=[0-9]*" gyro.out | tail -1 | cut -d= -f2)
skipped=$(grep -o "skipped_bytes=[0-9]*" gyro.out | tail -1 | cut -d= -f2)
[[ "$crc" -gt 0 && "$skipped" -gt 0 ]] || { cat gyro.out; fail "no bad frames or garbage counted (crc_errors=$crc skipped_bytes=$skipped)"; }
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - rec.lcmlog "$gaps" <<'PY' || fail "GYRO stamps"
import sys, lcm, mocart, mocart_log
ms = [mocart.gyro_t.decode(e.data) for e in mocart_log.events(sys.argv[1]) if e.channel == "GYRO"]
assert len(ms) > 2500, len(ms)
assert all(abs(m.yaw_rate_radps - 0.1) < 1e-6 and m.valid for m in ms), "rate"
back = [k for k in range(1, len(ms)) if ms[k].utime <= ms[k - 1].utime]
assert not back, "stamps not strictly increasing at %s" % back[:5]
steps = [(ms[k].device_utime - ms[k - 1].device_utime) // 1000 for k in range(1, len(ms))]
assert all((ms[k].device_utime - ms[k - 1].device_utime) % 1000 == 0 for k in range(1, len(ms))), "device clock not in 1 ms"
lost = sum(s - 1 for s in steps)
assert lost == int(sys.argv[2]), "frames lost by the device clock %d, device_seq_gaps %s" % (lost, sys.argv[2])
assert lost > 0, "no bad-CRC frame was lost"
dev = [abs((ms[k].utime - ms[k - 1].utime) - 1000 * steps[k - 1]) for k in range(1000, len(ms))]
worst = max(dev)
assert worst <= 5, "spacing off by up to %d us (%d of %d over 5 us)" % (worst, sum(d > 5 for d in dev), len(dev))
late = max(m.recv_utime - m.utime for m in ms)
print("ok: %d GYRO stamps strictly increasing; after 1000 samples spacing within %d us of 1 ms x %d counter steps "
      "(%d frames lost); receive time up to %.1f ms after the stamp" % (len(ms), worst, len(steps), lost, late / 1000))
PY
pass "KVH Format A in 16-frame bursts with garbage and bad CRCs (crc_errors=$crc, device_seq_gaps=$gaps): stamps at the device's period"
