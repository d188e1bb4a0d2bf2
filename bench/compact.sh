#!/usr/bin/env bash
# Issue 27's figures in one run: the mocap frame on the bus, the recorded log and mocart-offline's output per hour,
# mocart-offline against real time and against `cp` of its own output.
#   bench/compact.sh [--laps N] [--runs N] [--out DIR]
# The session: config/real_rates.yaml (50 markers at 200 Hz, KVH 1,000 Hz, encoders 100 Hz) for N laps of the
# rectangle (default 6: 567.5 s, the issue's), written by mocart-simlog; a 100-marker frame from a 10 s session of the
# same rates with 93 extra markers. Sizes are read from the logs (mocart-loginfo's bytes per channel, the files'
# sizes); a frame's datagram is LCM's short message (8 bytes of header, the channel and its NUL, the payload) and
# fits a 1,500-byte link when it is at most 1,472 bytes (IPv4 and UDP headers). mocart-offline is timed once after one
# untimed run (page cache warm, as the issue measured), its output then copied with cp (timed): wall, user and sys
# from /usr/bin/time; with --runs N (default 3) each of the two N times, alternated, and the median of each shown
# (this machine's single runs spread by 1.5x). "per hour" scales by 3600 / the session's duration. The recorded log is the simulation's
# (ground truth and SESSION_INFO included, which a real cart does not record); the cart's own channels are also shown
# (written in log chunks, as mocart-record writes them), and each log's plain form (no chunks) beside it.
# Then the floor under mocart-offline's speed: its log code alone (mocart-bench-logcopy: the input read, the output
# written), no estimation, and what that allows on two cores.
# Run by hand (not a test); figures in bench/README.md, "Compact formats (issue 27)".
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${MOCART_BIN:-$ROOT/build/bin}"
LAPS=6; OUT=""; RUNS=3
while [[ $# -gt 0 ]]; do
  case "$1" in
    --laps) LAPS="$2"; shift 2;;
    --runs) RUNS="$2"; shift 2;;
    --out) OUT="$2"; shift 2;;
    -h|--help) sed -n 2,16p "$0"; exit 0;;
    *) echo "compact.sh: unknown option $1" >&2; exit 2;;
  esac
