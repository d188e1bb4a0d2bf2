#!/usr/bin/env bash
# Given the real Intel C3D file tests/data/c3d/Qualisys.c3d re-encoded as SGI/MIPS and as DEC by an independent
# writer (tests/integration/c3d_fixtures.py: Python struct, not mocart's converter; the fixtures are made from an
# Intel file, not recorded on an SGI or a DEC), which the independent pure-Python `c3d` reader reads exactly as the
# Intel original, when mocart reads them (readC3d: a DEC or MIPS file rewritten as Intel before ezc3d, which refuses
# MIPS), then every marker, label, the rate and the events are exactly those of the Intel file; mocart-c3d to-intel
# gives back the Intel bytes; the same with the data rewritten as int16 (the other data format); mocart-mocap
# replays the MIPS file live; a damaged file is a clear error (exit 3).
# Two ctest tests (the Vicon walk of ../shared/data is a second file for the same reading, not the test's point; it
# alone needs that folder):
#   c3d_processors.sh       integration.c3d_processors       the committed Qualisys file: every check below
#   c3d_processors.sh walk  integration.c3d_processors.walk  walk.c3d of ../shared/data (Skipped when it is absent)
NETNS=1
source "$(dirname "$0")/lib.sh"
C3D="$ROOT/tests/data/c3d/Qualisys.c3d"
PY="$ROOT/.venv/bin/python"
PART="${1:-qualisys}"
[[ "$PART" == qualisys || "$PART" == walk ]] || fail "unknown part '$PART' (qualisys or walk)"

# The Vicon walk of ../shared/data (reference only: read in place, unzipped here).
if [[ "$PART" == walk ]]; then
  need_shared_data
  [[ -f "$SHARED_DATA/c3d/walk.c3d.zip" ]] || fail "$SHARED_DATA is present but has no c3d/walk.c3d.zip"
  mkdir -p walk && unzip -q -o "$SHARED_DATA/c3d/walk.c3d.zip" -d walk || fail "unzip walk.c3d.zip"
  "$PY" "$ROOT/tests/integration/c3d_fixtures.py" walk/walk.c3d walk | grep -v '^fixture' || fail "the walk.c3d fixtures"
  "$BIN/mocart-c3d" dump walk/walk.c3d > walk.txt || fail "mocart-c3d dump walk.c3d"
  "$BIN/mocart-c3d" dump walk/intel_mips.c3d | cmp -s walk.txt - || fail "readC3d reads walk's MIPS fixture differently"
  # DEC has no negative zero (its sign bit with a zero exponent is the reserved operand): -0 is written as 0.
  "$BIN/mocart-c3d" dump walk/intel_dec.c3d > walk-dec.txt || fail "mocart-c3d dump walk's DEC fixture"
  zeros=$(diff walk.txt walk-dec.txt | grep -c '^<' || true)
  sed 's/ -0 / 0 /g; s/ -0$/ 0/' walk.txt | cmp -s - walk-dec.txt || fail "readC3d reads walk's DEC fixture differently"
  pass "walk.c3d (Vicon, $(grep -c '^frame ' walk.txt) frames, $(grep -c '^label ' walk.txt) markers, $(grep -c '^event ' walk.txt) events): MIPS read exactly as Intel; DEC too but for $zeros samples whose -0 coordinate DEC cannot hold (read as 0)"
  exit 0
fi

"$PY" "$ROOT/tests/integration/c3d_fixtures.py" "$C3D" . --int16 || fail "the fixtures (c3d_fixtures.py)"

# ezc3d itself (its Python binding, the same 1.7.2 library mocart links): MIPS refused, which is why mocart converts.
"$PY" - <<'PY' || echo "ezc3d (Python) not checked: cannot import it"
import numpy as np
try:
    import ezc3d
except ImportError as e:
    raise SystemExit(1)
ref = ezc3d.c3d("intel.c3d")["data"]["points"]
for name in ("intel_mips", "intel_dec"):
    try:
        pts = ezc3d.c3d(name + ".c3d")["data"]["points"]
        print("ezc3d reads %s.c3d itself: points %s the Intel file's" %
              (name, "equal to" if np.array_equal(pts, ref, equal_nan=True) else "DIFFERENT from"))
    except Exception as e:
        print("ezc3d refuses %s.c3d itself: %s" % (name, str(e).strip()))
PY

