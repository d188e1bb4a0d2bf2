#!/usr/bin/env bash
# Offline benchmark: mocart-offline on a long simulated session against the log I/O floor, in one run.
#   bench/offline.sh [--config FILE] [--hours H] [--sim SCENARIO] [--seed N] [--input LOG] [--runs N] [--keep DIR]
# Writes the session with mocart-simlog (or takes --input LOG), then times, each --runs times (median; default 3),
# interleaved so that the machine's load falls on all alike:
#   (a) mocart-offline IN -o OUT, the whole process as a user runs it, with the smoother and with --no-smooth;
#   (b) mocart-bench-logcopy OUT COPY: every event of mocart-offline's output through mocart's own LogReader and
#       LogWriter, unchanged (checked byte for byte against OUT once), and --read (LogReader alone);
#   (c) cp OUT COPY: the physical floor of writing that output (last in odd rounds, first in even ones: below).
# and prints events, bytes, seconds, the ratios (offline / cp, copy / cp, simulated s / offline s) and the targets
# (offline <= 1.5x cp, >= 1000x real time) with PASS/MISS. No drop_caches: every file is in the page cache (the input
# is read once before the timed runs; 24 GiB of memory hold a one-hour session's logs), and `sync` runs before each
# timed command (outside its time) so that no command pays for another's writeback. On a VM that returns free memory
# to its host (free page reporting), each command also waits for that to go quiet, so that every command starts from
# the same memory state (settle() below says why). The machine's load (uptime) is printed at the start and the end.
#   --sim: the scenario (default rectangle_cw). --hours H: as many laps of it (sim.laps, a closed path) as make H
#     hours, in a config written beside the logs on top of --config; without it the config's own laps (one: ~100 s).
#   The benchmark's session: --config config/real_rates_1h.yaml (50 markers at 200 Hz, KVH 1000 Hz, encoders
#     100 Hz, 36 laps: ~1 h).
#   --keep DIR: the logs go to DIR and stay; otherwise to /tmp/offbench/run.XXXXXX, removed at the end.
# Run by hand (not a test); figures in bench/README.md, "Offline".
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${MOCART_BIN:-$ROOT/build/bin}"
CONFIG=""; HOURS=""; SIM=""; SEED=1; INPUT=""; RUNS=3; KEEP=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --config) CONFIG="$2"; shift 2;;
    --hours) HOURS="$2"; shift 2;;
    --sim) SIM="$2"; shift 2;;
    --seed) SEED="$2"; shift 2;;
    --input) INPUT="$2"; shift 2;;
    --runs) RUNS="$2"; shift 2;;
    --keep) KEEP="$2"; shift 2;;
    -h|--help) sed -n '2,25p' "$0"; exit 0;;
    *) echo "offline.sh: unknown option '$1' (see --help)" >&2; exit 2;;
  esac
done
[[ -z "$CONFIG" || -f "$CONFIG" ]] || { echo "offline.sh: --config '$CONFIG': no such file" >&2; exit 2; }
[[ -z "$INPUT" || -f "$INPUT" ]] || { echo "offline.sh: --input '$INPUT': no such file" >&2; exit 3; }
[[ "$RUNS" =~ ^[1-9][0-9]*$ ]] || { echo "offline.sh: --runs '$RUNS': expected a whole number >= 1" >&2; exit 2; }
[[ -z "$HOURS" || "$HOURS" =~ ^[0-9]*\.?[0-9]+$ ]] || { echo "offline.sh: --hours '$HOURS': expected hours > 0" >&2; exit 2; }
for b in mocart-simlog mocart-offline mocart-bench-logcopy; do
  [[ -x "$BIN/$b" ]] || { echo "offline.sh: $BIN/$b missing: build first (cmake --build build)" >&2; exit 3; }
