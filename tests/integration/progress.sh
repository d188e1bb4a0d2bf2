#!/usr/bin/env bash
# Progress lines (files/include/mocart/progress.hpp) of mocart-offline on a long log: on stderr only (stdout is the
# same with MOCART_PROGRESS=0), silenced by MOCART_PROGRESS=0, redrawn in place on a terminal (a pty from script(1)),
# plain lines otherwise; and scripts/progress.sh's build progress from ninja-like [n/N] lines.
source "$(dirname "$0")/lib.sh"
# A rectangle (~110 m, ~3 MB): about a second of work for the estimator here, twice read with the smoother.
"$BIN/mocart-simlog" --sim rectangle_cw --seed 1 -o long.lcmlog 2> /dev/null
size=$(stat -c %s long.lcmlog)
[[ $size -gt 1000000 ]] || fail "the long log is only $size bytes"

# Off a terminal, with the final line asked for (MOCART_PROGRESS=1: even if it took under a second).
t0=$(date +%s%N)
MOCART_PROGRESS=1 "$BIN/mocart-offline" long.lcmlog -o a.lcmlog > a.out 2> a.err || fail "offline failed: $(cat a.err)"
MOCART_PROGRESS=0 "$BIN/mocart-offline" long.lcmlog -o b.lcmlog > b.out 2> b.err || fail "offline failed: $(cat b.err)"
cmp -s a.out b.out || fail "stdout differs with and without progress"
grep -q '\[offline\]' a.out && fail "a progress line on stdout: $(cat a.out)"
grep -q '\[offline\]' b.err && fail "MOCART_PROGRESS=0 did not silence progress: $(grep '\[offline\]' b.err)"
cmp -s a.lcmlog b.lcmlog || fail "the output log differs with and without progress"
# "[offline] done: 6.1 MB read in 1.2 s": the input read twice (the smoother's second pass).
done_line=$(grep -E '^\[offline\] done: [0-9.]+ MB read in [0-9.]+ s$' a.err) || fail "no final progress line: $(cat a.err)"
mb=$(sed -E 's/.*done: ([0-9.]+) MB.*/\1/' <<< "$done_line")
awk -v mb="$mb" -v b="$size" 'BEGIN { exit !(mb * 1e6 > 2 * b - 1e5 && mb * 1e6 < 2 * b + 1e5) }' ||
  fail "final line says $mb MB, the input is $size bytes (twice: $((2 * size)))"
grep -q $'\r' a.err && fail "carriage returns off a terminal"
pass "off a terminal: '$done_line'; stdout and the output log unchanged; MOCART_PROGRESS=0 silent"

# On a terminal: stderr is the pty, stdout a file. The final line is redrawn in place (\r); the redraws every 0.5 s
# are checked when the run took long enough to have one: over 1.5 s by its own final line (the time it read for, not
# the process's start-up; on an idle machine it takes about 0.3 s).
script -qec "MOCART_PROGRESS=1 '$BIN/mocart-offline' long.lcmlog -o c.lcmlog > c.out" /dev/null > pty.txt 2>&1 < /dev/null ||
  fail "offline under a pty failed: $(cat pty.txt)"
grep -q '\[offline\]' c.out && fail "a progress line on stdout under a pty: $(cat c.out)"
cmp -s c.out b.out || fail "stdout under a pty differs"
grep -qE $'\r\[offline\] done: [0-9.]+ MB read in ' pty.txt || fail "no redrawn final line on the terminal: $(cat -A pty.txt | head -5)"
redraws=$(tr '\r' '\n' < pty.txt | grep -cE '^\[offline\] [0-9]+ % \([0-9.]+ of [0-9.]+ MB read, ' || true)
ms=$(tr '\r' '\n' < pty.txt | sed -nE 's/^\[offline\] done: [0-9.]+ MB read in ([0-9.]+) s.*/\1/p' | awk '{ printf "%d", $1 * 1000 }')
if (( ms > 1500 )); then
  (( redraws >= 1 )) || fail "a ${ms} ms run on a terminal showed no progress: $(cat -A pty.txt | head -5)"
  pass "on a terminal: $redraws redrawn line(s) in $ms ms, the final line redrawn; nothing on stdout"
else
  pass "on a terminal: the final line redrawn, nothing on stdout (redraws not checked: the run took only $ms ms)"
fi

# The scripts' build progress: ninja's [n/N] lines into the log, the progress line, the exit code kept.
source "$ROOT/scripts/progress.sh"
fake() { for i in $(seq 1 40); do echo "[$i/40] Building CXX object o$i.o"; done; echo "error: boom"; return 3; }
rc=0; progress_build build b.log fake > b.txt || rc=$?
[[ $rc == 3 ]] || fail "progress_build lost the build's exit code ($rc)"
[[ $(wc -l < b.log) == 41 ]] || fail "build log has $(wc -l < b.log) lines, want 41"
grep -q '^error: boom$' b.log || fail "the build's error is not in its log"
[[ ! -s b.txt ]] || fail "a quick build printed progress: $(cat b.txt)"
rc=0; MOCART_PROGRESS=0 progress_build build b2.log fake > b2.txt || rc=$?
[[ $rc == 3 && ! -s b2.txt ]] || fail "silenced build: rc $rc, printed $(cat b2.txt)"
[[ $(progress_duration 70) == "1 min 10 s" ]] || fail "progress_duration 70 = $(progress_duration 70)"
line=$(_progress_line build 120 235 $(( $(_progress_now_ms) - 70000 )))
[[ $line == "[build] 120/235 (51 %), 1 min 10 s, ~1 min left" ]] || fail "build line: '$line'"
pass "scripts/progress.sh: '$line'; the exit code and the whole log kept"