# mocart's reading: the same, exactly (9 significant digits print every float exactly).
"$BIN/mocart-c3d" dump "$C3D" > qualisys.txt || fail "mocart-c3d dump Qualisys.c3d"
for f in intel intel_mips intel_dec; do
  "$BIN/mocart-c3d" dump "$f.c3d" > "$f.txt" || fail "mocart-c3d dump $f.c3d"
  cmp -s qualisys.txt "$f.txt" || { diff qualisys.txt "$f.txt" | head -5; fail "readC3d reads $f.c3d differently from Qualisys.c3d"; }
done
frames=$(grep -c '^frame ' qualisys.txt); labels=$(grep -c '^label ' qualisys.txt); events=$(grep -c '^event ' qualisys.txt)
seen=$(awk '/^[0-9]/ && $2 != "nan"' qualisys.txt | wc -l)
[[ $frames == 340 && $labels == 55 && $events == 7 ]] || fail "Qualisys.c3d read as $frames frames, $labels labels, $events events"
pass "readC3d reads the MIPS and DEC fixtures exactly as the Intel file: $frames frames at $(awk '/^rate/ {print $2}' qualisys.txt) Hz, $labels markers ($seen samples seen), $events events, every value equal"

# The int16-data variant (the same trial, coordinates rounded to POINT:SCALE = 0.0762 mm): the three alike, and
# within half a scale step of the float file.
for f in int16 int16_mips int16_dec; do "$BIN/mocart-c3d" dump "$f.c3d" > "$f.txt" || fail "mocart-c3d dump $f.c3d"; done
cmp -s int16.txt int16_mips.txt && cmp -s int16.txt int16_dec.txt || fail "readC3d reads the int16 fixtures differently"
HALF_STEP_M=0.0000382  # POINT:SCALE / 2 = 0.0381 mm
worst=$(paste -d' ' qualisys.txt int16.txt | awk '/^[0-9]/ && NF == 10 { for (i = 2; i <= 4; i++) { d = $i - $(i + 5);
  if (d < 0) d = -d; if (d > m) m = d } } END { printf "%.7f", m }')
awk -v w="$worst" -v t="$HALF_STEP_M" 'BEGIN { exit !(w <= t) }' || fail "int16 data: worst difference $worst m"
pass "the int16-data fixtures (Intel, MIPS, DEC) read alike exactly, and within $worst m of the float data (half a step: $HALF_STEP_M m)"

"$BIN/mocart-c3d" info intel_mips.c3d > info.txt || fail "mocart-c3d info intel_mips.c3d"
grep -q '^processor: SGI/MIPS (86)' info.txt && grep -q '^frames: 340 at 200 Hz' info.txt && grep -q '^events: 7' info.txt ||
  { cat info.txt; fail "mocart-c3d info mips.c3d"; }
for f in intel_mips intel_dec int16_mips int16_dec; do
  "$BIN/mocart-c3d" to-intel "$f.c3d" "$f-back.c3d" > "$f-conv.txt" || fail "mocart-c3d to-intel $f.c3d"
  cmp -s "${f%_*}.c3d" "$f-back.c3d" || fail "to-intel $f.c3d: $(cmp -l "${f%_*}.c3d" "$f-back.c3d" | wc -l) bytes differ from ${f%_*}.c3d"
done
pass "mocart-c3d to-intel gives back the Intel bytes from all four ($(grep '^data' intel_mips-conv.txt); $(grep '^data' int16_dec-conv.txt))"

# The driver reads it with no change of its own: mocart-mocap replays the MIPS fixture as a live stream.
replay_c3d "$WORK/intel_mips.c3d" mips.lcmlog
n=$(count mips.lcmlog MOCAP_POINTS)
[[ "$n" == 340 ]] || fail "mocart-mocap replayed $n MOCAP_POINTS frames of mips.c3d, expected 340"
pass "mocart-mocap --source c3d replays the SGI/MIPS file live: $n frames"

# A damaged file: the file, the offset and what was expected; exit 3.
head -c 700 intel_mips.c3d > short.c3d
printf '\x2a' | dd of=short.c3d bs=1 seek=515 conv=notrunc 2> /dev/null   # the processor byte
rc=0; "$BIN/mocart-c3d" info short.c3d > bad.out 2>&1 || rc=$?
[[ $rc == 3 ]] && grep -q "short.c3d: byte 515: expected the processor type 84 (Intel), 85 (DEC) or 86 (SGI/MIPS), found 42" bad.out ||
  { cat bad.out; fail "a bad processor byte: exit $rc"; }
pass "a bad processor byte: exit 3, $(grep -o 'byte 515.*' bad.out)"
