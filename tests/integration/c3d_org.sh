#!/usr/bin/env bash
# Given the C3D format's own public sample files (../shared/data/c3d/c3d_org, reference only: read in place):
# Sample02's Vicon trial stored as Intel and as SGI/MIPS (36 markers used, 75 labels; the SGI file's last parameter
# record has its next-offset in the other byte order) and Sample08's TESTAPI (26 markers used, 48 labels), when
# mocart reads them (mocart-c3d, mocart-import, mocart-mocap live), then every marker equals the independent `c3d`
# reader's to float precision (c3d_reference.py), the two byte orders give identical markers, the labels beyond
# POINT:USED are reported and not taken for markers, and mocart-export of the imported session writes a C3D the
# `c3d` reader reads back as the markers the log holds. Skipped (ctest Skipped) when ../shared/data is absent.
NETNS=1
source "$(dirname "$0")/lib.sh"
need_shared_data
D="$SHARED_DATA/c3d/c3d_org"
[[ -d "$D" ]] || fail "$SHARED_DATA is present but has no c3d/c3d_org"
PY="$ROOT/.venv/bin/python"
REF="$ROOT/tests/integration/c3d_reference.py"
export PYTHONPATH="$ROOT/build/lcmtypes/gen${PYTHONPATH:+:$PYTHONPATH}" MOCART_PROGRESS=0

# mocart-c3d: info (the markers as the file counts them) and dump against the c3d reader.
declare -A MARKERS=([sample02_pc_int]=36 [sample02_sgi_int]=36 [sample08_TESTAPI]=26)
declare -A BEYOND=([sample02_pc_int]=39 [sample02_sgi_int]=39 [sample08_TESTAPI]=22)
for f in sample02_pc_int sample02_sgi_int sample08_TESTAPI; do
  "$BIN/mocart-c3d" info "$D/$f.c3d" > "$f.info" 2>&1 || { cat "$f.info"; fail "mocart-c3d info $f.c3d"; }
  grep -q "^markers: ${MARKERS[$f]} (.*; ${BEYOND[$f]} labels beyond POINT:USED ignored)" "$f.info" ||
    { grep '^markers' "$f.info" | cut -c1-200; fail "$f.c3d: expected ${MARKERS[$f]} markers and ${BEYOND[$f]} extra labels"; }
  "$BIN/mocart-c3d" dump "$D/$f.c3d" > "$f.txt" || fail "mocart-c3d dump $f.c3d"
  "$PY" "$REF" dump "$f.txt" "$D/$f.c3d" || fail "$f.c3d: mocart's reading differs from the c3d reader's"
done
grep -q "^note: byte 5429: record 'LABELS': next-offset 16129 runs past the parameter section" sample02_sgi_int.info ||
  { cat sample02_sgi_int.info; fail "the SGI file's repaired next-offset is not reported"; }
cmp -s sample02_pc_int.txt sample02_sgi_int.txt || { diff sample02_pc_int.txt sample02_sgi_int.txt | head -5; fail "Sample02: Intel and SGI read differently"; }
pass "Sample02 Intel and SGI/MIPS: identical markers ($(grep -c '^frame ' sample02_pc_int.txt) frames x 36), the SGI's bad next-offset repaired and reported; TESTAPI 26 markers; 39 and 22 labels beyond POINT:USED ignored"

# mocart-import: MOCAP frames in the file's frame (z up, x forward) equal the c3d reader's.
for f in sample02_sgi_int sample08_TESTAPI; do
  "$BIN/mocart-import" "$D/$f.c3d" -o "$f.lcmlog" --session "$f.yaml" --up z --forward x \
    --left-markers LFT1 LFT2 LFT3 --right-markers RFT1 RFT2 RFT3 > "$f.import" 2>&1 || { cat "$f.import"; fail "mocart-import $f.c3d"; }
  grep -q "labels: ${BEYOND[$f]} labels beyond POINT:USED ignored" "$f.import" || { cat "$f.import"; fail "mocart-import $f.c3d: the extra labels not reported"; }
  "$PY" "$REF" log "$f.lcmlog" "$D/$f.c3d" || fail "mocart-import $f.c3d: MOCAP differs from the c3d reader's"
done
pass "mocart-import of the SGI file and TESTAPI: every MOCAP marker the c3d reader's"

# mocart-mocap replays the SGI file live (file -> driver -> bus -> recorder): the same frames.
replay_c3d "$D/sample02_sgi_int.c3d" live.lcmlog
grep -q "39 labels beyond POINT:USED ignored" mocap.out || { cat mocap.out; fail "mocart-mocap: the extra labels not reported"; }
"$PY" "$REF" log live.lcmlog "$D/sample02_sgi_int.c3d" || fail "mocart-mocap's MOCAP of the SGI file differs from the c3d reader's"
pass "mocart-mocap replays the SGI file live: $(count live.lcmlog MOCAP_POINTS) frames, every marker the c3d reader's"

# mocart-export of the imported TESTAPI session (through mocart-offline): the c3d reader reads back what it wrote.
"$BIN/mocart-offline" sample08_TESTAPI.lcmlog -o off.lcmlog --config sample08_TESTAPI.yaml > offline.out 2>&1 ||
  { cat offline.out; fail "mocart-offline on the imported TESTAPI"; }
"$BIN/mocart-export" off.lcmlog -o out --formats c3d --config sample08_TESTAPI.yaml > export.out 2>&1 ||
  { cat export.out; fail "mocart-export of the imported TESTAPI"; }
"$PY" "$REF" export off.lcmlog out/markers.c3d || fail "the exported C3D read back differs from the log's markers"
pass "mocart-export of the imported TESTAPI: the c3d reader reads the file back as the log's world markers"
