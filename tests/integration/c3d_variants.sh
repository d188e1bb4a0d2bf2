#!/usr/bin/env bash
# Given C3D files of every layout the format allows, made from a real Intel file by an independent writer
# (tests/integration/c3d_variants.py: Python struct; each variant as Intel, SGI/MIPS and DEC, float and int16 data),
# which the independent pure-Python `c3d` reader reads as it reads the original, when mocart reads them, then every
# marker equals the `c3d` reader's to float precision (c3d_reference.py) in mocart-c3d dump and in mocart-import's
# MOCAP frames, and labels beyond POINT:USED are reported, not taken for markers.
# Three ctest tests:
#   c3d_variants.sh          integration.c3d_variants          Qualisys.c3d: locked records, shuffled records, the
#                                                              parameter section moved, the data moved, gaps between
#                                                              records, POINT:USED below the labels, all at once
#   c3d_variants.sh long     integration.c3d_variants.long     66,001 frames (the header's 65535 is not enough):
#                                                              POINT:FRAMES a float, TRIAL:ACTUAL_*_FIELD, POINT:LONG_FRAMES
#   c3d_variants.sh shared   integration.c3d_variants.shared   the same layouts of ../shared/data's Intel sample files
#                                                              (Sample02 pc_int, Sample08 TESTAPI; Skipped when absent)
NETNS=1
source "$(dirname "$0")/lib.sh"
PY="$ROOT/.venv/bin/python"
REF="$ROOT/tests/integration/c3d_reference.py"
GEN="$ROOT/tests/integration/c3d_variants.py"
PART="${1:-layouts}"
export PYTHONPATH="$ROOT/build/lcmtypes/gen${PYTHONPATH:+:$PYTHONPATH}" MOCART_PROGRESS=0

# mocart-c3d dump of every FIXTURE against the c3d reader (one Python for all); the largest differences printed.
check_dump() {
  local pairs=() f
  for f in "$@"; do
    "$BIN/mocart-c3d" dump "$f.c3d" > "$f.txt" 2> "$f.err" || { cat "$f.err"; fail "mocart-c3d dump $f.c3d"; }
    pairs+=("$f.txt" "$f.c3d")
  done
  "$PY" "$REF" dump "${pairs[@]}" > dump.cmp || { cat dump.cmp; fail "mocart's reading differs from the c3d reader's"; }
  cat dump.cmp
}
# mocart-import of FIXTURE (LEFT, RIGHT markers) against the c3d reader.
check_import() {
  local f="$1"; shift
  "$BIN/mocart-import" "$f.c3d" -o "$f.lcmlog" --session "$f.yaml" --up z --forward x "$@" > "$f.import" 2>&1 ||
    { cat "$f.import"; fail "mocart-import $f.c3d"; }
  "$PY" "$REF" log "$f.lcmlog" "$f.c3d" || fail "mocart-import $f.c3d: MOCAP differs from the c3d reader's"
}

case "$PART" in
  layouts)
    "$PY" "$GEN" "$ROOT/tests/data/c3d/Qualisys.c3d" . > gen.txt || { cat gen.txt; fail "the fixtures (c3d_variants.py)"; }
    n=$(grep -c '^ok ' gen.txt)
    [[ $n == 42 ]] || { cat gen.txt; fail "expected 42 fixtures the c3d reader reads as their source, got $n"; }
    pass "$n fixtures (7 layouts x Intel, MIPS, DEC x float, int16), each read by the c3d reader as its source"
    check_dump $(awk '/^ok / { sub(/^\.\//, "", $2); sub(/\.c3d:$/, "", $2); print $2 }' gen.txt)
    pass "mocart-c3d dump of every fixture: every marker the c3d reader's"
    "$BIN/mocart-c3d" info all_int16_mips.c3d > info.txt || fail "mocart-c3d info all_int16_mips.c3d"
    grep -q "^markers: 50 (.*; 5 labels beyond POINT:USED ignored)" info.txt || { cat info.txt; fail "POINT:USED 50 of 55 labels not reported"; }
    for f in all all_mips all_dec all_int16 all_int16_mips all_int16_dec; do
      check_import "$f" --left-markers L_IAS L_IPS --right-markers R_IAS R_IPS
    done
    pass "mocart-import of the six all-at-once fixtures: every MOCAP marker the c3d reader's"
    ;;
  long)
    C3D_LAYOUTS=0 "$PY" "$GEN" "$ROOT/tests/data/c3d/Qualisys.c3d" . --long > gen.txt || { cat gen.txt; fail "the long fixtures"; }
    cat gen.txt
    declare -A FROM=([long_frames_mips]="POINT:FRAMES" [long_actual_int16_dec]="TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD"
                     [long_long]="POINT:LONG_FRAMES")
    for f in long_frames_mips long_actual_int16_dec long_long; do
      "$BIN/mocart-c3d" info "$f.c3d" > "$f.info" || fail "mocart-c3d info $f.c3d"
      grep -q "^frames declared: 66001 (${FROM[$f]}), the first numbered 1; read: 66001" "$f.info" ||
        { cat "$f.info"; fail "$f.c3d: expected 66001 frames declared by ${FROM[$f]}"; }
    done
    check_dump long_frames_mips long_actual_int16_dec long_long
    check_import long_actual_int16_dec --left-markers L_IAS --right-markers L_IPS
    pass "66001 frames declared in POINT:FRAMES (float), TRIAL:ACTUAL_*_FIELD and POINT:LONG_FRAMES: read as the c3d reader reads them, the padding not taken for frames"
    ;;
  shared)
    need_shared_data
    D="$SHARED_DATA/c3d/c3d_org"
    [[ -d "$D" ]] || fail "$SHARED_DATA is present but has no c3d/c3d_org"
    for src in sample02_pc_int sample08_TESTAPI; do
      mkdir -p "$src" && cd "$src"
      "$PY" "$GEN" "$D/$src.c3d" . > gen.txt || { cat gen.txt; fail "the fixtures of $src.c3d"; }
      n=$(grep -c '^ok ' gen.txt)
      [[ $n == 21 ]] || { cat gen.txt; fail "$src: expected 21 fixtures the c3d reader reads as their source, got $n"; }
      check_dump $(awk '/^ok / { sub(/^\.\//, "", $2); sub(/\.c3d:$/, "", $2); print $2 }' gen.txt)
      cd ..
    done
    pass "Sample02 pc_int and Sample08 TESTAPI in 7 layouts x Intel, MIPS, DEC: every marker the c3d reader's"
    ;;
  *) fail "unknown part '$PART' (layouts, long or shared)" ;;
esac