done
[[ "$LAPS" =~ ^[1-9][0-9]*$ ]] || { echo "compact.sh: --laps takes a positive integer" >&2; exit 2; }
[[ "$RUNS" =~ ^[1-9][0-9]*$ ]] || { echo "compact.sh: --runs takes a positive integer" >&2; exit 2; }
if [[ -z "$OUT" ]]; then mkdir -p /tmp/compactbench; OUT=$(mktemp -d /tmp/compactbench/run.XXXXXX); fi
mkdir -p "$OUT"
cd "$OUT"
# config/real_rates.yaml with sim.laps: N under its sim: block.
awk -v n="$LAPS" '{ print } /^sim:$/ { print "  laps: " n }' "$ROOT/config/real_rates.yaml" > rr.yaml
sed 's/extra_markers: 43 /extra_markers: 93 /' "$ROOT/config/real_rates.yaml" > rr100.yaml
echo "[compact] load at the start: $(uptime | sed 's/.*load/load/')"
"$BIN/mocart-simlog" --sim rectangle_cw --seed 1 --config rr.yaml -o in.lcmlog > /dev/null 2>&1
"$BIN/mocart-simlog" --sim straight_20m --seed 1 --config rr100.yaml -o m100.lcmlog > /dev/null 2>&1
"$BIN/mocart-loginfo" in.lcmlog > in.info || true
"$BIN/mocart-loginfo" m100.lcmlog > m100.info || true
dur=$(awk 'NR == 1 { for (i = 1; i <= NF; ++i) if ($(i + 1) == "s") { print $i; exit } }' in.info)
per_msg() { awk -v c="$2" '$1 == c { printf "%.0f", $4 / $2 }' "$1"; }
datagram() { echo $(( 8 + ${#2} + 1 + $(per_msg "$1" "$2") )); }
cat in.lcmlog > /dev/null
"$BIN/mocart-offline" in.lcmlog --config rr.yaml -o out.lcmlog > /dev/null 2>&1   # untimed: the page cache warm
: > off.times; : > cp.times
for ((r = 1; r <= RUNS; ++r)); do
  rm -f out.lcmlog; sync
  /usr/bin/time -f "%e %U %S" -o off.time "$BIN/mocart-offline" in.lcmlog --config rr.yaml -o out.lcmlog > off.out 2>&1
  cat off.time >> off.times
  sync
  /usr/bin/time -f "%e %U %S" -o cp.time cp out.lcmlog copy.lcmlog
  cat cp.time >> cp.times
  rm -f copy.lcmlog
done
# The floor under mocart-offline: its log code alone, no decoding or estimation (mocart-bench-logcopy, through
# LogReader and LogWriter, one thread): the input read (mocart-offline reads it twice: the estimation's pass and the
# smoothed markers'), its output read, and its output copied (read and written). The output's writing is the copy
# less its read; the floor's CPU is two reads of the input and one writing of the output, and on two cores its wall
# is at best half that.
: > rin.times; : > rout.times; : > cout.times
for ((r = 1; r <= RUNS; ++r)); do
  "$BIN/mocart-bench-logcopy" --read in.lcmlog | awk '{ print $6 }' >> rin.times
  "$BIN/mocart-bench-logcopy" --read out.lcmlog | awk '{ print $6 }' >> rout.times
  "$BIN/mocart-bench-logcopy" out.lcmlog copy.lcmlog | awk '{ print $6 }' >> cout.times
  rm -f copy.lcmlog
done
median() { sort -n "$1" | awk -v n="$RUNS" 'NR == int((n + 1) / 2)'; }
read_in=$(median rin.times); read_out=$(median rout.times); copy_out=$(median cout.times)
median_row() { sort -n -k1,1 "$1" | awk -v n="$RUNS" 'NR == int((n + 1) / 2)'; }   # the run of the median wall
read -r off_wall off_user off_sys <<< "$(median_row off.times)"
read -r cp_wall _ _ <<< "$(median_row cp.times)"
off_all=$(awk '{ printf "%s%s", sep, $1; sep = ", " }' off.times)
in_b=$(stat -c %s in.lcmlog); out_b=$(stat -c %s out.lcmlog)
# The cart's own channels: every event but the simulation's GROUND_TRUTH and SESSION_INFO, written as a plain log
# (lcm.EventLog) and then in chunks as mocart's writers write (mocart-upgrade); and the recorded log plain, for the
# size the chunks save.
PYTHONPATH="$ROOT/build/lcmtypes/gen:$ROOT/tools/pylib" "$ROOT/.venv/bin/python" - in.lcmlog cart.plain.lcmlog <<'PY'
import sys, lcm, mocart_log
out = lcm.EventLog(sys.argv[2], "w", overwrite=True)
for e in mocart_log.events(sys.argv[1]):
    if e.channel not in ("GROUND_TRUTH", "SESSION_INFO"):
        out.write_event(e.timestamp, e.channel, e.data)
out.close()
PY
# (This checkout's mocart-upgrade, whatever MOCART_BIN is: a measurement, not what is measured.)
"$ROOT/build/bin/mocart-upgrade" cart.plain.lcmlog -o cart.lcmlog > /dev/null 2>&1
"$ROOT/build/bin/mocart-upgrade" --no-chunks in.lcmlog -o in.plain.lcmlog > /dev/null 2>&1
"$ROOT/build/bin/mocart-upgrade" --no-chunks out.lcmlog -o out.plain.lcmlog > /dev/null 2>&1
cart_b=$(stat -c %s cart.lcmlog); in_plain_b=$(stat -c %s in.plain.lcmlog); out_plain_b=$(stat -c %s out.plain.lcmlog)
rm -f cart.plain.lcmlog in.plain.lcmlog out.plain.lcmlog
verdict() { awk -v v="$1" -v t="$2" -v op="$3" 'BEGIN { ok = op == "<=" ? v <= t : v >= t; print ok ? "PASS" : "MISS" }'; }
gb_h() { awk -v b="$1" -v d="$dur" 'BEGIN { printf "%.2f", b * 3600 / d / 1e9 }'; }
rt=$(awk -v d="$dur" -v w="$off_wall" 'BEGIN { printf "%.0f", d / w }')
vs_cp=$(awk -v a="$off_wall" -v b="$cp_wall" 'BEGIN { printf "%.1f", a / b }')
d50=$(datagram in.info MOCAP_POINTS); d100=$(datagram m100.info MOCAP_POINTS)
echo
echo "session: $LAPS laps of rectangle_cw at config/real_rates.yaml, $dur s; mocart-offline wall $off_wall s, user $off_user s, sys $off_sys s (the median of $RUNS: $off_all s); cp $cp_wall s"
printf '%-52s %18s %12s  %s\n' "figure" "now" "target" "verdict"
printf '%-52s %18s %12s  %s\n' "50-marker MOCAP_POINTS datagram, bytes" "$d50" "<= 1472" "$(verdict "$d50" 1472 '<=')"
printf '%-52s %18s %12s  %s\n' "100-marker MOCAP_POINTS datagram, bytes" "$d100" "<= 1472" "$(verdict "$d100" 1472 '<=')"
printf '%-52s %18s %12s  %s\n' "recorded log, GB an hour (the simulation's)" "$(gb_h "$in_b")" "<= 0.8" "$(verdict "$(gb_h "$in_b")" 0.8 '<=')"
printf '%-52s %18s %12s  %s\n' "  the same as a plain LCM log (no chunks), GB an hour" "$(gb_h "$in_plain_b")" "" ""
printf '%-52s %18s %12s  %s\n' "  the cart's channels alone, GB an hour" "$(gb_h "$cart_b")" "<= 0.8" "$(verdict "$(gb_h "$cart_b")" 0.8 '<=')"
printf '%-52s %18s %12s  %s\n' "mocart-offline output, GB an hour" "$(gb_h "$out_b")" "<= 1.0" "$(verdict "$(gb_h "$out_b")" 1.0 '<=')"
printf '%-52s %18s %12s  %s\n' "  the same as a plain LCM log (no chunks), GB an hour" "$(gb_h "$out_plain_b")" "" ""
printf '%-52s %18s %12s  %s\n' "mocart-offline, real time / wall" "${rt}x" ">= 2000x" "$(verdict "$rt" 2000 '>=')"
printf '%-52s %18s %12s  %s\n' "mocart-offline / cp of its output" "${vs_cp}x" "<= 1.5x" "$(verdict "$vs_cp" 1.5 '<=')"
floor=$(awk -v a="$read_in" -v b="$read_out" -v c="$copy_out" 'BEGIN { printf "%.2f", 2 * a + c - b }')
floor_rt=$(awk -v d="$dur" -v f="$floor" 'BEGIN { printf "%.0f", d / (f / 2) }')
floor_cp=$(awk -v f="$floor" -v b="$cp_wall" 'BEGIN { printf "%.1f", f / 2 / b }')
echo "the floor, mocart-offline's log code alone (no estimation): the input read ${read_in} s (twice), the output written"
echo "  $(awk -v c="$copy_out" -v b="$read_out" 'BEGIN { printf "%.2f", c - b }') s (copied ${copy_out} s, read ${read_out} s): ${floor} s of CPU, at best ${floor_rt}x real time and ${floor_cp}x cp on two cores"
echo
echo "per channel (in.lcmlog):"
# Per channel: events, payload bytes, per message, and an hour of it: the payload, and the log's framing of each event
# (28 bytes of LCM's event header and the channel's name: lcm-logger's format).
per_channel() {
  awk -v d="$dur" 'NR > 3 && NF >= 6 && $2 ~ /^[0-9]+$/ {
    printf "  %-30s %9d events %12d bytes %5.0f B/message; GB an hour: %.3f payload + %.3f framing\n",
           $1, $2, $4, $4 / $2, $4 * 3600 / d / 1e9, $2 * (28 + length($1)) * 3600 / d / 1e9 }' "$1"
}
per_channel in.info
"$BIN/mocart-loginfo" out.lcmlog > out.info 2>&1 || true
echo "per channel (out.lcmlog, mocart-offline's output: what it computed, LOG_SOURCE naming in.lcmlog):"
per_channel out.info
echo "[compact] logs in $OUT; load at the end: $(uptime | sed 's/.*load/load/')"
