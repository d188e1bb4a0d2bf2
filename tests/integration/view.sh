#!/usr/bin/env bash
# Given a live simulated session (recorder, estimator, the three drivers as separate processes on a private bus) and
# mocart-view on it, serving its page on loopback,
# when headless Chromium (Debian's, driven by the pinned Playwright) opens the page and a driver is killed by its PID,
# then the page asks nothing of any other host (the viewer's own calls out are refused by mocart-view's CSP), the
# screenshot's 3D view is not blank and shows the methods' registry colours and the markers' colour; the viewer's data
# (its recording, read back with rerun's own reader) has one path per pose channel of the recorder's log, every
# message counted as the recorder logged it, the scene drawn at the display rate, and the killed driver's health rows
# (its channel stale, its process silent) turned ATTENTION (red: level ERROR); the page's health board, green and not
# red before the kill, shows the killed driver's boxes red after it (pixels of the board's red in a second screenshot);
# and the recording opens again.
NETNS=1
source "$(dirname "$0")/lib.sh"
PY="$ROOT/.venv/bin/python"
CHROMIUM="${MOCART_CHROMIUM:-/usr/bin/chromium}"
[[ -x "$CHROMIUM" ]] || skip "no Chromium at $CHROMIUM (scripts/setup.sh installs Debian's chromium)"
"$PY" -c "import playwright, rerun" 2> /dev/null || skip "playwright or rerun-sdk missing from .venv (scripts/setup.sh)"
SPEED=2                 # simulated seconds per wall-clock second
SCENARIO=straight_400m  # ~375 s simulated = ~187 s at SPEED: still driving when the test stops it (by PID)
HZ=30                   # mocart-view's display rate (its default)
MOCAP_RATE=$(( 100 * SPEED ))  # MARKERS_WORLD_POINTS, one per MOCAP_POINTS frame (sim.mocap.rate_hz 100), msg/s
FRAMES_MIN_PCT=30       # frames drawn: at least 30 % of duration x HZ (82-98 % seen on this machine idle or beside
                        # other tests; 36 % beside two CPU hogs: a view short of CPU draws the newest, less often) ...
FRAMES_MAX_PCT=105      # ... and never more than the rate (+5 %: the last frame, the window's edges)
WEB=19090; GRPC=19876   # loopback in this namespace only
BOARD_REGION=0.6,0.1,1.0,0.42  # the health board's part of the page: the side column's top (mocart_view.blueprint)
RED_WAIT_S=90           # the board's red awaited this long after the kill, on the page as it is: loading the viewer it
                        # falls 20-45 s behind mocart-view (view_check.py's `lag`) and catches up at 0.4-0.8 s a second
                        # beside other sessions' builds; the killed driver's rows are red 1-4 s after the kill
                        # (--silent-s 3, the 1 Hz health draw). Opened again instead, a page took 52 s to draw again.
BOARD_RED_MIN=600       # the board's red pixels the second screenshot has more than the first (1,184-1,289 seen: the
                        # boxes of process gyro, GYRO and STATUS_GYRO with their labels, ~430 px each): two of them
BOARD_RED_FIRST_MAX=50  # ... and the first, before the kill, at most (0 seen; a box is ~430)
VIEW="$ROOT/tools/mocart-view"
# At nice 0 (MOCART_VIEW_SCHED=normal), not the launcher's SCHED_IDLE: beside ctest's other tests and the nice-19
# sanitized build, an idle-class view would get a sliver of a core (SCHED_IDLE's weight is 3, nice 19's 15) and fall
# behind the session; at nice 10 beside two nice-0 busy loops and Chromium's renderer (it runs at nice -8) it got too
# little to read the bus and lost 2,020 and 4,460 of ~20,000 ENCODERS messages in 2 of 2 runs (its socket overflowed).
# The pipeline's processes run at nice -5 (their own setting): the view still goes after them.
export MOCART_VIEW_SCHED=normal

"$RECORD" "$WORK/session.lcmlog" --force > recorder.out 2>&1 & started $!
"$BIN/mocart-estimator" --speed "$SPEED" > estimator.out 2>&1 & started $!
"$VIEW" --rrd "$WORK/view.rrd" --web-port $WEB --grpc-port $GRPC > view.out 2> view.err & view=$!; started $view
deadline=$(( $(date +%s) + 40 ))   # rerun-sdk and pyarrow take seconds to import on a loaded machine
until grep -q "^\[mocart-view\] listening on" view.out || (( $(date +%s) > deadline )); do sleep 0.2; done
grep -q "^\[mocart-view\] open http://127.0.0.1:$WEB/" view.out || { cat view.out view.err; fail "mocart-view did not say where to open it"; }
ss -ltn | grep -qE "127\.0\.0\.1:$WEB " || fail "the web page is not on loopback:$WEB: $(ss -ltn)"
ss -ltn | grep -qE "127\.0\.0\.1:$GRPC " || fail "the data server is not on loopback:$GRPC: $(ss -ltn)"
ss -ltn | grep -qE "(0\.0\.0\.0|\*|\[::\]):($WEB|$GRPC) " && fail "a port is open on every address: $(ss -ltn)"
pass "mocart-view serves on loopback only: $(grep -o 'open http[^ ]*' view.out)"

