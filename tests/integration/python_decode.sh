#!/usr/bin/env bash
# Given a mocart log, a Python script with the generated Python bindings decodes every mocart message in it.
source "$(dirname "$0")/lib.sh"
"$BIN/mocart-simlog" --sim rectangle_ccw --seed 1 -o sim.lcmlog 2>/dev/null
"$BIN/mocart-offline" sim.lcmlog -o est.lcmlog 2>/dev/null
PYTHONPATH="$ROOT/build/lcmtypes/gen" "$ROOT/.venv/bin/python" "$ROOT/tests/integration/decode_log.py" est.lcmlog > py.out || { cat py.out; fail "python decode failed"; }
cat py.out
grep -q "^CART_POSE_GYRO cart_pose_t 10212 " py.out || fail "unexpected CART_POSE_GYRO count"
grep -q "decode errors 0" py.out || fail "python decode errors"
pass "python decoded every message"