done
if [[ -n "$KEEP" ]]; then OUT="$KEEP"; mkdir -p "$OUT"; else mkdir -p /tmp/offbench; OUT="$(mktemp -d /tmp/offbench/run.XXXXXX)"; fi
cleanup() { [[ -n "$KEEP" ]] || rm -rf "$OUT"; }
trap cleanup EXIT
echo "offline.sh: logs in $OUT ($([[ -n "$KEEP" ]] && echo kept || echo removed at the end)); $(nproc) cores; load at start: $(uptime | sed 's/.*load/load/')"
echo "disk: $(df -h --output=avail "$OUT" | tail -1 | tr -d ' ') free on $(df --output=target "$OUT" | tail -1)"

# ---- the session ------------------------------------------------------------------------------------------------
SIM="${SIM:-rectangle_cw}"
if [[ -z "$INPUT" ]]; then
  cfg_args=()
  [[ -n "$CONFIG" ]] && cfg_args=(--config "$CONFIG")
  if [[ -n "$HOURS" ]]; then
    # sim.laps on top of the given config (a closed path: rectangle_cw/ccw), as many laps as make H hours: one lap's
    # length from mocart-simlog --info.
    merge() {  # merge LAPS OUT: the given config with sim.laps = LAPS
      "$ROOT/.venv/bin/python" - "$CONFIG" "$1" "$2" <<'PY'
import sys, yaml
src, laps, dst = sys.argv[1], int(sys.argv[2]), sys.argv[3]
cfg = (yaml.safe_load(open(src)) or {}) if src else {}
cfg.setdefault("sim", {})["laps"] = laps
yaml.safe_dump(cfg, open(dst, "w"), sort_keys=False)
PY
    }
    merge 1 "$OUT/lap.yaml"
    lap_s=$("$BIN/mocart-simlog" --sim "$SIM" --seed "$SEED" --config "$OUT/lap.yaml" --info | awk '$1 == "duration_s" { print $2 }')
    laps=$(awk -v h="$HOURS" -v l="$lap_s" 'BEGIN { n = int(h * 3600 / l + 0.5); print n < 1 ? 1 : n }')
    merge "$laps" "$OUT/session.yaml"
    echo "session: $laps laps of $SIM ($lap_s s each) for --hours $HOURS"
    cfg_args=(--config "$OUT/session.yaml")
  fi
  INPUT="$OUT/session.lcmlog"
  echo "session: mocart-simlog --sim $SIM --seed $SEED ${cfg_args[*]} -o $INPUT"
  "$BIN/mocart-simlog" --sim "$SIM" --seed "$SEED" "${cfg_args[@]}" -o "$INPUT" 2> "$OUT/simlog.err" || { cat "$OUT/simlog.err" >&2; exit 1; }
  OFFLINE_CFG=("${cfg_args[@]}")
else
  OFFLINE_CFG=()
  [[ -n "$CONFIG" ]] && OFFLINE_CFG=(--config "$CONFIG")
fi
in_bytes=$(stat -c %s "$INPUT")
# Room for the outputs: the smoothed output is about 3x the input (MARKERS_WORLD and MARKERS_WORLD_SMOOTHED), the
# unsmoothed about 2x, and a copy of each.
need=$(( in_bytes * 12 ))
avail=$(( $(df --output=avail -B1 "$OUT" | tail -1) ))
if (( avail < need )); then
  echo "offline.sh: $OUT has $((avail >> 20)) MiB free, the runs need about $((need >> 20)) MiB (12x the input)" >&2; exit 1
fi
read_in=$("$BIN/mocart-bench-logcopy" --read "$INPUT")   # also warms the page cache with the input
field() { awk -v k="$2" '{ for (i = 1; i < NF; ++i) if ($i == k) print $(i + 1) }' <<< "$1"; }
in_events=$(field "$read_in" events)
sim_s=$(awk -v a="$(field "$read_in" first_us)" -v b="$(field "$read_in" last_us)" 'BEGIN { printf "%.1f", (b - a) / 1e6 }')
echo "input: $INPUT: $in_events events, $in_bytes bytes, $sim_s s of session"