start_sim_drivers "$SCENARIO" "$SPEED"
# The browser from the start: loading the viewer (a 43 MB wasm, software rendering) overlaps the session. Its profile
# is kept in the build folder: the compiled wasm and shaders cached, the page shows in half the time on a loaded machine.
colours=()
while read -r name rgb; do colours+=(--colour "$name=$rgb"); done < <("$PY" - <<EOF
import json
for m in json.load(open("$ROOT/build/lcmtypes/gen/mocart_channels.json"))["methods"]:
    print(m["name"], ",".join(map(str, m["colour"])))
EOF
)
board=()  # the board's green and red (tools/view/view_logic.py)
while read -r name rgb; do board+=(--board-colour "$name=$rgb"); done < <("$PY" - <<EOF
import sys
sys.path.insert(0, "$ROOT/tools/view")
import view_logic as vl
print("board_ok", ",".join(map(str, vl.BOARD_OK)))
print("board_bad", ",".join(map(str, vl.BOARD_BAD)))
EOF
)
# The first screenshot once the board is green too (every row heard); the second once the test has killed the driver
# (the file killed) and the board shows the red of two boxes, on the page as it is (the viewer takes in data for a
# bounded time each frame: mocart-view sends few chunks so that it keeps up).
"$PY" "$ROOT/tests/integration/view_check.py" shot "http://127.0.0.1:$WEB/" shot.png --wait-s 75 --width 900 --height 600 \
  --profile "$ROOT/build/view-test-chromium" --tol 25 --console console.txt \
  "${colours[@]}" --colour marker=0,190,200 --need marker --need odom --chromium "$CHROMIUM" \
  "${board[@]}" --board-region "$BOARD_REGION" --need board_ok \
  --then-after "$WORK/killed" --then-png shot2.png --then-wait-s 60 --then-need board_bad --then-min-pixels $BOARD_RED_MIN --then-draw-s $RED_WAIT_S \
  > shot.txt 2> shot.err & browser=$!
started $browser
# The gyro driver crashes 14 s into the drive (the inputs flowing, STATUS from every process, the view drawing), and
# not before the browser's first screenshot (the board before the kill).
deadline=$(( $(date +%s) + 105 ))
until grep -q '^first shot' shot.txt || ! kill -0 $browser 2> /dev/null || (( $(date +%s) > deadline )); do sleep 0.2; done
grep -q '^first shot' shot.txt || { cat shot.txt shot.err; fail "the browser took no first screenshot"; }
while (( $(date +%s%N) / 1000 < start + 14000000 )); do sleep 0.2; done
kill -KILL "${pid[gyro]}"
killed_at=$(date +%s)
touch "$WORK/killed"
rc=0; wait $browser || rc=$?
[[ $rc == 0 ]] || { cat shot.txt shot.err; fail "the browser check failed (exit $rc)"; }
sleep_left=$(( killed_at + 6 - $(date +%s) )); (( sleep_left > 0 )) && sleep $sleep_left   # > --silent-s (3 s) of silence
stopped_at=$(date +%s)
for d in encoders mocap; do kill -TERM "${pid[$d]}" 2> /dev/null || true; done
sleep 1
estimator=${STARTED[1]}   # stopped before the view: what it publishes as it finishes is counted too
kill -TERM "$estimator"; wait "$estimator" || true
sleep 0.5
kill -TERM $view; rc=0; wait $view || rc=$?
[[ $rc == 0 ]] || { cat view.out view.err; fail "mocart-view exits $rc after SIGTERM, not 0"; }
[[ -s view.err ]] && grep -v "RerunWarning\|INFO\|^ *self._internal" view.err | grep -q . && { cat view.err; fail "mocart-view wrote to stderr"; }
kill -TERM "${STARTED[0]}"; wait "${STARTED[0]}" || true   # the recorder, last
# The recording served again (checked at the end: it imports rerun meanwhile).
"$VIEW" view.rrd --web-port $((WEB + 1)) --grpc-port $((GRPC + 1)) > again.out 2> again.err & again=$!; started $again

