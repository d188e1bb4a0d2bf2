#!/usr/bin/env bash
# The cart drill: a simulated straight 20 m session on a cart of two computers, with crashes and packet loss.
#   scripts/cart_drill.sh --out DIR [--kill "NAME@S ..."] [--loss PCT] [--skew NAME=US] [--speed X] [--seed N]
# Two network namespaces joined by a veth pair stand in for the computers (cart-a 10.77.0.1: the three drivers;
# cart-b 10.77.0.2: recorder and estimator); nothing leaves this machine. Each runs supervisord configured by
# `mocart-cart supervisord` from one cart file; `mocart-cart run` (in cart-b) brings the cart up and down.
#   --kill   processes to kill with SIGKILL, at S seconds after the session's 4th second: "NAME@S ...", and
#            "NAME@S:startup" to kill its successor too, in its start-up (scripts/cart_kill.py; default: none)
#   --loss   drop PCT % of the bus datagrams from cart-a to cart-b (tc netem, else nftables; default 0)
#   --skew   run process NAME with its host clock off by US microseconds (MOCART_CLOCK_SKEW_US, docs/processes.md)
# While the processes are killed nothing asks the supervisors anything (`mocart-cart run --quiet-s`, and the killer
# finds its PIDs in /proc): each restart is timed from its respawner's record of the exit to the new process's first
# message on the bus, as a listener in cart-b (lcm-logger, bus.lcmlog) received it (scripts/cart_restarts.py).
# Writes into DIR: cart.yaml, run.out (mocart-cart's output), kill.out (each kill), restarts.out (each restart timed),
# check.out (scripts/cart_check.py: every numbered channel's recorded / missing / back / duplicates against the
# scenario), credentials.out, status.out (`mocart-cart status --once` mid-session, after the kills), loginfo.txt,
# drill.md (a report section) and drill.txt (the figures, KEY VALUE).
# Exit: 0 the drill ran (its verdicts are in drill.txt), 1 it could not run, 77 not root (skipped).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${MOCART_BIN:-$ROOT/build/bin}"
PY="$ROOT/.venv/bin/python"
LCM_LOGGER="$(ls -d "$ROOT"/.venv/lib/python3*/site-packages | head -1)/bin/lcm-logger"
CART="$ROOT/tools/mocart-cart"
export PYTHONPATH="$ROOT/tools/cart:$ROOT/tools/pylib:$ROOT/build/lcmtypes/gen"
OUT=""; KILL=""; LOSS=0; SPEED=1; SEED=1; SKEW_NAME=""; SKEW_US=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) OUT="$(realpath -m "$2")"; shift 2;;
    --kill) KILL="$2"; shift 2;;
    --loss) LOSS="$2"; shift 2;;
    --skew) SKEW_NAME="${2%%=*}"; SKEW_US="${2#*=}"; shift 2;;
    --speed) SPEED="$2"; shift 2;;
    --seed) SEED="$2"; shift 2;;
    -h|--help) sed -n '2,15p' "$0"; exit 0;;
    *) echo "cart_drill: unknown option '$1'" >&2; exit 2;;
  esac
done
[[ -n "$OUT" ]] || { echo "cart_drill: --out DIR is required" >&2; exit 2; }
[[ $(id -u) == 0 ]] || { echo "[drill] skipped: needs root (named network namespaces, veth pairs)"; exit 77; }
command -v supervisord > /dev/null || { echo "[drill] supervisord not installed (scripts/setup.sh)" >&2; exit 1; }
rm -rf "$OUT"; mkdir -p "$OUT"; cd "$OUT"

