#!/usr/bin/env bash
# Fuzz campaign by hand (docs/fuzzing.md): builds the fuzz preset (clang-14, libFuzzer, ASan+UBSan) into build-fuzz/
# and runs each target for SECONDS, starting from its seed corpus (tests/fuzz/corpus/<target>) and its regression
# inputs (tests/fuzz/regressions/<target>). Prints per target the inputs executed, the rate and the outcome.
# A crash, leak, timeout or out-of-memory input is kept in tests/fuzz/regressions/<target>/ (replayed by every test
# run from then on: fix the code, then commit the input).
#
#   scripts/fuzz.sh [-t SECONDS] [-j PARALLEL] [--merge] [TARGET...]     (default: 60 s each, every target, 1 at a time)
#     --merge  also minimise what the run found into the seed corpus (tests/fuzz/corpus/<target>; keep it small)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

SECONDS_EACH=60
PARALLEL=1
MERGE=0
TARGETS=()
while (($#)); do
  case "$1" in
    -t) SECONDS_EACH="$2"; shift 2 ;;
    -j) PARALLEL="$2"; shift 2 ;;
    --merge) MERGE=1; shift ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) TARGETS+=("$1"); shift ;;
  esac
done

bash scripts/setup.sh
if [[ ! -f build-fuzz/build.ninja ]]; then
  echo "[fuzz] configuring (cmake --preset fuzz)"
  cmake --preset fuzz > /tmp/mocart-fuzz-configure.log 2>&1 || { cat /tmp/mocart-fuzz-configure.log; exit 1; }
fi
echo "[fuzz] building the fuzz targets"
cmake --build --preset fuzz -j2 > build-fuzz/build.log 2>&1 || {
  grep -vE '^\[[0-9]+/[0-9]+\] ' build-fuzz/build.log | tail -40; echo "[fuzz] build FAILED (build-fuzz/build.log)"; exit 1; }

if ((${#TARGETS[@]} == 0)); then
  # The libFuzzer binaries only: the build also holds the unit tests' seed replays (fuzz_replay_*) and the seed maker.
  for f in build-fuzz/bin/fuzz_*; do
    t="$(basename "$f" | sed 's/^fuzz_//')"
    [[ $t == replay_* || $t == make_seeds ]] || TARGETS+=("$t")
  done
fi

run_one() {
  local t="$1" work="build-fuzz/fuzz-work/$t" reg="tests/fuzz/regressions/$t"
  mkdir -p "$work/corpus" "$reg"
  local before; before=$(ls "$reg" | wc -l)
  local dirs=("tests/fuzz/corpus/$t")
  [[ -n "$(ls -A "$reg")" ]] && dirs+=("$reg")
  set +e
  "build-fuzz/bin/fuzz_$t" -max_total_time="$SECONDS_EACH" -print_final_stats=1 -rss_limit_mb=2048 -timeout=10 \
    -artifact_prefix="$reg/" "$work/corpus" "${dirs[@]}" > "$work/log" 2>&1
  local rc=$?
  set -e
  local runs rate cov found
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$work/log" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+' "$work/log" | tail -1 | cut -d' ' -f2)
  found=$(( $(ls "$reg" | wc -l) - before ))
  if [[ $rc == 0 ]]; then
    printf '%-18s %12s %10s %8s  ok\n' "$t" "${runs:-?}" "${rate:-?}" "${cov:-?}"
  else
    printf '%-18s %12s %10s %8s  FOUND (%d new input(s) in %s; log %s)\n' "$t" "${runs:-?}" "${rate:-?}" "${cov:-?}" \
      "$found" "$reg" "$work/log"
    grep -E 'ERROR: |SUMMARY: |fuzz invariant|runtime error' "$work/log" | head -5 | sed 's/^/    /'
  fi
  rmdir "$reg" 2>/dev/null || true  # keep no empty folder
  if [[ $MERGE == 1 ]]; then
    "build-fuzz/bin/fuzz_$t" -merge=1 "tests/fuzz/corpus/$t" "$work/corpus" > "$work/merge.log" 2>&1 || true
  fi
  return $rc
}

echo "[fuzz] ${#TARGETS[@]} target(s), ${SECONDS_EACH} s each, $PARALLEL at a time"
printf '%-18s %12s %10s %8s  %s\n' target inputs "inputs/s" coverage outcome
status=0
pids=()
for t in "${TARGETS[@]}"; do
  if [[ ! -x "build-fuzz/bin/fuzz_$t" ]]; then echo "no such target: $t"; status=1; continue; fi
  run_one "$t" & pids+=($!)
  if ((${#pids[@]} >= PARALLEL)); then wait "${pids[0]}" || status=1; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
[[ $status == 0 ]] && echo "[fuzz] no crash" || echo "[fuzz] FINDINGS: see above; the inputs are regression cases now"
exit $status