# ---- the timed runs -----------------------------------------------------------------------------------------------
declare -A T U   # wall seconds and user+sys seconds per run, "name run"
# On a VM with free page reporting (virtio-balloon: /sys/module/page_reporting), memory freed by a command (a deleted
# log's page cache) goes back to the host within seconds, and the next command that writes pays the host's fault on
# every page it touches afresh: 7-10 s a GB here, against 0.5 s a GB for pages still held. Whichever command runs
# right after a deletion, and writes fast enough to win the race, gets held pages: the earlier version of this bench
# gave cp that advantage (7.2x one run, 2.1x the next). So before each command the reporting is let go quiet: every
# command starts from the state a fresh command finds, with its output's pages to fault in.
REPORTED=/sys/module/page_reporting/parameters/reported_kib
settle() {  # until no memory was reported to the host for 3 s (at most 60 s)
  [[ -r "$REPORTED" ]] || return 0
  local last now same=0 i
  last=$(cat "$REPORTED")
  for ((i = 0; i < 60 && same < 3; ++i)); do
    sleep 1; now=$(cat "$REPORTED")
    if [[ "$now" == "$last" ]]; then same=$((same + 1)); else same=0; last="$now"; fi
  done
}
if [[ -r "$REPORTED" ]]; then
  echo "memory: free page reporting is on (VM): each command starts after the reporting went quiet (see settle())"
else
  echo "memory: no free page reporting: freed page cache stays with the machine"
fi
timed() {  # timed NAME CMD...: wall (whole process) and CPU time of one command, after a sync and settle
  local name="$1"; shift
  sync
  settle
  /usr/bin/time -f "%e %U %S" -o "$OUT/time.txt" "$@" > "$OUT/$name.out" 2> "$OUT/$name.err" ||
    { echo "offline.sh: '$*' failed:" >&2; tail -5 "$OUT/$name.err" >&2; exit 1; }
  read -r w u s < "$OUT/time.txt"
  T["$name $r"]=$w; U["$name $r"]=$(awk -v u="$u" -v s="$s" 'BEGIN { print u + s }')
}
cp_both() {  # the two cp runs, of the outputs there are (the same bytes every round)
  timed cp cp "$OUT/smooth.lcmlog" "$OUT/cp.lcmlog"
  rm -f "$OUT/cp.lcmlog"
  timed cp_ns cp "$OUT/nosmooth.lcmlog" "$OUT/cp.lcmlog"
  rm -f "$OUT/cp.lcmlog"
}
# The order alternates: odd rounds time mocart-offline first, right after the previous round's outputs are deleted,
# and cp last; even rounds time cp first, of the previous round's outputs (the same bytes: the runs are
# deterministic), and then delete them. Whichever runs first after a deletion is the likelier to find held memory
# (settle() above), so each gets that place in turn.
for ((r = 1; r <= RUNS; ++r)); do
  order="offline first"
  if (( r % 2 == 0 )); then order="cp first"; cp_both; fi
  rm -f "$OUT"/smooth.lcmlog "$OUT"/nosmooth.lcmlog "$OUT"/copy.lcmlog "$OUT"/cp.lcmlog
  timed offline "$BIN/mocart-offline" "$INPUT" "${OFFLINE_CFG[@]}" -o "$OUT/smooth.lcmlog"
  timed offline_ns "$BIN/mocart-offline" "$INPUT" "${OFFLINE_CFG[@]}" --no-smooth -o "$OUT/nosmooth.lcmlog"
  timed logcopy "$BIN/mocart-bench-logcopy" "$OUT/smooth.lcmlog" "$OUT/copy.lcmlog"
  if (( r == 1 )); then
    cmp -s "$OUT/smooth.lcmlog" "$OUT/copy.lcmlog" || { echo "offline.sh: the pass-through copy differs from its input" >&2; exit 1; }
  fi
  rm -f "$OUT/copy.lcmlog"
  timed logread "$BIN/mocart-bench-logcopy" --read "$OUT/smooth.lcmlog"
  timed logcopy_ns "$BIN/mocart-bench-logcopy" "$OUT/nosmooth.lcmlog" "$OUT/copy.lcmlog"
  rm -f "$OUT/copy.lcmlog"
  if (( r % 2 == 1 )); then cp_both; fi
  echo "run $r/$RUNS ($order): offline ${T[offline $r]} s, --no-smooth ${T[offline_ns $r]} s, logcopy ${T[logcopy $r]} s, cp ${T[cp $r]} s; cp of the --no-smooth output ${T[cp_ns $r]} s"
