#!/usr/bin/env bash
# Given a live simulated session (recorder, estimator, the three drivers as separate processes on a private bus),
# when mocart-top runs in a pseudo-terminal (tmux) and mocart-top --once runs beside it,
# then the screen shows every input and pose channel at the simulated rate, a row per process from its STATUS, the
# recorder and a pose line; --once prints the same rows without escape codes and exits 0; and after one driver is
# killed (by its PID), --once exits 1 naming its channel stale and its process silent, and the screen shows both red.
NETNS=1
source "$(dirname "$0")/lib.sh"
command -v tmux > /dev/null || fail "tmux is missing (scripts/setup.sh installs it)"
SPEED=2                      # simulated seconds per wall-clock second
SCENARIO=straight_40m        # ~40 s simulated = ~20 s at SPEED: still running when the test ends (its processes are
                             # stopped then); on a loaded machine the drivers may fall behind for a moment, so the
                             # screen is polled and --once retried (at most 3 times) until the rates are back
RATE=$(( 100 * SPEED ))      # each input at sim.*.rate_hz (100 Hz) times the speed, msg/s
TOL_PCT=25                   # measured rates within 25 % of it (a loaded 2-core machine; the tool's 10 s column)
TOP="$ROOT/tools/mocart-top"
export TERM=xterm-256color   # tmux's panes; ctest may run without a terminal

"$RECORD" "$WORK/session.lcmlog" --force > recorder.out 2>&1 & started $!
"$BIN/mocart-estimator" --speed "$SPEED" > estimator.out 2>&1 & started $!
# A private tmux server (its own socket): the pane's program runs here, in this namespace.
TMUX_SOCK="$WORK/tmux.sock"
tm() { tmux -S "$TMUX_SOCK" "$@"; }
tm new-session -d -s top -x 200 -y 60 "'$TOP' --interval 1 2> '$WORK/top.err'"
started "$(tm display-message -p -t top '#{pid}')"   # the server, killed by PID at the end
sleep 0.5
start_sim_drivers "$SCENARIO" "$SPEED"
# Until the drivers have run 4 s (the inputs flowing, STATUS from each process, RECORDER_STATUS).
while (( $(date +%s%N) / 1000 < start + 4000000 )); do sleep 0.2; done

rate_ok() {  # FILE CHANNEL: its 10 s rate within TOL_PCT of RATE, and the expected column RATE
  awk -v c="$2" -v r="$RATE" -v t="$TOL_PCT" '$1 == c { found = 1; if ($5 != r || $4 < r * (1 - t / 100) || $4 > r * (1 + t / 100)) bad = $0 }
       END { if (!found) { print c ": no row"; exit 1 } if (bad) { print "rate: " bad; exit 1 } }' "$1"
}
why=""
check_rows() {  # FILE: every channel, process and pose row of a healthy session; else false, and why says what
  local f=$1 ch p
  for ch in ENCODERS GYRO MOCAP_POINTS CART_POSE_FOOT CART_POSE_FOOT_RAW CART_POSE_ODOM CART_POSE_GYRO CART_POSE_FUSED \
            MARKERS_WORLD_POINTS; do
    why=$(rate_ok "$f" "$ch") || { why="$ch not at $RATE msg/s (+-$TOL_PCT %): $why"; return 1; }
  done
  for ch in MOCAP_LAYOUT MARKERS_WORLD_LAYOUT; do  # once a second of frame time: SPEED msg/s, a floor
    grep -qE "^$ch +ok " "$f" || { why="$ch not ok: $(grep -E "^$ch " "$f")"; return 1; }
  done
  for p in encoders gyro mocap estimator record; do
    grep -qE "^$p +[^ ]+ +running " "$f" || { why="no running row for process $p"; return 1; }
  done
  grep -qE '^fused +-?[0-9.]+ +-?[0-9.]+ +-?[0-9.]+ +-?[0-9.]+ +-?[0-9.]+ ' "$f" || { why="no fused pose line"; return 1; }
  grep -qE '^odom ' "$f" || { why="no odom pose line"; return 1; }
  grep -qE '^recorder +running +file #0 +received [0-9]+' "$f" || { why="no recorder line"; return 1; }
  grep -qE '^stance foot (none|left|right) +gyro bias (estimating|known)' "$f" || { why="no stance / gyro bias line"; return 1; }
}