# (a) The page: nothing asked of another host; not blank; the live methods' colours and the markers' in it.
grep -v '^lag [0-9]' shot.txt
grep -q '^outside ' shot.txt && fail "the page reached another host: $(grep '^outside ' shot.txt)"
distinct=$(awk '/^distinct colours/ {print $6}' shot.txt)
(( distinct >= 50 )) || fail "the 3D view looks blank: $distinct distinct colours in it (expected >= 50)"
px() { awk -v n="$1" -v w="$2" '$1 == "pixels" && $2 == n { print (w == "scene" ? $6 : $4) }' shot.txt; }
(( $(px marker scene) >= 20 )) || fail "no marker drawn in the 3D view ($(px marker scene) px of the markers' colour)"
# On a straight walk the five paths lie on one line, one over the other (odom drawn last), and the speed plot's legend
# shows what fits (its dots a shade lighter: 25 per channel of tolerance): at least 2 of the 5 registry colours in the
# 3D view, 4 on the page; that there are 5 paths is
# read from the recording, below.
shown=0; names=""; onpage=0
for m in foot_raw foot odom gyro fused; do
  (( $(px $m scene) >= 20 )) && { shown=$((shown + 1)); names+="$m "; }
  (( $(px $m page) >= 20 )) && onpage=$((onpage + 1))
done
(( shown >= 2 )) || fail "only $shown of the 5 live methods' registry colours in the 3D view ($names)"
(( onpage >= 4 )) || fail "only $onpage of the 5 live methods' registry colours on the page"
pass "the page: $distinct distinct colours in the 3D view, markers $(px marker scene) px, $shown methods' colours there ($names), $onpage on the page; $(grep -c '^blocked ' shot.txt) request(s) out refused by the CSP, none answered"
# The health board: green and (almost) no red before the kill; the killed driver's boxes (process gyro, channels GYRO
# and STATUS_GYRO) red after it.
bpx() { awk -v s="$1" -v n="$2" '$1 == "board" && $2 == s && $3 == n { print $4 }' shot.txt; }
[[ -n "$(bpx second board_bad)" ]] || { cat shot.txt shot.err; fail "no second screenshot"; }
(( $(bpx first board_ok) >= 20 )) || fail "the health board is not green before the kill ($(bpx first board_ok) px)"
(( $(bpx first board_bad) <= BOARD_RED_FIRST_MAX )) ||
  fail "the health board shows red before the kill: $(bpx first board_bad) px (at most $BOARD_RED_FIRST_MAX)"
(( $(bpx second board_bad) - $(bpx first board_bad) >= BOARD_RED_MIN )) ||
  fail "the health board's red after the kill: $(bpx second board_bad) px, before $(bpx first board_bad) (expected $BOARD_RED_MIN more)"
pass "the health board: red $(bpx first board_bad) px before the kill, $(bpx second board_bad) after (green $(bpx first board_ok), then $(bpx second board_ok)); second shot $(grep '^second shot' shot.txt | cut -d' ' -f3-)"

# (b) The recording, read back with rerun's own reader, against the recorder's log.
"$PY" "$ROOT/tests/integration/view_check.py" rrd view.rrd > rrd.txt 2> rrd.err || { cat rrd.err; fail "the recording cannot be read back"; }
for ch in $("$BIN/mocart-loginfo" session.lcmlog | awk '$1 ~ /^CART_POSE_/ {print $1}'); do
  m=$(echo "${ch#CART_POSE_}" | tr A-Z a-z)
  grep -qE "^entity /world/methods/$m/path [0-9]+" rrd.txt || fail "no path for $ch in the recording"
done
npaths=$(grep -cE '^entity /world/methods/[a-z_]+/path ' rrd.txt)
nlog=$("$BIN/mocart-loginfo" session.lcmlog | grep -cE '^CART_POSE_' || true)
(( npaths == nlog )) || fail "$npaths method paths in the recording, $nlog pose channels in the log"
for ch in ENCODERS MOCAP_POINTS MOCAP_LAYOUT GYRO CART_POSE_FOOT CART_POSE_FOOT_RAW CART_POSE_ODOM CART_POSE_GYRO CART_POSE_FUSED MARKERS_WORLD_POINTS MARKERS_WORLD_LAYOUT GROUND_TRUTH; do
  want=$(count session.lcmlog "$ch")
  got=$(awk -v c="$ch" '$1 == "count" && $2 == c {print $3}' rrd.txt)
  [[ "$got" == "$want" ]] || fail "$ch: mocart-view counted ${got:-none}, the recorder logged $want"
