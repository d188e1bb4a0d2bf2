# Shared helpers for the integration tests (sourced). Each test runs in its own temporary folder and, when it
# uses the bus, inside a private network namespace (tools/mocart-netns): no traffic leaves loopback.
# A test that uses the bus sets NETNS=1 before sourcing: it is then re-run inside its own namespace.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
if [[ "${NETNS:-0}" == 1 && "${MOCART_IN_NETNS:-}" != 1 ]]; then
  exec "$ROOT/tools/mocart-netns" bash "$(realpath "$0")" "$@"
fi
BIN="${MOCART_BIN:-$ROOT/build/bin}"
SITE="$(ls -d "$ROOT"/.venv/lib/python3*/site-packages | head -1)"
LCM_LOGGER="$SITE/bin/lcm-logger"
RECORD="$ROOT/logger/mocart-record"   # the recorder (docs/processes.md)
LCM_LOGPLAYER="$SITE/bin/lcm-logplayer"
WORK="$(mktemp -d /tmp/mocart-it.XXXXXX)"
SKIP_CODE=77   # a test that cannot run here (skip, below); also scripts/cart_drill.sh's "not root" exit
# Processes a test started (register with `started PID`) are killed, by PID, if the test ends early.
STARTED=()
started() { STARTED+=("$@"); }
# MOCART_KEEP_WORK=1 keeps the folder of a failed test (its path is printed) for a look at every process's output;
# MOCART_KEEP_WORK=2 keeps it whatever the outcome (a passing run's screenshots, say).
on_exit() {
  local rc=$? keep=${MOCART_KEEP_WORK:-0}
  for p in "${STARTED[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  if [[ $keep == 2 || ( $keep == 1 && $rc != 0 && $rc != "$SKIP_CODE" ) ]]; then echo "kept: $WORK" >&2; else rm -rf "$WORK"; fi
}
trap on_exit EXIT
cd "$WORK"

fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }
# A test that cannot run here (not root, data or a library absent) says why and exits SKIP_CODE, which ctest shows as
# Skipped (SKIP_RETURN_CODE 77 in CMakeLists.txt), never as Passed; a test whose checks are only partly runnable is
# split into ctest tests that each run whole or skip whole (docs/contributing.md, "Tests that cannot run").
skip() { echo "SKIP: $*"; exit "$SKIP_CODE"; }
if [[ "${NETNS:-0}" == 1 ]]; then
  ip route | grep -q '^224.0.0.0/4 dev lo' || fail "no multicast route on lo in the namespace"
  [[ $(ip -o link | wc -l) == 1 ]] || fail "the namespace has interfaces other than lo"
fi
# The real data from outside the project (../shared/data, read in place: its MANIFEST.md says which files may not be
# copied): $MOCART_SHARED_DATA when set (then it must hold MANIFEST.md: a wrong path fails, it is not skipped), else
# ../shared/data beside the clone. Empty if neither: the tests that need it skip (need_shared_data).
SHARED_DATA=""
if [[ -n "${MOCART_SHARED_DATA:-}" ]]; then
  [[ -f "$MOCART_SHARED_DATA/MANIFEST.md" ]] || fail "MOCART_SHARED_DATA=$MOCART_SHARED_DATA has no MANIFEST.md"
  SHARED_DATA="$(cd "$MOCART_SHARED_DATA" && pwd)"
elif [[ -f "$ROOT/../shared/data/MANIFEST.md" ]]; then
  SHARED_DATA="$(cd "$ROOT/../shared/data" && pwd)"
fi
need_shared_data() {  # skip the test unless the shared data folder is here
  [[ -n "$SHARED_DATA" ]] || skip "no shared data folder (\$MOCART_SHARED_DATA, or ../shared/data beside the clone): reference-only data"
}
# Count of events on a channel in a log (from mocart-loginfo).
# (loginfo's exit code is its verdict on the log, not this count's: it is ignored here.)
count() { { "$BIN/mocart-loginfo" "$1" || true; } | awk -v c="$2" '$1 == c { print $2 }'; }
# The three simulated drivers (encoders, gyro, mocap) of SCENARIO at SPEED, seed 1, starting on the second 2 s from
# now (the instant in $start, us): their pids in the associative array `pid` (pid[encoders], ...), each registered
# with `started`; their output in encoders.out, gyro.out, mocap.out.
start_sim_drivers() {
  local scenario="$1" speed="$2" d
  start=$(( ($(date +%s) + 2) * 1000000 ))
  declare -gA pid=()
  for d in encoders gyro mocap; do
    "$BIN/mocart-$d" --sim "$scenario" --seed 1 --speed "$speed" --start-utime "$start" > "$d.out" 2>&1 &
    pid[$d]=$!; started $!
  done
}
# mocart-mocap replaying the C3D file FILE live at 4x (source: c3d) into the recorder's log LOG (driver -> bus ->
# recorder); the driver's output in mocap.out. Fails the test if the driver does.
replay_c3d() {
  local file="$1" log="$2" logger
  printf "drivers:\n  mocap:\n    source: c3d\n    file: %s\n    file_speed: 4\n" "$file" > c3d.yaml
  "$RECORD" "$log" & logger=$!; started "$logger"; sleep 0.5
  "$BIN/mocart-mocap" --config c3d.yaml > mocap.out 2>&1 || { cat mocap.out; fail "mocart-mocap --source c3d on $file"; }
  sleep 0.3; kill -INT "$logger"; wait "$logger" || true
}
