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
# Processes a test started (register with `started PID`) are killed, by PID, if the test ends early.
STARTED=()
started() { STARTED+=("$@"); }
# MOCART_KEEP_WORK=1 keeps the folder of a failed test (its path is printed) for a look at every process's output.
on_exit() {
  local rc=$?
  for p in "${STARTED[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  if [[ $rc != 0 && "${MOCART_KEEP_WORK:-0}" == 1 ]]; then echo "kept: $WORK" >&2; else rm -rf "$WORK"; fi
}
trap on_exit EXIT
cd "$WORK"

fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }
if [[ "${NETNS:-0}" == 1 ]]; then
  ip route | grep -q '^224.0.0.0/4 dev lo' || fail "no multicast route on lo in the namespace"
  [[ $(ip -o link | wc -l) == 1 ]] || fail "the namespace has interfaces other than lo"
fi
# Count of events on a channel in a log (from mocart-loginfo).
# The real data from outside the project (../shared/data, read in place: its MANIFEST.md says which files may not be
# copied): next to the clone, else the team's shared folder. Empty if neither exists.
SHARED_DATA=""
for d in "$ROOT/../shared/data" /work/shared/data; do [[ -f "$d/MANIFEST.md" ]] && { SHARED_DATA="$(cd "$d" && pwd)"; break; }; done
# (loginfo's exit code is its verdict on the log, not this count's: it is ignored here.)
count() { { "$BIN/mocart-loginfo" "$1" || true; } | awk -v c="$2" '$1 == c { print $2 }'; }
