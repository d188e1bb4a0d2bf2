#!/usr/bin/env bash
# Recorder loss benchmark: stock lcm-logger and mocart-record side by side, recording the same paced streams
# (2k, 10k, 20k, 50k, 100k msg/s of 40 B-4 kB messages with sequence numbers) on a private bus, while one
# process keeps a core busy and another writes large files with fsync to the same disk. Counts each recorder's
# lost messages from its log and prints a table.
#   bench/recorder_loss.sh [--seconds S] [--rates "2000 10000 ..."] [--out DIR] [--logger-rt]
#   --logger-rt: run lcm-logger at real-time priority (chrt -r 20), as the old logger/mocart-record did.
#   --publisher-rt: run the publisher at chrt -r 10 (below the recorder's 20), so that it reaches the high rates
#   on two cores whose time the real-time recorder threads, the busy loop and lcm-logger share.
#   RECORD_ARGS="--recv-buf-mb 64": extra mocart-record options.
# Run by hand (not a test); figures in bench/README.md. Needs root (network namespace).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ "${MOCART_IN_NETNS:-}" != 1 ]]; then exec "$ROOT/tools/mocart-netns" bash "$(realpath "$0")" "$@"; fi
BIN="${MOCART_BIN:-$ROOT/build/bin}"
SITE="$(ls -d "$ROOT"/.venv/lib/python3*/site-packages | head -1)"
LCM_LOGGER="$SITE/bin/lcm-logger"
PY="$ROOT/.venv/bin/python"
SECONDS_=8; RATES="2000 10000 20000 50000 100000"; OUT=""; LOGGER_RT=0; PUB_RT=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) SECONDS_="$2"; shift 2;;
    --rates) RATES="$2"; shift 2;;
    --out) OUT="$2"; shift 2;;
    --logger-rt) LOGGER_RT=1; shift;;
    --publisher-rt) PUB_RT=1; shift;;
    *) echo "recorder_loss: unknown option $1" >&2; exit 2;;
  esac
done
[[ -n "$OUT" ]] || OUT="$(mktemp -d /tmp/mocart-recbench.XXXXXX)"   # /tmp is on the machine's disk here
mkdir -p "$OUT"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -f "$OUT/fsync-load.bin"; }
trap cleanup EXIT

source "$ROOT/bench/load.sh"
start_load "$OUT"
echo "load: busy loop pid $busy, fsync writer pid $fsyncer; logs in $OUT; $(nproc) cores; $SECONDS_ s per rate"
echo "URL: $LCM_DEFAULT_URL; net.core.rmem_max = $(cat /proc/sys/net/core/rmem_max)"
logger_cmd=("$LCM_LOGGER" --quiet --force)
[[ $LOGGER_RT == 1 ]] && logger_cmd=(chrt -r 20 "${logger_cmd[@]}")
pub_cmd=("$BIN/mocart-bench-publisher")
[[ $PUB_RT == 1 ]] && pub_cmd=(chrt -r 10 "${pub_cmd[@]}")
echo "lcm-logger: ${logger_cmd[*]}; publisher: ${pub_cmd[*]}; mocart-record options: ${RECORD_ARGS:-(defaults)}"
field() { awk -v k="$2" '{ for (i = 1; i < NF; ++i) if ($i == k) print $(i + 1) }' "$1"; }
rows=()
for rate in $RATES; do
  ch="BENCH_$rate"
  "${logger_cmd[@]}" "$OUT/lcm-logger-$rate.lcmlog" & lg=$!; pids+=("$lg")
  "$BIN/mocart-record" "$OUT/mocart-record-$rate.lcmlog" --force ${RECORD_ARGS:-} 2> "$OUT/mocart-record-$rate.err" & mr=$!; pids+=("$mr")
  sleep 1
  "${pub_cmd[@]}" --rate "$rate" --seconds "$SECONDS_" --channel "$ch" > "$OUT/pub-$rate.out"
  sleep 2   # let both drain
  kill -INT "$lg" "$mr"; wait "$lg" || true; wait "$mr" || true
  n=$(awk '{print $3}' "$OUT/pub-$rate.out"); achieved=$(sed -E 's/.*\(([0-9]+) msg\/s.*/\1/' "$OUT/pub-$rate.out")
  mbps=$(sed -E 's/.*, ([0-9.]+) MB\/s.*/\1/' "$OUT/pub-$rate.out")
  "$BIN/mocart-bench-publisher" --count --channel "$ch" --expect "$n" "$OUT/lcm-logger-$rate.lcmlog" > "$OUT/c1"
  "$BIN/mocart-bench-publisher" --count --channel "$ch" --expect "$n" "$OUT/mocart-record-$rate.lcmlog" > "$OUT/c2"
  l1=$(field "$OUT/c1" lost); l2=$(field "$OUT/c2" lost)
  summary=$(grep -E "stopped" "$OUT/mocart-record-$rate.err" | tail -1)
  maxq=$(sed -nE 's/.*max queued ([0-9.]+ MiB).*/\1/p' <<< "$summary")
  kd=$(sed -nE 's/.*kernel drops ([0-9-]+).*/\1/p' <<< "$summary")
  cap=$(sed -nE 's/.*cap drops ([0-9-]+).*/\1/p' <<< "$summary")
  row=$(awk -v r="$rate" -v a="$achieved" -v mb="$mbps" -v n="$n" -v l1="$l1" -v l2="$l2" -v q="$maxq" -v kd="$kd" -v cap="$cap" \
    'BEGIN { printf "%8d %9d %6.1f %9d %9d (%6.3f %%) %9d (%6.3f %%) %10s %7s %7s", r, a, mb, n, l1, 100*l1/n, l2, 100*l2/n, q, kd, cap }')
  rows+=("$row"); echo "$row"
done
echo
printf "%8s %9s %6s %9s %21s %21s %10s %7s %7s\n" "rate" "achieved" "MB/s" "published" "lcm-logger lost" "mocart-record lost" "max queue" "kernel" "cap"
printf "%s\n" "${rows[@]}"