done
median() {  # median NAME ARRAY: the median over the runs
  local -n a="$2"; local v=()
  for ((r = 1; r <= RUNS; ++r)); do v+=("${a["$1 $r"]}"); done
  printf "%s\n" "${v[@]}" | sort -g | awk '{ x[NR] = $1 } END { print (NR % 2) ? x[(NR + 1) / 2] : (x[NR / 2] + x[NR / 2 + 1]) / 2 }'
}
out_events=$(field "$(cat "$OUT/logread.out")" events)
out_bytes=$(stat -c %s "$OUT/smooth.lcmlog")
ns_events=$(field "$(cat "$OUT/logcopy_ns.out")" events)
ns_bytes=$(stat -c %s "$OUT/nosmooth.lcmlog")
echo
echo "load at end: $(uptime | sed 's/.*load/load/'); input in the page cache, no drop_caches; sync and settle before each command; median of $RUNS"
printf "%-44s %12s %15s %10s %10s\n" "what" "events" "bytes" "wall s" "cpu s"
row() { printf "%-44s %12s %15s %10.3f %10.3f\n" "$1" "$2" "$3" "$(median "$4" T)" "$(median "$4" U)"; }
row "mocart-offline (smoothed), whole process" "$in_events" "$in_bytes" offline
row "mocart-offline --no-smooth, whole process" "$in_events" "$in_bytes" offline_ns
row "logcopy of the smoothed output" "$out_events" "$out_bytes" logcopy
row "logread (LogReader only) of it" "$out_events" "$out_bytes" logread
row "cp of the smoothed output" "-" "$out_bytes" cp
row "logcopy of the --no-smooth output" "$ns_events" "$ns_bytes" logcopy_ns
row "cp of the --no-smooth output" "-" "$ns_bytes" cp_ns
echo
verdict() { awk -v x="$1" -v t="$2" -v op="$3" 'BEGIN { ok = (op == "<=") ? x <= t : x >= t; print ok ? "PASS" : "MISS" }'; }
ratio() { awk -v a="$(median "$1" T)" -v b="$(median "$2" T)" 'BEGIN { printf "%.2f", a / b }'; }
rt() { awk -v s="$sim_s" -v a="$(median "$1" T)" 'BEGIN { printf "%.0f", s / a }'; }
r1=$(ratio offline cp); r2=$(ratio offline_ns cp_ns); r3=$(ratio logcopy cp); r4=$(ratio logcopy_ns cp_ns)
x1=$(rt offline); x2=$(rt offline_ns)
printf "%-58s %8s   target %-8s %s\n" "offline (smoothed) / cp of its output" "${r1}x" "<= 1.5x" "$(verdict "$r1" 1.5 "<=")"
printf "%-58s %8s   target %-8s %s\n" "offline --no-smooth / cp of its output" "${r2}x" "<= 1.5x" "$(verdict "$r2" 1.5 "<=")"
printf "%-58s %8s\n" "logcopy / cp (smoothed output)" "${r3}x"
printf "%-58s %8s\n" "logcopy / cp (--no-smooth output)" "${r4}x"
cpu() { awk -v a="$(median "$1" U)" -v b="$(median "$2" U)" 'BEGIN { printf "%.2f", (b > 0) ? a / b : 0 }'; }
printf "%-58s %8s\n" "cpu: offline (smoothed) / cp, user+sys s" "$(cpu offline cp)x"
printf "%-58s %8s\n" "cpu: logcopy / cp (smoothed output), user+sys s" "$(cpu logcopy cp)x"
printf "%-58s %8s   target %-8s %s\n" "simulated s / offline s (smoothed)" "${x1}x" ">= 1000x" "$(verdict "$x1" 1000 ">=")"
printf "%-58s %8s   target %-8s %s\n" "simulated s / offline s (--no-smooth)" "${x2}x" ">= 1000x" "$(verdict "$x2" 1000 ">=")"
