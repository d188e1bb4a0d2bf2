#!/usr/bin/env bash
# bench/latency.sh: the latency and CPU benchmark (bench/README.md, "Latency and CPU"). Run by hand.
#   bench/latency.sh [--config FILE] [--seconds N] [--sim SCENARIO] [--seed N] [--warmup S] [--out DIR] [--strict] [--before] [--load] [--view]
# In one private network namespace (tools/mocart-netns): a bare LCM relay (mocart-bench-relay: ENCODERS' bytes
# republished on ENCODERS_RELAY, no decode) started beside a live simulated session (tools/mocart-session at
# speed 1). After --warmup s (default 3) of the drivers' stream, the steady part lasts --seconds s (default 60; less
# if the scenario ends sooner): /proc/<pid>/stat of every pipeline process is sampled at its start and end, then the
# session is stopped (by PID) if it still runs. bench/latency.py prints, from the recorder's log, the bare hop and
# each method's latency (p50 / p99 / max, ratios to the hop) for inputs received in the steady part, and each
# process's CPU share, with the targets. Exit 0 whatever the targets (--strict: 1 when one is missed); 2 bad
# command line; 3 something missing; otherwise the failing step's code. --before: the receive paths before the
# estimator's own sockets (MOCART_BUS_LCM_RECEIVE=1: the estimator and recorder through LCM's receive thread; the relay
# with no kernel filter, taking the whole bus), for the before/after in bench/README.md. --load: the benchmarks' load
# (bench/load.sh: one core kept busy and an fsync'ing writer in DIR) for the whole run, stopped by PID at the end.
# --view: tools/mocart-view on the same bus for the whole run (serving its page on loopback, no browser, saving its
# recording in DIR/view.rrd), its CPU sampled with the others' (role "view"): what it costs, and whether the other
# processes' figures change beside it (bench/README.md, "mocart-view").
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${MOCART_BIN:-$ROOT/build/bin}"
PY="$ROOT/.venv/bin/python"
GEN="${MOCART_PYTHONPATH:-$ROOT/build/lcmtypes/gen}"

usage() { sed -n '3p' "$0" | sed 's/^# *//'; }
orig=("$@")
config=""; seconds=60; scenario=rectangle_cw; seed=1; warmup=3; out=""; strict=0; speed=1; before=0; load=0; with_view=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --config) config="$(realpath -e "$2" 2>/dev/null)" || { echo "latency.sh: --config '$2': no such file" >&2; exit 2; }; shift 2;;
    --seconds) seconds="$2"; shift 2;;
    --sim) scenario="$2"; shift 2;;
    --seed) seed="$2"; shift 2;;
    --warmup) warmup="$2"; shift 2;;
    --out) out="$(realpath -m "$2")"; shift 2;;
    --strict) strict=1; shift;;
    --before) before=1; shift;;
    --load) load=1; shift;;
    --view) with_view=1; shift;;
    -h|--help) usage; exit 0;;
    *) echo "latency.sh: unknown option '$1'" >&2; usage >&2; exit 2;;
  esac
