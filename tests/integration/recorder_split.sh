#!/usr/bin/env bash
# Given two mocart-record processes on one bus, one splitting by size (--split-mb 0.05: the stream packs to about
# 0.25 MB in log chunks) and one by time (--split-s 1), when a paced stream of 3000 msg/s (40 B-4 kB, with sequence numbers) runs 3 s, then each
# recorder's files (OUT.lcmlog, OUT.00001.lcmlog, ...) together hold every message exactly once, every file
# starts with LOG_METADATA carrying its index, size-split files stay under 50 kB, and mocart-loginfo given the
# files in any order accounts for them as one recording.
NETNS=1
source "$(dirname "$0")/lib.sh"
PUB="$BIN/mocart-bench-publisher"
RATE=3000; SECONDS_=3; N=$(( RATE * SECONDS_ ))
"$RECORD" size.lcmlog --split-mb 0.05 2> size.err & rs=$!
"$RECORD" time.lcmlog --split-s 1 2> time.err & rt=$!
sleep 0.7
"$PUB" --rate $RATE --seconds $SECONDS_ --channel BENCH > pub.out
grep -q "published BENCH $N " pub.out || fail "publisher did not publish $N messages"
sleep 0.5
kill -INT "$rs" "$rt"
wait "$rs" || { cat size.err; fail "size-split recorder reported losses"; }
wait "$rt" || { cat time.err; fail "time-split recorder reported losses"; }
field() { awk -v k="$2" '{ for (i = 1; i < NF; ++i) if ($i == k) print $(i + 1) }' "$1"; }
for kind in size time; do
  files=("$kind.lcmlog" $(ls $kind.0*.lcmlog | sort))
  [[ ${#files[@]} -ge 3 ]] || fail "$kind: expected at least 3 files, got ${#files[@]}: ${files[*]}"
  for i in "${!files[@]}"; do
    PYTHONPATH="$ROOT/build/lcmtypes/gen" "$ROOT/.venv/bin/python" "$ROOT/tests/integration/decode_log.py" "${files[$i]}" > py.out
    grep -q "^first event LOG_METADATA file_index $i " py.out || { cat py.out; fail "${files[$i]} does not start with metadata index $i"; }
    if [[ $kind == size ]]; then
      sz=$(stat -c %s "${files[$i]}")
      [[ $sz -le 50000 ]] || fail "${files[$i]} is $sz bytes (limit 50 kB)"
    fi
  done
  [[ -f $kind.$(printf %05d ${#files[@]}).lcmlog ]] && fail "$kind: stray file"
  "$PUB" --count --channel BENCH --expect $N "${files[@]}" > c.out
  [[ $(field c.out distinct) == "$N" && $(field c.out recorded) == "$N" ]] || { cat c.out; fail "$kind: messages lost or duplicated across the files"; }
  # Reverse order on purpose: loginfo orders the files by their metadata.
  "$BIN/mocart-loginfo" $(printf '%s\n' "${files[@]}" | tac) > info.out
  grep -q "^together: ${#files[@]} files, 1 recording(s)" info.out || { cat info.out; fail "$kind: not one recording"; }
  grep -q "check: the files hold the .* bus messages the recorder wrote" info.out || { cat info.out; fail "$kind: counts differ"; }
  grep -q "^seq gaps (messages lost before the log): 0$" info.out || fail "$kind: seq gaps"
  grep -q "MISSING" info.out && fail "$kind: loginfo says a file is missing"
  [[ $(count "${files[0]}" BENCH) -gt 0 ]] || fail "$kind: the first file holds no message"
  pass "$kind split: ${#files[@]} files, $N messages each exactly once, every file starts with its metadata, one recording"
done
# Leave one file out: loginfo must notice.
rc=0; "$BIN/mocart-loginfo" size.lcmlog size.00002.lcmlog > gap.out || rc=$?
grep -q "MISSING FILE: file index 1" gap.out || { cat gap.out; fail "a missing split file is not reported"; }
[[ $rc == 1 ]] || fail "loginfo exit $rc with a split file left out (1 expected: its messages are lost)"
pass "a split file left out is reported"
