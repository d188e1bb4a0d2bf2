#!/usr/bin/env bash
# bench/live_cpu.sh: the CPU of the live processes (three drivers, estimator, recorder) over one simulated session
# at real time (bench/README.md, "CPU of the live processes"). Each process logs one line at its clean exit
# ("cpu: user .. s, sys .. s, wall .. s, .. % of one core": getrusage of the whole process, LCM's threads included,
# mocart::formatCpuUsage); this runs tools/mocart-session (in its private network namespace) and tabulates them
# with their sum against the issue's budget (10 % of one core).
#   --perf S   also `perf record -g` each live process for S seconds from 20 s in (a second pass over the same
#              session would change the figures: perf's own cost is in this run's table), reports in DIR/perf_*.txt
#   --nofilter MOCART_BUS_NOFILTER=1: the estimator's socket takes the whole bus (the kernel filter's before/after)
# Any other option goes to tools/mocart-session (--sim, --seed, --config, --speed; default --speed 1).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out=""; perf_s=0; args=(); speed=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2;;
    --perf) perf_s="$2"; shift 2;;
    --nofilter) export MOCART_BUS_NOFILTER=1; shift;;
    --speed) speed="$2"; shift 2;;
    -h|--help) sed -n '2,11p' "$0"; exit 0;;
    *) args+=("$1"); shift;;
  esac
done
[[ -n "$out" ]] || out=$(mktemp -d /tmp/mocart-livecpu.XXXXXX)
mkdir -p "$out"
echo "[live_cpu] $(uptime)"
MOCART_PROGRESS=0 "$ROOT/tools/mocart-session" --speed "$speed" "${args[@]}" --out "$out" > "$out/session.txt" 2>&1 &
session=$!
perf_pids=()
if [[ $perf_s != 0 ]]; then
  command -v perf > /dev/null || { echo "[live_cpu] perf not installed (apt-get install linux-perf)" >&2; exit 2; }
  sleep 20
  # The session's own children (by the PID of the launcher this script started): recorder, estimator, drivers.
  while read -r pid comm; do
    case "$comm" in
      mocart-record|mocart-estimato*|mocart-encoders|mocart-gyro|mocart-mocap)
        perf record -q -g -o "$out/perf_${comm}.data" -p "$pid" -- sleep "$perf_s" > /dev/null 2>&1 &
        perf_pids+=($!);;
    esac
  done < <(ps --ppid "$session" -o pid=,comm=)
fi
rc=0; wait "$session" || rc=$?
for p in "${perf_pids[@]}"; do wait "$p" || true; done
[[ $rc == 0 ]] || { echo "[live_cpu] the session failed (exit $rc): $out/session.txt" >&2; exit "$rc"; }
echo "[live_cpu] $(uptime)"
grep -E "^\[session\] (/|verdict)" "$out/session.txt" || true
printf '%-10s %10s %10s %10s %14s\n' process user_s sys_s wall_s "% of one core"
total=0
for p in encoders gyro mocap estimator recorder; do
  line=$(grep -ho "cpu: user .*" "$out/$p.out" | tail -1 || true)
  if [[ -z "$line" ]]; then printf '%-10s %s\n' "$p" "(no cpu line: see $out/$p.out)"; continue; fi
  read -r u s w pc < <(sed -E 's/cpu: user ([0-9.]+) s, sys ([0-9.]+) s, wall ([0-9.]+) s, ([0-9.]+) % of one core/\1 \2 \3 \4/' <<< "$line")
  printf '%-10s %10s %10s %10s %14s\n' "$p" "$u" "$s" "$w" "$pc"
  total=$(awk -v a="$total" -v b="$pc" 'BEGIN{print a + b}')
done
awk -v t="$total" 'BEGIN{printf "%-10s %10s %10s %10s %14.2f  (budget 10 %% of one core: %s)\n", "sum", "", "", "", t, t < 10 ? "met" : "NOT met"}'
for f in "$out"/perf_*.data; do
  [[ -f "$f" ]] || continue
  n=$(basename "$f" .data)
  perf report -i "$f" --no-children --sort dso,sym --stdio 2> /dev/null | grep -E '^ +[0-9.]+%' | head -15 > "$out/$n.txt" || true
  echo "[live_cpu] ${n#perf_}: top of perf in $out/$n.txt"; head -5 "$out/$n.txt"
done
echo "[live_cpu] logs in $out"
