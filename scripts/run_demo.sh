#!/usr/bin/env bash
# The main job: a simulated capture session through the real multi-process pipeline, then the paper's whole
# protocol through the offline tool, calibration, a crash drill on a cart of two (simulated) computers, then the
# paper-vs-mocart table and a report folder.
#   scripts/run_demo.sh [--out DIR] [--real-bus] [--speed X]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
OUT="$ROOT/report"; SESSION_ARGS=(); SPEED=2
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) OUT="$(realpath -m "$2")"; shift 2;;
    --real-bus) SESSION_ARGS+=(--real-bus); shift;;
    --speed) SPEED="$2"; shift 2;;
    -h|--help) sed -n '2,4p' "$0"; exit 0;;
    *) echo "run_demo: unknown option '$1'" >&2; exit 2;;
  esac
done
t_start=$(date +%s)
BIN="$ROOT/build/bin"
source scripts/progress.sh  # progress lines (docs/tools.md, Progress): MOCART_PROGRESS=0 silences them

echo "== 1/8 set-up and build"
bash scripts/build.sh

echo "== 2/8 live session: the paper's rectangle (clockwise), drivers + estimator + mocart-record as processes"
rm -rf "$OUT"; mkdir -p "$OUT/protocol"
if [[ ${#SESSION_ARGS[@]} == 0 ]]; then
  # In the session's private namespace, mocart-top --once takes one snapshot of the live bus 8 s in (channels,
  # processes, poses; docs/tools.md, mocart-top) into live/top.txt; its verdict is shown, the session's exit code kept.
  # mocart-view watches the whole session and saves what it showed (live/view.rrd; docs/tools.md, mocart-view).
  # shellcheck disable=SC2016
  tools/mocart-netns bash -c 'tools/mocart-view --no-serve --rrd "$1/view.rrd" > "$1/view.out" 2>&1 & v=$!
    sleep 1; tools/mocart-session --sim rectangle_cw --seed 1 --speed "$2" --out "$1/live" & s=$!
    sleep 8; tools/mocart-top --once --no-color --listen 2 > "$1/top.txt" 2>&1 || true
    mkdir -p "$1/live"; mv "$1/top.txt" "$1/live/top.txt"; echo "[top] $(tail -1 "$1/live/top.txt") (live/top.txt)"
    rc=0; wait $s || rc=$?; sleep 0.5; kill -TERM $v; wait $v || true
    mv "$1/view.rrd" "$1/view.out" "$1/live/" 2> /dev/null || true
    echo "[view] $(grep -E "messages counted" "$1/live/view.out" | sed "s/^\[mocart-view\] //") (live/view.rrd)"; exit $rc' \
    _ "$OUT" "$SPEED"
else
  tools/mocart-session --sim rectangle_cw --seed 1 --speed "$SPEED" --out "$OUT/live" "${SESSION_ARGS[@]}"
fi
LIVE="$OUT/live/session.lcmlog"
# The reference: the same simulation regenerated in full, through the offline estimator. Every message must be in
# the recorded log and equal it: one lost message fails the main job (after the report is written).
"$BIN/mocart-simlog" --like "$LIVE" -o "$OUT/live/simulated.lcmlog" 2> /dev/null
"$BIN/mocart-offline" --no-smooth "$OUT/live/simulated.lcmlog" -o "$OUT/live/reference.lcmlog" > "$OUT/live/offline.out" 2>&1
rm -f "$OUT/live/simulated.lcmlog"  # reference.lcmlog is only compared with the live log's estimator channels
live_ok=1
"$BIN/mocart-logdiff" --by-seq --max-missing 0 "$OUT/live/reference.lcmlog" "$LIVE" \
  -c 'ENCODERS|GYRO|MOCAP_POINTS|MOCAP_LAYOUT|CART_POSE_.*|MARKERS_WORLD_POINTS|MARKERS_WORLD_LAYOUT' > "$OUT/live/logdiff.out" 2>&1 || true
verdict=$(tail -1 "$OUT/live/logdiff.out" | sed 's/.*\] //')
missing=$(sed -nE 's/.* ([0-9]+) missing from B.*/\1/p' <<< "$verdict"); differ=$(sed -nE 's/.*: ([0-9]+) differ.*/\1/p' <<< "$verdict")
late=$(grep -oE 'late_processed_[a-z]+=[0-9]+' "$OUT/live/estimator.out" | awk -F= '{ n += $2 } END { print n + 0 }')
if [[ -z "$missing" || -z "$differ" ]]; then
  live_ok=0; echo "[check] FAILED: no verdict from mocart-logdiff ($OUT/live/logdiff.out)"
elif [[ $missing != 0 ]]; then
  live_ok=0
  echo "[check] FAILED: $missing message(s) lost in the live session ($OUT/live/logdiff.out):"
  grep -E "missing from B" "$OUT/live/logdiff.out" | grep -v "(0 missing" | sed 's/.*\] /  /' | head -20
elif [[ $differ != 0 && $late == 0 ]]; then
  live_ok=0; echo "[check] FAILED: live and offline poses differ ($OUT/live/logdiff.out): $verdict"
elif [[ $differ != 0 ]]; then
  # Not a loss: under load an input arrived later than estimator.reorder_window_s and was used out of time order
  # (counted as late_processed), so a few live poses differ from the offline ones.
  echo "[check] no message lost; $differ live pose(s) differ from offline because $late input(s) arrived after the reorder window (late_processed; see estimator.out)"
else
  echo "[check] live pipeline == offline estimator, no message lost: $verdict"
fi
echo "== 3/8 the paper's protocol in simulation: 20 straight 20 m walks, 5 CW + 5 CCW rectangles (mocart-offline)"
jobs_file="$OUT/protocol/jobs.txt"
: > "$jobs_file"
for i in $(seq 1 20); do echo "straight_20m $((1000 + i))" >> "$jobs_file"; done
for i in $(seq 1 5); do echo "rectangle_cw $((2000 + i))" >> "$jobs_file"; echo "rectangle_ccw $((3000 + i))" >> "$jobs_file"; done
total=$(wc -l < "$jobs_file")
export BIN OUT
# shellcheck disable=SC2016
xargs -P 2 -L 1 bash -c '
  set -e
  raw="$OUT/protocol/$0-$1.lcmlog"
  "$BIN/mocart-simlog" --sim "$0" --seed "$1" -o "$raw" 2>/dev/null
  "$BIN/mocart-offline" "$raw" -o "${raw%.lcmlog}-est.lcmlog" > "${raw%.lcmlog}.offline.out" 2>&1
  echo "$0 seed $1"
' < "$jobs_file" | progress_count protocol "$total"

echo "== 4/8 calibration on other seeds (mocart-calibrate), then the protocol's loops again with it"
# Calibration sessions, never the evaluated seeds: 5 CW + 5 CCW rectangles (wheel ratio, wheelbase, gyro scale from
# the 360 deg turned), 5 straight 20 m runs (distance scale from GROUND_TRUTH), a 600 s standstill (Allan deviation).
CAL="$OUT/calibration"; mkdir -p "$CAL" "$OUT/calibrated"
cal_jobs="$CAL/jobs.txt"; : > "$cal_jobs"
for i in $(seq 1 5); do
  echo "rectangle_cw $((4000 + i))" >> "$cal_jobs"; echo "rectangle_ccw $((5000 + i))" >> "$cal_jobs"
  echo "straight_20m $((6000 + i))" >> "$cal_jobs"
done
echo "still_600s 7001" >> "$cal_jobs"
export CAL
# shellcheck disable=SC2016
xargs -P 2 -L 1 bash -c '"$BIN/mocart-simlog" --sim "$0" --seed "$1" -o "$CAL/$0-$1.lcmlog" 2>/dev/null; echo "$0 seed $1"' \
  < "$cal_jobs" | progress_count calibration "$(wc -l < "$cal_jobs")"
"$BIN/mocart-calibrate" --loop "$CAL"/rectangle_*.lcmlog --turns "$CAL"/rectangle_*.lcmlog \
  --straight "$CAL"/straight_20m-*.lcmlog --still "$CAL/still_600s-7001.lcmlog" \
  --allan-png "$OUT/allan_deviation.png" --allan-csv "$OUT/allan_deviation.csv" \
  -o "$OUT/calibrated.yaml" > "$OUT/calibration.md" 2> "$CAL/calibrate.err"
sed -n '1,/^$/p' "$OUT/calibration.md"
rm -f "$CAL"/*.lcmlog
# shellcheck disable=SC2016
ls "$OUT"/protocol/rectangle_*-[0-9]*.lcmlog | grep -v -- '-est\.lcmlog$' | xargs -P 2 -I{} bash -c '
  raw="{}"; name=$(basename "${raw%.lcmlog}")
  "$BIN/mocart-offline" "$raw" -o "$OUT/calibrated/$name-cal.lcmlog" --config "$OUT/calibrated.yaml" \
    > "$OUT/calibrated/$name.offline.out" 2>&1
  echo "$name"' | progress_count calibrated 10
# The same 10 loops simulated with error models the estimator was not told about (each noise x0.5 and x2, scale errors
# the calibration did not see), processed with the defaults and with calibrated.yaml (scripts/mismatch.sh).
mismatch_ok=1
bash scripts/mismatch.sh --config "$OUT/calibrated.yaml" --out "$OUT/mismatch" > "$OUT/mismatch.out" 2> "$OUT/mismatch.err" ||
  { mismatch_ok=0; echo "[mismatch] FAILED ($OUT/mismatch.err)"; tail -5 "$OUT/mismatch.err"; }

echo "== 5/8 a cart of two computers (network namespaces): every kind of process killed mid-session, restarted"
# scripts/cart_drill.sh: supervisord on each "computer", configured by mocart-cart from one cart file, each process
# under its respawner (the estimator's successor killed again in its start-up). Its losses are
# deliberate (the kills) and must all be accounted for; the drill's figures go into the report (appended below).
drill_ok=1; drill_rc=0
bash scripts/cart_drill.sh --out "$OUT/cart" --speed 2 --kill "estimator@0:startup encoders@1.5 recorder@3 gyro@4.5 mocap@6" || drill_rc=$?
if [[ $drill_rc == 77 ]]; then
  echo "[drill] skipped (not root): the report says so"
elif [[ $drill_rc != 0 ]] || ! grep -q '^run_rc 0$' "$OUT/cart/drill.txt" || ! grep -q '^kill_failures 0$' "$OUT/cart/drill.txt"; then
  drill_ok=0; echo "[drill] FAILED: see $OUT/cart/run.out and $OUT/cart/kill.out"
fi

echo "== 6/8 gait data out (mocart-export) and foreign logs in (mocart-import: a ROS 1 bag, a C3D walk)"
# The live session, smoothed offline, exported as a gait lab opens it: C3D (gait events in its EVENT group) and TRC of
# every marker in the world frame, TUM/CSV trajectories of every method and of the truth (docs/tools.md).
"$BIN/mocart-offline" "$LIVE" -o "$OUT/live/smoothed.lcmlog" > "$OUT/live/smoothed.out" 2>&1
"$BIN/mocart-export" "$OUT/live/smoothed.lcmlog" -o "$OUT/export" 2> "$OUT/export.out" ||
  { echo "[export] FAILED ($OUT/export.out)"; tail -5 "$OUT/export.out"; exit 1; }
"$BIN/mocart-c3d" info "$OUT/export/markers.c3d" > "$OUT/export/markers.c3d.txt"
grep -E '^(markers|gait events):' "$OUT/export.out" | sed 's/^/[export] /' || true
# The Husky's ROS 1 bag (tests/data/husky, BSD-3): its odometry as an encoder, its IMU's yaw rate, GPS as the
# reference; and the Qualisys overground walk as a MOCAP session from a still cart (docs/real_data.md).
FOREIGN="$OUT/foreign"; mkdir -p "$FOREIGN"
foreign_ok=1
{
  "$BIN/mocart-import" tests/data/husky/test1.bag -o "$FOREIGN/husky.lcmlog" --session "$FOREIGN/husky.yaml" &&
  "$BIN/mocart-offline" "$FOREIGN/husky.lcmlog" -o "$FOREIGN/husky-est.lcmlog" --config "$FOREIGN/husky.yaml" &&
  "$BIN/mocart-import" tests/data/c3d/Qualisys.c3d -o "$FOREIGN/qualisys.lcmlog" --session "$FOREIGN/qualisys.yaml" --still &&
  "$BIN/mocart-offline" "$FOREIGN/qualisys.lcmlog" -o "$FOREIGN/qualisys-est.lcmlog" --config "$FOREIGN/qualisys.yaml"
} > "$FOREIGN/import.out" 2>&1 || { foreign_ok=0; echo "[foreign] FAILED ($FOREIGN/import.out)"; tail -5 "$FOREIGN/import.out"; }
if [[ $foreign_ok == 1 ]]; then
  "$BIN/mocart-eval" "$FOREIGN/husky-est.lcmlog" --report "$FOREIGN/husky" > "$FOREIGN/husky.eval.txt" 2> "$FOREIGN/husky.eval.err" ||
    { foreign_ok=0; echo "[foreign] FAILED: mocart-eval on the Husky bag ($FOREIGN/husky.eval.err)"; }
  "$BIN/mocart-eval" "$FOREIGN/qualisys-est.lcmlog" > "$FOREIGN/qualisys.eval.txt" 2> "$FOREIGN/qualisys.eval.err" ||
    { foreign_ok=0; echo "[foreign] FAILED: mocart-eval on the C3D walk ($FOREIGN/qualisys.eval.err)"; }
  echo "[foreign] Husky bag and Qualisys walk imported, run through mocart-offline and mocart-eval (foreign/)"
fi

echo "== 7/8 the paper's proposals: vibration measured and removed, fiducials as absolute fixes (closed paths: step 8)"
# Stationary check markers seen from the moving cart (scripts/vibration.sh: mocart-scene, simlog, offline, eval;
# docs/vibration.md, docs/vibration_removal.md), and the error along the path against fiducial spacing on the
# calibrated model (scripts/fiducial_spacing.sh, docs/fiducials.md). Their sections are appended to report.md.
props_ok=1
bash scripts/vibration.sh "$OUT/vibration" > "$OUT/vibration.out" 2> "$OUT/vibration.err" ||
  { props_ok=0; echo "[vibration] FAILED ($OUT/vibration.err)"; tail -5 "$OUT/vibration.err"; }
[[ $props_ok == 1 ]] && sed -n '1,/^$/p' "$OUT/vibration.out" | sed 's/^/[vibration] /'
bash scripts/fiducial_spacing.sh --config "$OUT/calibrated.yaml" --out "$OUT/fiducials" > "$OUT/fiducials.out" 2> "$OUT/fiducials.err" ||
  { props_ok=0; echo "[fiducials] FAILED ($OUT/fiducials.err)"; tail -5 "$OUT/fiducials.err"; }

# The screenshot of what mocart-view showed, in a browser, beside step 8's evaluation (one core; it needs no bus: the
# recording served on a private loopback): beside steps 3-4's two parallel jobs the page took more than 90 s to draw.
# Taken into a folder of its own, moved into live/ once mocart-eval has written the report (else its figure index would
# list it as a figure of its own).
view_shot_pid=""; view_shot_dir=$(mktemp -d /tmp/mocart-viewshot.XXXXXX)
if [[ -s "$OUT/live/view.rrd" ]]; then
  bash scripts/view_shot.sh "$OUT/live/view.rrd" "$view_shot_dir/view.png" > "$OUT/live/view_shot.out" 2>&1 & view_shot_pid=$!
fi
echo "== 8/8 evaluation (the paper's table, closed paths, gait, real data, report)"
# Real recordings nobody here made ($MOCART_SHARED_DATA, else ../shared/data next to the clone, identified by its
# MANIFEST.md; the tests use the same variable): the report's real-data section. Absent: the section is skipped, and
# the report says so.
REAL_DATA=()
SHARED="${MOCART_SHARED_DATA:-$ROOT/../shared/data}"
if [[ -f "$SHARED/MANIFEST.md" ]]; then REAL_DATA=(--real-data "$(cd "$SHARED" && pwd)"); fi
[[ ${#REAL_DATA[@]} == 0 ]] && echo "[real data] skipped: no ${MOCART_SHARED_DATA:-../shared/data next to the clone} (with its MANIFEST.md)"
# The real closed loop (the MBot square against OptiTrack): closed-path correction and consistency, nominal and
# calibrated (scripts/real_loop.sh; its section is appended to report.md).
real_loop_ok=1; real_loop_rc=0
if [[ ${#REAL_DATA[@]} != 0 ]]; then
  MOCART_SHARED_DATA="${REAL_DATA[1]}" bash scripts/real_loop.sh --out "$OUT/real_loop" > "$OUT/real_loop.out" 2>&1 || real_loop_rc=$?
  if [[ $real_loop_rc == 0 ]]; then sed 's/^/[real loop] /' "$OUT/real_loop.out" | grep -E "closed paths|consistency|fused |gyro " | head -12
  elif [[ $real_loop_rc != 77 ]]; then real_loop_ok=0; echo "[real loop] FAILED ($OUT/real_loop.out)"; tail -5 "$OUT/real_loop.out"; fi
fi
{ "$BIN/mocart-eval" "${REAL_DATA[@]}" --title "mocart: the paper's protocol in simulation, and one live session" \
  --live "$LIVE" "$OUT"/protocol/*-est.lcmlog --report "$OUT" \
  --calibration-note "Calibrated on rectangle seeds 4001-4005 (CW) and 5001-5005 (CCW), straight_20m seeds 6001-6005 and still_600s seed 7001; evaluated on the protocol's seeds 2001-2005 and 3001-3005 ([calibration.md](calibration.md), [calibrated.yaml](calibrated.yaml), Allan deviation: ![Allan deviation of the yaw gyro over the 600 s standstill, with the fitted ARW, bias instability and RRW](allan_deviation.png))." \
  --calibrated "$OUT"/calibrated/*-cal.lcmlog 2>&1 1>"$OUT/eval.txt" | tee "$OUT/eval.out" |
  { grep --line-buffered '^\[eval\]' || true; }
}  # its table into eval.txt (shown below; README's generated figures come from it), its stderr into eval.out, and
# its progress lines ([eval]) shown
cat "$OUT/eval.txt"
if [[ -f "$OUT/cart/drill.md" ]]; then
  { echo; cat "$OUT/cart/drill.md"; } >> "$OUT/report.md"
else
  printf '\n## A cart of two computers\n\nNot run: scripts/cart_drill.sh needs root (network namespaces).\n' >> "$OUT/report.md"
fi
{
  printf '\n## Gait data out: the live session exported\n\n'
  printf 'The live session, smoothed by `mocart-offline`, written by `mocart-export` into [export/](export/) (docs/tools.md, mocart-export):\n\n```\n'
  sed "s|$OUT/||g" "$OUT/export.out"
  printf '```\n\n`mocart-c3d info export/markers.c3d` reads it back:\n\n```\n'; head -12 "$OUT/export/markers.c3d.txt"; printf '```\n'
  printf '\n## Foreign logs in\n\n'
  if [[ $foreign_ok == 1 ]]; then
    printf 'The Husky ROS 1 bag (odometry as an encoder, IMU yaw rate, GPS as the reference without heading; docs/real_data.md) through `mocart-import`, `mocart-offline` and `mocart-eval` ([report](foreign/husky/report.md)):\n\n```\n'
    sed "/^$/q" "$FOREIGN/husky.eval.txt"; printf '```\n\nThe Qualisys overground walk (C3D) as a MOCAP session from a still cart:\n\n```\n'
    sed "/^$/q" "$FOREIGN/qualisys.eval.txt"; printf '```\n'
  else
    printf 'FAILED: see foreign/import.out.\n'
  fi
} >> "$OUT/report.md"
{
  # The proposals' sections (step 7), their figures' links made relative to this folder.
  if [[ -f "$OUT/vibration/report/report.md" ]]; then
    printf '\n'; sed -n '/^## Vibration/,/^## [^V]/p' "$OUT/vibration/report/report.md" | sed '$ { /^## /d }' |
      sed -E 's#\]\(([^)/]+\.png)\)#](vibration/report/\1)#g'
    printf '\nMade by `bash scripts/vibration.sh report/vibration` ([its report](vibration/report/report.md)).\n'
  fi
  if [[ -f "$OUT/fiducials/fiducials.md" ]]; then
    printf '\n'; sed -E 's#\]\(([^)/]+\.png)\)#](fiducials/\1)#g' "$OUT/fiducials/fiducials.md"
  fi
  if [[ $mismatch_ok == 1 ]]; then
    # The table again with the protocol's own loops (the default models: this report's summary.json) as its first column.
    .venv/bin/python scripts/mismatch_table.py "$OUT/mismatch" noise_x0.5 noise_x2 scale --default "$OUT/summary.json" \
      > "$OUT/mismatch/mismatch.md"
    printf '\n'; cat "$OUT/mismatch/mismatch.md"
    printf 'Made by `bash scripts/mismatch.sh --config report/calibrated.yaml --out report/mismatch` (each column'"'"'s report: mismatch/<variant>/report.md).\n'
  fi
  if [[ -f "$OUT/real_loop/report/report.md" ]]; then
    printf '\n## A real closed loop: the MBot square against OptiTrack\n\n'
    printf 'The robot came back 0.034 m from its start after turning +262.7 deg (OptiTrack): a closed path whose end heading is not its start heading. `bash scripts/real_loop.sh --out report/real_loop` (mocart-import, mocart-calibrate --reference, mocart-offline nominal and calibrated, mocart-eval; docs/real_data.md):\n\n```\n'
    cat "$OUT/real_loop.out"; printf '```\n\n'
    sed -n '/^## Consistency/,/^## [^C]/p' "$OUT/real_loop/report/report.md" | sed '$ { /^## /d }' | sed 's/^## /### /'
    sed -n '/^## Closed paths/,/^!\[/p' "$OUT/real_loop/report/report.md" | sed '$ d' | sed 's/^## /### /'
  fi
} >> "$OUT/report.md"
{
  printf '\n## The live session in mocart-view\n\n'
  view_rc=1; [[ -n "$view_shot_pid" ]] && { view_rc=0; wait "$view_shot_pid" || view_rc=$?; }
  mv "$view_shot_dir"/view.png "$view_shot_dir"/view.png.txt "$OUT/live/" 2> /dev/null || true
  rm -rf "$view_shot_dir"
  if [[ -s "$OUT/live/view.rrd" ]]; then
    printf 'What `tools/mocart-view` showed of the live session (step 2), as a rerun recording: [live/view.rrd](live/view.rrd) (open it again with `tools/mocart-view report/live/view.rrd`, or rerun'"'"'s own viewer; docs/tools.md, mocart-view). Its count of the messages:\n\n```\n'
    grep -E '^\[mocart-view\] ' "$OUT/live/view.out" | grep -vE 'open http|saving' | sed 's/^\[mocart-view\] //'
    printf '```\n\n'
    if [[ $view_rc == 0 && -s "$OUT/live/view.png" ]]; then
      printf 'The recording in headless Chromium (scripts/view_shot.sh):\n\n![mocart-view in a browser: every method'"'"'s path in its registry colour, the markers, the health rows and the time series](live/view.png)\n'
    else
      printf 'No screenshot (scripts/view_shot.sh exit %s: live/view_shot.out).\n' "$view_rc"
    fi
  else
    printf 'FAILED: mocart-view saved no recording (live/view.out).\n'
  fi
} >> "$OUT/report.md"
# Every figure of the folder linked from report.md, the Figures index first (again: the drill's section was added).
"$BIN/mocart-eval" --index-figures "$OUT" 2>> "$OUT/eval.out"
.venv/bin/python scripts/check_report_figures.py "$OUT" | sed 's/^/[report] /' || echo "[report] WARNING: not every figure is linked (above)"
# The figures README and the docs quote from this run (their generated blocks, scripts/figures.py): still this run's?
.venv/bin/python scripts/figures.py --report "$OUT" README.md docs/*.md | sed 's/^/[figures] /' ||
  echo "[figures] README's or the docs' generated figures are not this run's: .venv/bin/python scripts/figures.py --report $OUT --write README.md docs/*.md"
echo
echo "report: $OUT/report.md  summary: $OUT/summary.json  plots: $OUT/*.png"
echo "main job wall time: $(( $(date +%s) - t_start )) s"
if [[ $live_ok != 1 ]]; then echo "main job FAILED: messages were lost in the live session (see above)" >&2; exit 1; fi
if [[ $foreign_ok != 1 ]]; then echo "main job FAILED: a foreign log did not import or evaluate (step 6, see above)" >&2; exit 1; fi
if [[ $props_ok != 1 ]]; then echo "main job FAILED: the vibration or fiducial evaluation (step 7) failed (see above)" >&2; exit 1; fi
if [[ $drill_ok != 1 ]]; then echo "main job FAILED: the cart drill (step 5) failed (see above)" >&2; exit 1; fi
if [[ $mismatch_ok != 1 ]]; then echo "main job FAILED: the model-mismatch runs (step 4) failed (see above)" >&2; exit 1; fi
if [[ $real_loop_ok != 1 ]]; then echo "main job FAILED: the real loop (step 8, scripts/real_loop.sh) failed (see above)" >&2; exit 1; fi