NS_A="mocart-drill-$$-a"; NS_B="mocart-drill-$$-b"; SUP_PIDS=(); RUN_PID=""; SUPERVISORD_PIDS=""; LISTEN_PID=""
stop_listener() {
  [[ -n "$LISTEN_PID" ]] || return 0
  local p; for p in $(pgrep -P "$LISTEN_PID" || true) "$LISTEN_PID"; do kill -INT "$p" 2>/dev/null || true; done
  wait "$LISTEN_PID" 2>/dev/null || true; LISTEN_PID=""
}
cleanup() {
  [[ -n "$RUN_PID" ]] && kill -INT "$RUN_PID" 2>/dev/null && wait "$RUN_PID" 2>/dev/null
  stop_listener
  # `ip netns exec` runs supervisord as its child: stop supervisord itself, by the PID in its pidfile (it stops its
  # own children), then the `ip` processes we started.
  local pids=($SUPERVISORD_PIDS) f
  for f in "$OUT"/logs/cart-*/supervisord.pid; do [[ -f "$f" ]] && pids+=("$(cat "$f")"); done
  for p in "${SUP_PIDS[@]}"; do pids+=($(pgrep -P "$p" || true) "$p"); done   # before a pidfile exists
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do for _ in $(seq 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done; done
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  ip netns del "$NS_A" 2>/dev/null || true
  ip netns del "$NS_B" 2>/dev/null || true
}
trap cleanup EXIT
in_a() { ip netns exec "$NS_A" "$@"; }
in_b() { ip netns exec "$NS_B" "$@"; }

# Two computers: a veth pair, multicast routed over it, nothing else.
ip netns add "$NS_A"; ip netns add "$NS_B"
ip link add va netns "$NS_A" type veth peer name vb netns "$NS_B"
for spec in "$NS_A:va:10.77.0.1" "$NS_B:vb:10.77.0.2"; do
  IFS=: read -r ns dev addr <<< "$spec"
  ip -n "$ns" link set lo up
  ip -n "$ns" addr add "$addr/24" dev "$dev"
  ip -n "$ns" link set "$dev" up multicast on
  ip -n "$ns" route add 224.0.0.0/4 dev "$dev"
  ip netns exec "$ns" sysctl -qw net.core.rmem_max=33554432 2>/dev/null || true
done
loss_how="none"
if [[ $LOSS != 0 ]]; then
  if in_a tc qdisc add dev va root netem loss "${LOSS}%" 2>/dev/null; then
    loss_how="tc netem loss ${LOSS}% on cart-a's side of the link"
  elif command -v nft > /dev/null && in_b nft add table inet mocart_loss 2>/dev/null; then
    in_b nft add chain inet mocart_loss input '{ type filter hook input priority 0; }'
    in_b nft add rule inet mocart_loss input iifname vb ip saddr 10.77.0.1 udp dport 7667 numgen random mod 100 '<' "$LOSS" drop
    loss_how="nftables dropping ${LOSS}% of the bus datagrams from cart-a arriving on cart-b (this kernel has no sch_netem)"
  else
    echo "loss unavailable" > drill.txt
    echo "[drill] skipped: neither tc netem nor nftables can drop packets in a namespace on this kernel"
    exit 77
  fi
fi

SIM="--sim, straight_20m, --seed, $SEED, --speed, $SPEED, --session, bus"
env_of() { [[ "$1" == "$SKEW_NAME" ]] && echo ", env: {MOCART_CLOCK_SKEW_US: $SKEW_US}"; true; }
cat > cart.yaml <<YAML
cart:
  name: drill-cart
  lcm_url: udpm://239.255.76.67:7667?ttl=1&recv_buf_size=4194304
  state_dir: $OUT/state
  log_dir: $OUT/logs
  recordings: $OUT/sessions
  supervisor: {port: 9001, username: mocart, password: drill-password}
hosts:
  - name: cart-a
    address: 10.77.0.1
    processes:
      - {name: encoders, program: mocart-encoders, args: [$SIM], finite: true$(env_of encoders)}
      - {name: gyro, program: mocart-gyro, args: [$SIM], finite: true$(env_of gyro)}
      - {name: mocap, program: mocart-mocap, args: [$SIM], finite: true$(env_of mocap)}
  - name: cart-b
    address: 10.77.0.2
    processes:
      - {name: recorder, program: mocart-record, restart: always$(env_of recorder)}
      - {name: estimator, program: mocart-estimator, args: [--speed, $SPEED], restart: always$(env_of estimator)}
YAML
# At nice -5, as the systemd unit of docs/processes.md runs them: a restart is the program's start-up (10-15 ms of
# CPU), stretched by whatever else on the computer wants the CPU at the same priority (here: other tests).
in_a nice -n -5 "$CART" supervisord cart.yaml --host cart-a > supervisord-a.out 2>&1 & SUP_PIDS+=($!)
in_b nice -n -5 "$CART" supervisord cart.yaml --host cart-b > supervisord-b.out 2>&1 & SUP_PIDS+=($!)
up=0
for _ in $(seq 100); do
  in_b "$PY" -c 'import sys, cartfile, mocart_cart
mocart_cart.connect_all(cartfile.load("cart.yaml", mocart_cart.ROOT))' 2> /dev/null && { up=1; break; }
  sleep 0.1
done
[[ $up == 1 ]] || { cat supervisord-*.out >&2; echo "[drill] the supervisors did not come up" >&2; exit 1; }
SUPERVISORD_PIDS="$(cat logs/cart-a/supervisord.pid logs/cart-b/supervisord.pid | paste -sd ' ')"  # gone at their exit

# The control interface: refused without the credentials or with wrong ones, and only on the host's address.
in_b "$PY" - > credentials.out 2>&1 <<'PY' && refused=1 || refused=0
import socket, sys, xmlrpc.client
for url in ("http://10.77.0.2:9001/RPC2", "http://mocart:wrong-password@10.77.0.2:9001/RPC2"):
    try:
        xmlrpc.client.ServerProxy(url).supervisor.getState()
        sys.exit(f"{url}: answered without the right credentials")
    except xmlrpc.client.ProtocolError as e:
        assert e.errcode == 401, e.errcode
        print(f"{url.split('@')[0]}...: HTTP {e.errcode}")
s = socket.socket()
assert s.connect_ex(("127.0.0.1", 9001)) != 0, "listening on 127.0.0.1 too"
print("127.0.0.1:9001: connection refused (it listens on 10.77.0.2 only)")
PY

skew_note=""; [[ -n "$SKEW_NAME" ]] && skew_note="; the clock of $SKEW_NAME off by $SKEW_US us"
echo "[drill] cart of 2 computers up; session: straight_20m seed $SEED at speed $SPEED${KILL:+; kills: $KILL}; loss: $loss_how$skew_note"
# The listener that times the restarts: every message on the bus as cart-b's kernel received it.
in_b "$LCM_LOGGER" -q -f --lcm-url="udpm://239.255.76.67:7667?ttl=1&recv_buf_size=4194304" bus.lcmlog \
  > listener.out 2>&1 & LISTEN_PID=$!
# The kills start 7 s after `run` (3 s to the session's start, then 4 s into it); the supervisors are not asked
# anything from the bring-up's end until 2 s after the last kill.
last_kill=$(tr ' ' '\n' <<< "$KILL" | sed -nE 's/^[a-z_]+@([0-9.]+).*/\1/p' | sort -g | tail -1)
quiet=$(awk -v l="${last_kill:-0}" 'BEGIN{printf "%.1f", 7 + l + 2}')
t0=$(date +%s.%N)
in_b "$CART" run cart.yaml --interval 5 --quiet-s "$quiet" > run.out 2>&1 & RUN_PID=$!
: > kill.out
sleep 7   # 3 s to the session's start, then 4 s into it
steal() { awk '/^cpu / {print $9}' /proc/stat; }   # the time the host took this virtual machine's CPUs, ticks
steal0=$(steal)
if [[ -n "$KILL" ]]; then
  # shellcheck disable=SC2086
  in_b "$PY" "$ROOT/scripts/cart_kill.py" cart.yaml $KILL > kill.out 2>&1 || true
  sleep 2   # the last restart's first messages are on the bus (after this, asking the supervisors times nothing)
fi
steal_ms=$(( ($(steal) - steal0) * 1000 / $(getconf CLK_TCK) ))
stop_listener
if [[ -n "$KILL" ]]; then "$PY" "$ROOT/scripts/cart_restarts.py" cart.yaml bus.lcmlog > restarts.out; fi
in_b "$CART" status cart.yaml --once > status.out 2>&1 || true   # the live status table, as an operator sees it
run_rc=0; wait "$RUN_PID" || run_rc=$?; RUN_PID=""
wall=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b - a}')

