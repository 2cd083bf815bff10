#!/usr/bin/env bash
# Installs what rlmpc needs on Debian 12 (run as root), skipping packages already present:
# a C++20 compiler, CMake, pkg-config, Eigen, GoogleTest, Google Benchmark and CLI11 (header-only, the
# examples' command lines; the library itself needs only Eigen). Pass extra package names as
# arguments (tools/regenerate-results.sh passes its plotting package this way); --sanitizer
# adds clang and its sanitizer runtimes, which the sanitize presets build with (CI's
# sanitizer build; docs/architecture.md, "Build time"); --embedded adds the bare-metal Arm
# toolchain (GCC, newlib, its libstdc++) and qemu-system-arm, which tools/test-cortex-m.sh
# builds and runs the Cortex-M closed loops with (docs/embedded.md); --aarch64 adds the 64-bit
# ARM Linux cross compiler, qemu-user and GoogleTest's sources, which tools/test-aarch64.sh
# cross-builds and runs the numerical suites with; --torch adds libtorch-dev,
# only for the optional side-by-side benchmark bench_torch (-DRLMPC_BENCH_TORCH=ON,
# docs/benchmarks.md), and --torch-openblas also OpenBLAS, which the alternatives system then
# gives libtorch as its BLAS instead of the reference one (docs/benchmarks.md measures both).
set -euo pipefail
extra=()
for a in "$@"; do
  case "$a" in
    --sanitizer) extra+=(clang libclang-rt-dev) ;;
    --embedded) extra+=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
                        qemu-system-arm) ;;
    --aarch64) extra+=(googletest g++-aarch64-linux-gnu qemu-user) ;;
    --torch) extra+=(libtorch-dev) ;;
    --torch-openblas) extra+=(libtorch-dev libopenblas0-pthread) ;;
    -*) echo "install-deps: unknown option $a (known: --sanitizer, --embedded, --aarch64, --torch, --torch-openblas)" >&2; exit 2 ;;
    *) extra+=("$a") ;;
  esac
done
packages=(g++ cmake make pkg-config libeigen3-dev libgtest-dev libbenchmark-dev libcli11-dev "${extra[@]}")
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
