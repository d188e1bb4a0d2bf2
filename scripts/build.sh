#!/usr/bin/env bash
# Set-up (idempotent) and an incremental build into build/ with the default preset.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
if [[ ! -f build/build.ninja ]]; then
  echo "[build] configuring (cmake --preset default)"
  cmake --preset default > build.configure.log 2>&1 || { cat build.configure.log; exit 1; }
  mv build.configure.log build/configure.log
fi
source scripts/progress.sh
echo "[build] building"
# ninja's [n/N] as a progress line (one redrawn line on a terminal, a line every 10 s otherwise); the whole output
# in build/build.log.
rc=0
progress_build build build/build.log cmake --build build -j"$(nproc)" || rc=$?
if [[ $rc != 0 ]]; then grep -vE '^\[[0-9]+/[0-9]+\] ' build/build.log; echo "[build] FAILED (full log: build/build.log)"; exit "$rc"; fi
