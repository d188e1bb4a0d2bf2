#!/usr/bin/env bash
# Given a cart of one computer (supervisord from `mocart-cart supervisord`, in the test's own network namespace) whose
# driver cannot start (a bad option: exit 2 at once, every time), when `mocart-cart up` brings it up, then the
# driver's respawner starts it exactly crash_loop_exits times (3 here) and holds it back within a second, with a record
# of every exit and of the hold-back in its log; supervisord starts the respawner once and does not start it again
# (its exit 125 is expected); `up` fails naming the process "held back: crash loop (3 exits in 10 s)"; the status
# table shows it so and warns; it is still held back 2 s later (not restarted forever); the recorder beside it runs
# on; a respawner killed itself takes its process with it (no orphan beside the next one) and supervisord starts a
# new one; and `mocart-cart down` stops the recorder cleanly through its respawner (SIGINT passed on, exit 0).
NETNS=1
source "$(dirname "$0")/lib.sh"
command -v supervisord > /dev/null || fail "supervisord not installed (scripts/setup.sh)"
EXITS=3; MAX_HOLD_S=1.0
CART="$ROOT/tools/mocart-cart"
export PYTHONPATH="$ROOT/tools/cart:$ROOT/tools/pylib:$ROOT/build/lcmtypes/gen"
cat > cart.yaml <<YAML
cart:
  name: holdback-cart
  lcm_url: udpm://239.255.76.67:7667?ttl=0
  bin_dir: $BIN
  state_dir: $WORK/state
  log_dir: $WORK/logs
  recordings: $WORK/sessions
  supervisor: {port: 9001, username: mocart, password: holdback-pass}
hosts:
  - name: cart
    address: 127.0.0.1
    processes:
      - {name: recorder, program: mocart-record, restart: always}
      - {name: broken, program: mocart-gyro, args: [--sim, straight_20m, --no-such-option], crash_loop_exits: $EXITS}
YAML
"$CART" supervisord cart.yaml --host cart > supervisord.out 2>&1 & SUP=$!; started $SUP
# supervisord stops what it runs on SIGTERM (lib.sh's SIGKILL at the end would leave the recorder's respawner behind).
stop_supervisord() { kill -TERM "$SUP" 2>/dev/null && for _ in $(seq 100); do kill -0 "$SUP" 2>/dev/null || break; sleep 0.1; done; true; }
trap 'rc=$?; stop_supervisord; (exit $rc); on_exit' EXIT
for _ in $(seq 100); do
  "$ROOT/.venv/bin/python" -c 'import cartfile, mocart_cart
mocart_cart.connect_all(cartfile.load("cart.yaml", mocart_cart.ROOT))' 2> /dev/null && break
  sleep 0.1
done
L="$WORK/logs/cart"
rc=0; "$CART" up cart.yaml --start-in 1 > up.out 2>&1 || rc=$?
cat up.out
(( rc == 1 )) || fail "mocart-cart up exited $rc with a process that cannot start (expected 1)"
grep -q "cart/broken did not start: held back: crash loop ($EXITS exits in 10 s)" up.out ||
  fail "mocart-cart up did not name the held-back process"
pass "mocart-cart up fails naming it: $(grep -o 'cart/broken did not start: [^;]*' up.out)"

spawns=$(grep -c '^respawn: spawn ' "$L/broken.log" || true)
exits=$(grep -c '^respawn: exit .* code=2 ' "$L/broken.log" || true)
(( spawns == EXITS && exits == EXITS )) || { cat "$L/broken.log"; fail "$spawns spawns and $exits exits with code 2 (expected $EXITS each)"; }
hold=$(grep '^respawn: held-back ' "$L/broken.log") || { cat "$L/broken.log"; fail "no hold-back record"; }
first=$(awk '/^respawn: spawn / {sub(/utime=/, "", $4); print $4; exit}' "$L/broken.log")
held=$(awk '/^respawn: held-back / {sub(/utime=/, "", $4); print $4}' "$L/broken.log")
awk -v a="$first" -v b="$held" -v m=$MAX_HOLD_S 'BEGIN{exit !((b - a) / 1e6 <= m)}' ||
  fail "held back $(( (held - first) / 1000 )) ms after the first start (> $MAX_HOLD_S s)"
pass "started $spawns times, each exit recorded (exit 2), held back $(( (held - first) / 1000 )) ms after the first start: ${hold#*-- }"
grep -q "exited: broken (exit status 125; expected)" "$L/supervisord.log" ||
  { grep broken "$L/supervisord.log"; fail "supervisord did not see the respawner's exit 125 as expected"; }

sleep 2   # not restarted forever: still held back, no new start
"$CART" status cart.yaml --once > status.out 2>&1 || true
cat status.out
grep -qE "^cart +broken +held back: crash loop \($EXITS exits in 10 s\)" status.out || fail "the status table does not show broken held back"
grep -q "^WARNING: cart/broken: held back: crash loop" status.out || fail "the status table does not warn about broken"
grep -qE "^cart +recorder +RUNNING " status.out || fail "the recorder does not run on beside it"
(( $(grep -c '^respawn: spawn ' "$L/broken.log") == EXITS )) || fail "broken was started again after its hold-back"
(( $(grep -c "spawned: 'broken'" "$L/supervisord.log") == 1 )) || { grep broken "$L/supervisord.log"; fail "supervisord started broken's respawner more than once"; }
pass "2 s later still held back ($EXITS starts, its respawner started once by supervisord); the table shows it and warns"

# The recorder's respawner killed: the recorder dies with it (PR_SET_PDEATHSIG), supervisord starts a new respawner.
rec=$(awk '$1 == "cart" && $2 == "recorder" {print $4}' status.out)
resp=$(awk '{print $4}' "/proc/$rec/stat")
[[ "$(readlink "/proc/$resp/exe")" == */mocart-respawn ]] || fail "the recorder's parent (pid $resp) is not its respawner"
alive() { [[ -r "/proc/$1/stat" && "$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null)" != Z ]]; }  # a zombie is dead
kill -KILL "$resp"
for _ in $(seq 50); do alive "$rec" || break; sleep 0.01; done
! alive "$rec" || fail "the recorder (pid $rec) outlived its respawner"
for _ in $(seq 50); do (( $(grep -c "spawned: 'recorder'" "$L/supervisord.log") == 2 )) && break; sleep 0.1; done
(( $(grep -c "spawned: 'recorder'" "$L/supervisord.log") == 2 )) || fail "supervisord did not start the recorder's respawner again"
for _ in $(seq 50); do (( $(grep -c '^respawn: spawn ' "$L/recorder.log") == 2 )) && break; sleep 0.1; done
pass "the recorder (pid $rec) died with its respawner (pid $resp, killed); supervisord started a new respawner and recorder"

"$CART" down cart.yaml > down.out 2>&1 || { cat down.out; fail "mocart-cart down failed"; }
grep -q '^respawn: stop .* signal=2 name=SIGINT ' "$L/recorder.log" || fail "the recorder's respawner did not pass SIGINT on"
grep -qE '^respawn: exit .* code=0 ' "$L/recorder.log" || { tail -5 "$L/recorder.log"; fail "the recorder did not stop cleanly (exit 0)"; }
(( $(grep -c '^respawn: spawn ' "$L/recorder.log") == 2 )) || fail "the recorder was started $(grep -c '^respawn: spawn ' "$L/recorder.log") times (expected 2: once, once after its respawner was killed)"
pass "mocart-cart down: the recorder stopped cleanly through its respawner ($(grep -o 'stopped cart/recorder ([^)]*)' down.out))"