done
for v in seconds warmup; do
  [[ ${!v} =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "latency.sh: --$v '${!v}': expected a number of seconds" >&2; exit 2; }
done
for b in mocart-bench-relay mocart-simlog mocart-record mocart-estimator mocart-loginfo; do
  [[ -x "$BIN/$b" ]] || { echo "latency.sh: $BIN/$b not built (cmake --build build)" >&2; exit 3; }
done
[[ -x "$PY" ]] || { echo "latency.sh: $PY missing (scripts/setup.sh)" >&2; exit 3; }
[[ -f "$GEN/mocart/__init__.py" ]] || { echo "latency.sh: no generated Python types in $GEN (build first)" >&2; exit 3; }

# Everything below runs in one private network namespace: the relay and the session share its loopback.
if [[ "${MOCART_IN_NETNS:-}" != 1 ]]; then exec "$ROOT/tools/mocart-netns" "$0" "${orig[@]}"; fi

[[ -n "$out" ]] || out="$(mktemp -d /tmp/mocart-latbench.XXXXXX)"
mkdir -p "$out"
cfg_args=(); [[ -n "$config" ]] && cfg_args=(--config "$config")
info=$("$BIN/mocart-simlog" --sim "$scenario" --seed "$seed" "${cfg_args[@]}" --info) || exit $?  # 2: bad scenario/config
read -r _ duration <<< "$(head -1 <<< "$info")"
echo "[latency] $scenario seed $seed, speed $speed (${duration} s), config ${config:-built-in defaults}; out $out"
echo "[latency] load before: $(uptime | sed 's/.*load average/load average/'); $(nproc) cores"

now_us() { date +%s%6N; }
# A process's parent pid and utime + stime (clock ticks): /proc/<pid>/stat after the command name's ')'.
stat_fields() {  # PID -> "PPID TICKS STATE" (nothing if it is gone)
  local line rest
  read -r line 2>/dev/null < "/proc/$1/stat" || return 0
  rest=${line##*) }
  # shellcheck disable=SC2086
  set -- $rest
  echo "$2 $(( ${12} + ${13} )) $1"
}
descendants() {  # PID -> every descendant's pid, one a line (one pass over /proc, then down the tree)
  local f line rest pid queue=("$1") p
  local -A kids=()
  for f in /proc/[0-9]*/stat; do
    read -r line 2>/dev/null < "$f" || continue
    pid=${line%% *}; rest=${line##*) }; rest=${rest#* }
    kids[${rest%% *}]+="$pid "
  done
  while [[ ${#queue[@]} -gt 0 ]]; do
    p=${queue[0]}; queue=("${queue[@]:1}")
    for pid in ${kids[$p]:-}; do echo "$pid"; queue+=("$pid"); done
  done
}
prog_name() { local a; a=$({ tr '\0' '\n' < "/proc/$1/cmdline"; } 2>/dev/null | head -1); basename "${a:-?}"; }
role_of() {
  case "$1" in
    mocart-record|mocart-estimator|mocart-encoders|mocart-gyro|mocart-mocap) echo pipeline;;
    mocart-bench-relay) echo relay;;
    bash|sh|sleep|awk|sed|grep|date|head|tail|tr|mocart-simlog|mocart-loginfo) echo "";;  # the session script's helpers
    *) echo other;;  # fake devices (simulated sensors) and anything else the session started: not the cart's software
  esac
}
sample_cpu() {  # FILE: "ROLE NAME PID TICKS MONOTONIC_S" per process
  local file="$1" pid name role fields mono ticks
  : > "$file"
  for pid in $(descendants "$session") "$relay" ${view:+"$view"}; do
    name=$(prog_name "$pid"); role=$(role_of "$name")
    [[ "$pid" == "${view:-}" ]] && { name=mocart-view; role=view; }
    [[ -n "$role" ]] || continue
    fields=$(stat_fields "$pid"); [[ -n "$fields" ]] || continue
    read -r mono _ < /proc/uptime
    read -r _ ticks _ <<< "$fields"
    echo "$role $name $pid $ticks $mono" >> "$file"
  done
}

relay=""; session=""; view=""; pids=()
cleanup() {
  for p in "$session" "$relay" "$view" "${pids[@]}"; do [[ -n "$p" ]] && kill -TERM "$p" 2>/dev/null || true; done
  rm -f "$out/fsync-load.bin"
}
trap cleanup EXIT
if [[ $load == 1 ]]; then
  # shellcheck source=bench/load.sh
  source "$ROOT/bench/load.sh"
  start_load "$out"
fi
trap 'echo "[latency] interrupted"; exit 130' INT TERM

relay_args=()
if [[ $before == 1 ]]; then export MOCART_BUS_LCM_RECEIVE=1; relay_args=(--no-filter); echo "[latency] --before: LCM's receive paths"; fi
"$BIN/mocart-bench-relay" "${relay_args[@]}" > "$out/relay.out" 2>&1 & relay=$!
if [[ $with_view == 1 ]]; then
  "$ROOT/tools/mocart-view" --rrd "$out/view.rrd" > "$out/view.out" 2>&1 & view=$!
  for _ in $(seq 1 100); do grep -q "listening on" "$out/view.out" 2>/dev/null && break; sleep 0.1; done
  grep -q "listening on" "$out/view.out" || { echo "[latency] mocart-view did not start ($out/view.out)" >&2; exit 1; }
  echo "[latency] --view: mocart-view pid $view ($(grep -o 'open http[^ ]*' "$out/view.out"))"
fi
MOCART_PROGRESS=0 "$ROOT/tools/mocart-session" --sim "$scenario" --seed "$seed" --speed "$speed" "${cfg_args[@]}" \
  --out "$out/session" > "$out/session.out" 2>&1 & session=$!
echo "[latency] relay pid $relay, mocart-session pid $session"

# The drivers' start instant: their --start-utime (the session gives the same one to the three).
start_us=""
for _ in $(seq 1 300); do
  for pid in $(descendants "$session"); do
    [[ $(prog_name "$pid") == mocart-encoders ]] || continue
    start_us=$({ tr '\0' '\n' < "/proc/$pid/cmdline"; } 2>/dev/null | sed -n '/^--start-utime$/{n;p}')
  done
  [[ -n "$start_us" ]] && break
  kill -0 "$session" 2>/dev/null || break
  sleep 0.1
done
if [[ -z "$start_us" ]]; then
  echo "[latency] the session's drivers never started ($out/session.out):" >&2; tail -5 "$out/session.out" >&2
  exit 1
fi
# The steady part: from warm-up after the drivers' start to --seconds later, ending 1 s before the scenario does.
from_us=$(awk -v s="$start_us" -v w="$warmup" 'BEGIN{printf "%.0f", s + w * 1e6}')
to_us=$(awk -v f="$from_us" -v n="$seconds" -v s="$start_us" -v d="$duration" -v v="$speed" \
  'BEGIN{t = f + n * 1e6; e = s + (d / v - 1) * 1e6; printf "%.0f", (t < e ? t : e)}')
if (( to_us <= from_us )); then echo "[latency] the scenario is shorter than the warm-up" >&2; exit 2; fi
wait_until() { local d; d=$(( $1 - $(now_us) )); (( d > 0 )) && sleep "$(awk -v d="$d" 'BEGIN{printf "%.3f", d / 1e6}')"; return 0; }
wait_until "$from_us"
sample_cpu "$out/cpu_start.txt"
echo "[latency] steady part: $(awk -v a="$from_us" -v b="$to_us" 'BEGIN{printf "%.1f", (b - a) / 1e6}') s; processes: $(awk '{printf "%s%s(%s)", (NR > 1 ? " " : ""), $2, $3}' "$out/cpu_start.txt")"
wait_until "$to_us"
sample_cpu "$out/cpu_end.txt"
load_during=$(uptime | sed 's/.*load average/load average/')

# Stop the session (by PID) if the scenario still runs; the recorder, its child, must have closed the log.
rec=$(awk '$2 == "mocart-record" {print $3}' "$out/cpu_start.txt")
if kill -0 "$session" 2>/dev/null && [[ -n "$(descendants "$session")" ]]; then
  sleep 0.5  # the last inputs' outputs reach the recorder
  kill -TERM "$session" 2>/dev/null || true
fi
wait "$session" 2>/dev/null || true
session=""
for _ in $(seq 1 100); do
  [[ -n "$rec" ]] || break
  st=$(stat_fields "$rec"); [[ -z "$st" || ${st##* } == Z ]] && break
  sleep 0.1
done
kill -TERM "$relay" 2>/dev/null || true
wait "$relay" 2>/dev/null || true
relay=""
if [[ -n "$view" ]]; then
  kill -TERM "$view" 2>/dev/null || true
  wait "$view" 2>/dev/null || true
  view=""
  grep -E "^\[mocart-view\] [0-9]+ messages counted" "$out/view.out" | sed 's/^/[latency] /' || true
fi
cleanup
trap - EXIT
log="$out/session/session.lcmlog"
[[ -s "$log" ]] || { echo "[latency] no log at $log ($out/session.out)" >&2; exit 1; }
echo "[latency] $(cat "$out/relay.out")"
"$BIN/mocart-loginfo" "$log" > "$out/loginfo.txt" 2>&1 || true
sed -n '/^seq gaps/p' "$out/loginfo.txt" | sed 's/^/[latency] log: /'
# Which channel lost them (ENCODERS_RELAY: messages the relay itself missed; the hop row counts them too).
grep -E "on arrival at the recorder: .*seq gaps [1-9]" "$out/loginfo.txt" | sed 's/^ */[latency] log: /' || true
grep -hoE "late_processed_[a-z]+=[0-9]+" "$out/session/estimator.out" 2>/dev/null | tail -3 | tr '\n' ' ' | sed 's/^/[latency] estimator: /;s/$/\n/' || true
echo "[latency] load during the steady part: $load_during"
echo
strict_arg=(); [[ $strict == 1 ]] && strict_arg=(--strict)
PYTHONPATH="$GEN${PYTHONPATH:+:$PYTHONPATH}" "$PY" "$ROOT/bench/latency.py" "$log" --from-us "$from_us" --to-us "$to_us" \
  --cpu-start "$out/cpu_start.txt" --cpu-end "$out/cpu_end.txt" --json "$out/latency.json" "${strict_arg[@]}"
