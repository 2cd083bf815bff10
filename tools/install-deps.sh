#!/usr/bin/env bash
# Installs what rlmpc needs on Debian 12 (run as root), skipping packages already present:
# a C++20 compiler, CMake, pkg-config, Eigen, GoogleTest, Google Benchmark and CLI11 (header-only, the
# examples' command lines; the library itself needs only Eigen). Pass extra package names as
# arguments (tools/regenerate-results.sh passes its plotting package this way).
set -euo pipefail
packages=(g++ cmake make pkg-config libeigen3-dev libgtest-dev libbenchmark-dev libcli11-dev "$@")
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all of ${packages[*]} already installed"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