# (a) The screen, as an operator sees it over ssh.
deadline=$(( start + 9000000 ))
until tm capture-pane -p -t top > screen1.txt && check_rows screen1.txt; do
  (( $(date +%s%N) / 1000 < deadline )) || { cat screen1.txt; fail "the screen: $why"; }
  sleep 0.5
done
pass "the screen (tmux) shows the 9 input and output channels at $RATE msg/s (+-$TOL_PCT %), the 2 layouts ok, 5 processes running, the recorder, the poses: $(awk '$1 == "ENCODERS" || $1 == "MOCAP_POINTS" || $1 == "MOCAP_LAYOUT" {printf "%s %s/s ", $1, $4}' screen1.txt)"

# (b) --once: the same rows, no escape codes, exit 0.
for attempt in 1 2 3; do
  rc=0; "$TOP" --once --listen 2 > once1.txt 2> once1.err || rc=$?
  why="exit $rc, not 0"
  [[ $rc == 0 ]] && check_rows once1.txt && break
  echo "--once attempt $attempt: $why"
  [[ $attempt == 3 ]] && { cat once1.txt once1.err; fail "--once on a healthy session: $why"; }
done
grep -q $'\x1b' once1.txt && fail "--once printed escape codes"
grep -q '^verdict: ok' once1.txt || fail "--once: no 'verdict: ok'"
pass "--once: the same rows, no escape codes, exit 0 ($(grep '^verdict' once1.txt); attempt $attempt)"

# (c) A driver crashes: its channel goes stale, its process silent.
kill -KILL "${pid[gyro]}"
tm new-window -d -t top: -n plain "'$TOP' --no-color --interval 1 2>> '$WORK/top.err'"   # the same, without colour
sleep 0.5
rc=0; "$TOP" --once --listen 2 > once2.txt 2> once2.err || rc=$?
[[ $rc == 1 ]] || { cat once2.txt once2.err; fail "--once exits $rc after the gyro driver was killed, not 1"; }
grep -qE '^GYRO +STALE ' once2.txt || { cat once2.txt; fail "--once: GYRO not flagged stale"; }
grep -qE '^gyro +- +silent ' once2.txt || { cat once2.txt; fail "--once: process gyro not flagged silent"; }
grep -q '^ATTENTION: GYRO: no message' once2.txt || { cat once2.txt; fail "--once: no ATTENTION line for GYRO"; }
grep -q '^ATTENTION: process gyro: silent' once2.txt || { cat once2.txt; fail "--once: no ATTENTION line for process gyro"; }
grep -qE '^ENCODERS +STALE ' once2.txt && { cat once2.txt; fail "--once: ENCODERS is stale too"; }
pass "after kill -9 of the gyro driver, --once exits 1: $(grep -E '^ATTENTION: (GYRO|process gyro)' once2.txt | tr '\n' ';')"
sleep 1.5   # the screen's own view: its last STATUS_GYRO now older than 3 s
tm capture-pane -p -e -t top > screen2.ansi
tm capture-pane -p -t top > screen2.txt
grep -qE '^GYRO +STALE ' screen2.txt || { cat screen2.txt; fail "the screen: GYRO not stale"; }
grep -qE '^gyro +[^ ]+ +silent ' screen2.txt || { cat screen2.txt; fail "the screen: process gyro not silent"; }
red=$'\x1b\[1m\x1b\[31m|\x1b\[1;31m|\x1b\[31m'
grep -aE "^gyro " screen2.ansi | grep -qE "$red" || { cat -v screen2.ansi; fail "the screen: the gyro row is not red"; }
grep -aE "^ENCODERS " screen2.ansi | grep -qE "$red" && { cat -v screen2.ansi; fail "the screen: ENCODERS is red"; }
pass "the screen shows GYRO stale and process gyro silent, in red, ENCODERS not"
tm capture-pane -p -e -t top:plain > plain.ansi
grep -qE '^GYRO +STALE ' plain.ansi || { cat -v plain.ansi; fail "--no-color: GYRO not stale"; }
grep -q $'\x1b\[[0-9;]*m' plain.ansi && { cat -v plain.ansi; fail "--no-color: the screen has colour"; }
pass "--no-color: the same judgement, no colour"
[[ -s "$WORK/top.err" ]] && { cat "$WORK/top.err"; fail "mocart-top wrote to stderr"; }
tm kill-server || true
for d in encoders mocap; do kill -TERM "${pid[$d]}" 2> /dev/null || true; done
pass "mocart-top: live view, --once and a crashed driver"
