#!/usr/bin/env bash
# One set-up path for a fresh Debian 12 machine (run as root, or with sudo available).
# Idempotent: a second run only checks stamps and returns in well under a second.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

APT_PACKAGES=(build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libspdlog-dev libfmt-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  liblz4-dev zlib1g-dev  # the logs' chunks (files/log_chunk.hpp)
  default-jdk-headless iproute2 util-linux python3 python3-venv unzip
  supervisor nftables)  # supervisor: mocart-cart (docs/cart.md); nftables: the cart test's packet loss where tc netem is absent
APT_PACKAGES+=(
  clang-14 libclang-rt-14-dev clang-format-14)  # clang-14 + libclang_rt.fuzzer: the fuzz preset (docs/fuzzing.md)
APT_PACKAGES+=(tmux)  # tmux: mocart-top's test runs it in a pseudo-terminal (tests/integration/top.sh)
APT_PACKAGES+=(chromium)  # chromium: mocart-view's page in a real browser, headless (tests/integration/view.sh, the
                          # main job's screenshot), driven by the venv's Playwright (never its own browser download)
STAMP_APT=".venv/.apt-done"
STAMP_PIP=".venv/.pip-done"

need_apt=0
if [[ ! -f "$STAMP_APT" ]] || [[ "$STAMP_APT" -ot "scripts/setup.sh" ]]; then need_apt=1; fi
if [[ $need_apt == 1 ]]; then
  missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if (( ${#missing[@]} )); then
    echo "[setup] installing apt packages: ${missing[*]}"
    SUDO=""; [[ $(id -u) != 0 ]] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
fi

if [[ ! -x .venv/bin/python ]]; then
  echo "[setup] creating project venv in .venv"
  python3 -m venv .venv
fi
if [[ ! -f "$STAMP_PIP" ]] || [[ "$STAMP_PIP" -ot "scripts/requirements.txt" ]] || [[ "$STAMP_PIP" -ot "scripts/constraints.txt" ]]; then
  echo "[setup] installing pinned Python packages (scripts/requirements.txt, versions in scripts/constraints.txt)"
  .venv/bin/pip install -q --disable-pip-version-check -r scripts/requirements.txt -c scripts/constraints.txt
  touch "$STAMP_PIP"
fi
[[ $need_apt == 1 ]] && touch "$STAMP_APT"
exit 0