"$BIN/mocart-simlog" --sim straight_20m --seed "$SEED" -o scenario.lcmlog > /dev/null 2>&1
"$BIN/mocart-loginfo" scenario.lcmlog | awk '$1 ~ /^(ENCODERS|GYRO|MOCAP|MOCAP_POINTS|GROUND_TRUTH)$/ {print $1, $2}' > expected.txt
rm -f scenario.lcmlog
session=$(ls -d sessions/*/ | head -1)
"$PY" "$ROOT/scripts/cart_check.py" expected.txt "$session" > check.out
loginfo_rc=0; "$BIN/mocart-loginfo" "$session"session*.lcmlog > loginfo.txt 2>&1 || loginfo_rc=$?

# The figures, KEY VALUE.
{
  echo "run_rc $run_rc"
  echo "wall_s $wall"
  echo "credentials_refused $refused"
  echo "supervisord_pids $SUPERVISORD_PIDS"
  echo "loss $loss_how"
  echo "skew ${SKEW_NAME:-none} $SKEW_US"
  echo "status_clock_warnings $(grep -c '^WARNING: .*clock offset' status.out || true)"
  echo "files $(awk '/^files/ {print $2}' check.out)"
  echo "up_order $(grep -o "cart-[ab]/[a-z]* running" run.out | awk '{print $1}' | paste -sd ' ')"
  echo "down_order $(grep -o "stopped cart-[ab]/[a-z]*" run.out | awk '{print $2}' | paste -sd ' ')"
  echo "status_rows_running $(grep -cE '^cart-[ab] +[a-z]+ +RUNNING' status.out || true)"
  echo "status_restarts $(awk '$1 ~ /^cart-/ {printf "%s=%s ", $2, $6}' status.out)"
  echo "kills $(grep -c '^killed' kill.out || true)"
  echo "startup_kills $(grep -c '^killed .*(start-up' kill.out || true)"
  echo "kill_failures $(grep -c '^FAIL' kill.out || true)"
  if [[ -s restarts.out ]]; then
    awk '$1 == "process" && ($4 > 0 || $6 > 0) {print "restart", $2, $4, $8, $10, $6}' restarts.out  # name timed max median silent
    awk '$1 == "restarts_total" {print "restarts_timed", $2; print "restarts_silent", $4; print "restart_max_ms", $6}' restarts.out
    echo "restarts_untimed $(grep -c 'no message from pid' restarts.out || true)"
    echo "cpu_steal_ms_during_kills $steal_ms"
  fi
  awk '$2 == "recorded" {print "channel", $1, $3, $5, $7, $9, $11}' check.out
  awk '/^final_odom_distance_m/ {print "final_odom_distance_m", $2}' check.out
  echo "loginfo_rc $loginfo_rc"
} > drill.txt

# The report section.
{
  echo "## A cart of two computers: crashes and packet loss (\`scripts/cart_drill.sh\`)"
  echo
  echo "Two network namespaces joined by a veth pair: cart-a (10.77.0.1) runs the three drivers, cart-b (10.77.0.2)"
  echo "the recorder and the estimator, each under its own supervisord configured from one cart file"
  echo "([cart.yaml](cart/cart.yaml)) and driven by \`mocart-cart run\` (docs/cart.md). A straight 20 m session,"
  echo "seed $SEED, at speed $SPEED; packet loss: $loss_how; $wall s."
  echo
  if [[ -s kill.out ]]; then
    echo "Killed with SIGKILL, by PID, from outside, nothing asking the supervisors anything meanwhile; each restart"
    echo "timed from its respawner's record of the exit to the new process's first message on the bus:"
    echo
    echo "| process | killed (s after the session's 4th second) | restarts timed | max ms | median ms |"
    echo "|---|---|---|---|---|"
    while read -r _ name n mx md _; do
      at=$(awk -v n="$name" '$1 == "killed" && $2 == n {printf "%s%s%s", sep, $6, ($8 == "(start-up:" ? " (start-up)" : ""); sep=", "}' kill.out)
      echo "| $name | $at | $n | $mx | $md |"
    done < <(grep '^restart ' drill.txt)
    echo
  fi
  echo "\`mocart-cart status --once\` mid-session:"
  echo
  echo '```'
  cat status.out
  echo '```'
  echo
  echo "The recording (every file of the session folder; the recorder continued in a new file after each of its"
  echo "restarts) against what the scenario publishes:"
  echo
  echo "| channel | recorded | missing (by seq) | seq back | duplicates | published |"
  echo "|---|---|---|---|---|---|"
  awk '$2 == "recorded" {printf "| %s | %s | %s | %s | %s | %s |\n", $1, $3, $5, $7, $9, $11}' check.out
  echo
  echo "Final distance of CART_POSE_ODOM: $(awk '/^final_odom_distance_m/ {print $2}' check.out) m (true: 20 m)."
  resumed=$(grep -h "resumed the session" logs/cart-b/estimator.log | sed 's/^\[[^]]*\] \[[^]]*\] \[[^]]*\] //' || true)
  [[ -n "$resumed" ]] && echo "The estimator after its restart: \"$resumed\"."
  echo
  echo "\`mocart-loginfo\` on the session's files (exit $loginfo_rc):"
  echo
  echo '```'
  grep -E '^(RESTART|SILENCE|CRASH|CLOCK WARNING|lost between|seq gaps|verdict)' loginfo.txt || true
  echo '```'
  echo
  echo "Bring-up: $(sed -n 's/^up_order //p' drill.txt); tear-down: $(sed -n 's/^down_order //p' drill.txt)."
  echo "The control port without the credentials: $( [[ $refused == 1 ]] && echo "refused (HTTP 401), and it listens on 10.77.0.2 only" || echo "NOT refused")."
} > drill.md
echo "[drill] done in $wall s:$(awk '/^restart_max_ms [0-9]/ {print " longest restart " $2 " ms;"}' drill.txt) final distance $(awk '/^final_odom_distance_m/ {print $2}' drill.txt) m; $OUT/drill.md"
