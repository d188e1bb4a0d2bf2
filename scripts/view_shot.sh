#!/usr/bin/env bash
# scripts/view_shot.sh RRD PNG: a screenshot of a mocart-view recording as the operator's browser shows it. In a
# private network namespace (tools/mocart-netns): tools/mocart-view RRD serves it on loopback, headless Chromium
# (Debian's, driven by the venv's Playwright: tests/integration/view_check.py) opens the page, waits until the paths
# are drawn and the picture stops changing (the whole recording taken in), takes the screenshot; mocart-view is stopped by its PID. PNG.txt gets the check's lines.
# Exit 0 with the screenshot; 3 when Chromium or Playwright is missing (nothing taken); 1 otherwise.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[[ $# == 2 ]] || { echo "usage: scripts/view_shot.sh RRD PNG" >&2; exit 2; }
rrd="$(realpath -e "$1")" || { echo "view_shot: $1: no such file" >&2; exit 3; }
png="$(realpath -m "$2")"
PY="$ROOT/.venv/bin/python"
[[ -x /usr/bin/chromium ]] && "$PY" -c "import playwright" 2> /dev/null || { echo "view_shot: no chromium or playwright (scripts/setup.sh)" >&2; exit 3; }
if [[ "${MOCART_IN_NETNS:-}" != 1 ]]; then exec "$ROOT/tools/mocart-netns" bash "$0" "$rrd" "$png"; fi
# At nice 10, not SCHED_IDLE: a recording, no pipeline beside it to give way to, but step 8 evaluating on the other core.
MOCART_VIEW_SCHED=nice "$ROOT/tools/mocart-view" "$rrd" --web-port 9090 --grpc-port 9876 > "$png.view.out" 2>&1 & view=$!
trap 'kill -TERM $view 2> /dev/null || true' EXIT
deadline=$(( $(date +%s) + 60 ))   # rerun-sdk takes seconds to import on a loaded machine
until grep -q "chunks served" "$png.view.out" || (( $(date +%s) > deadline )); do sleep 0.2; done
colours=()
while read -r name rgb; do colours+=(--colour "$name=$rgb"); done < <("$PY" -c '
import json, sys
for m in json.load(open(sys.argv[1]))["methods"]:
    print(m["name"], ",".join(map(str, m["colour"])))' "$ROOT/build/lcmtypes/gen/mocart_channels.json")
rc=0
"$PY" "$ROOT/tests/integration/view_check.py" shot "http://127.0.0.1:9090/" "$png" --wait-s 120 --width 1400 --height 900 \
  --profile "$ROOT/build/view-test-chromium" "${colours[@]}" --colour marker=0,190,200 --need odom --tol 25 --settle \
  --verbose > "$png.txt" 2>&1 || rc=$?
kill -TERM $view; wait $view || true
trap - EXIT
rm -f "$png.view.out"
[[ $rc == 0 && -s "$png" ]] || { cat "$png.txt" >&2; exit 1; }