done
mw=$(awk '$1 == "count" && $2 == "MARKERS_WORLD_POINTS" {print $3}' rrd.txt)
drawn=$(awk '$1 == "count" && $2 == "MARKERS_WORLD_POINTS" {print $4}' rrd.txt)
rows=$(awk '$1 == "entity" && $2 == "/world/markers" {print $3}' rrd.txt)
[[ "$rows" == "$drawn" ]] || fail "/world/markers has $rows rows, mocart-view says it drew $drawn"
expect=$(( mw * HZ / MOCAP_RATE ))
(( drawn >= expect * FRAMES_MIN_PCT / 100 && drawn <= expect * FRAMES_MAX_PCT / 100 + 2 )) ||
  fail "$drawn marker frames drawn of $mw, expected $FRAMES_MIN_PCT-$FRAMES_MAX_PCT % of $expect (${HZ} Hz of ${MOCAP_RATE} msg/s)"
pass "the recording: $npaths method paths (= the log's pose channels), every input and output counted as logged (MARKERS_WORLD_POINTS $mw), $drawn marker frames drawn ($(( 100 * drawn / expect )) % of $expect: ${HZ} Hz)"
# The health log's lines between the drive's start (+3 s: every input heard) and the stop, by when they were logged.
red() { awk -v a="$1" -v b="$2" -v re="$3" '$1 == "health" && $3 == "ERROR" && $2 >= a && $2 < b && $0 ~ re' rrd.txt; }
[[ -n "$(red "$killed_at" "$((killed_at + 6))" 'ATTENTION: process gyro silent')" ]] || { grep '^health' rrd.txt; fail "no red (ERROR) health row for process gyro within 6 s of its kill"; }
[[ -n "$(red "$killed_at" "$((killed_at + 6))" 'ATTENTION: channel GYRO STALE')" ]] || { grep '^health' rrd.txt; fail "no red (ERROR) health row for channel GYRO within 6 s of the kill"; }
# Each row's last change before the stop: the gyro's red, the other drivers' not (a moment of staleness on a loaded
# machine turns a row red and back; mocart-top judges the same).
last_state() { awk -v b="$stopped_at" -v re="$1" '$1 == "health" && $2 < b && $0 ~ re { s = $3 } END { print s }' rrd.txt; }
for r in 'process gyro ' 'channel GYRO '; do
  [[ $(last_state "$r") == ERROR ]] || { grep '^health' rrd.txt; fail "$r: last state before the stop $(last_state "$r"), not ERROR"; }
done
for r in 'process encoders ' 'channel ENCODERS ' 'process mocap ' 'channel MOCAP_POINTS '; do
  [[ $(last_state "$r") != ERROR ]] || { grep '^health' rrd.txt; fail "$r: red at the stop, while it was running"; }
done
pass "the killed driver's rows turned red (ERROR) within 6 s and stayed so, the other drivers' not: $(red "$killed_at" "$stopped_at" 'process gyro|channel GYRO ' | cut -d' ' -f4-8 | tr '\n' ';')"
# The page's lag behind the bus: from when mocart-view logged the first red row after the kill (the board drawn with
# it) to the screenshot that showed the board's red.
first_red=$(awk -v a="$killed_at" '$1 == "health" && $3 == "ERROR" && $2 >= a { print $2; exit }' rrd.txt)
shown=$(awk '$1 == "then" && $2 == "shown" { print $3, $4 }' shot.txt)
lag=$(awk -v s="${shown% *}" -v r="$first_red" 'BEGIN { printf "%.1f", s - r }')
[[ -n "$shown" && -n "$first_red" ]] || fail "no time for the board's red on the page (shown '$shown', logged '$first_red')"
pass "the page's lag: the board's red shown ${shown#* } $lag s after mocart-view logged it ($(grep '^lag after' shot.txt)); $(grep '^chunks ' rrd.txt)"
# MOCART_VIEW_TEST_SAVE=DIR keeps the screenshots and the readings there (a look at the page, passed or not).
[[ -n "${MOCART_VIEW_TEST_SAVE:-}" ]] && cp shot.png shot2.png shot.txt rrd.txt console.txt "$MOCART_VIEW_TEST_SAVE/"

# (c) The recording opens again: mocart-view FILE.rrd serves it.
deadline=$(( $(date +%s) + 40 ))
until grep -q "chunks served" again.out || (( $(date +%s) > deadline )); do sleep 0.2; done
grep -qE "view.rrd: [0-9]+ chunks served" again.out || { cat again.out again.err; fail "mocart-view FILE.rrd did not serve it"; }
kill -TERM $again; wait $again || fail "mocart-view FILE.rrd exits non-zero on SIGTERM"
pass "mocart-view view.rrd serves the recording again ($(grep -o '[0-9]* chunks' again.out))"
