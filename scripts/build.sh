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
echo "[build] building"
cmake --build build -j"$(nproc)" 2>&1 | grep -vE '^\[[0-9]+/[0-9]+\] ' || true
test "${PIPESTATUS[0]}" -eq 0
