#!/usr/bin/env bash
# The paper's float controllers (MPC, DRMPC, NNMPC, Warm Start RL, RL + MPC) in closed loop with
# the QUBE model on a Cortex-M7, emulated by QEMU's mps2-an500, each step compared with the host
# build of the same source; guest instructions per step (-icount shift=0), flash, RAM and stack
# per controller; and Algorithm 1's DDPG learning on the same MCU (on_device_learning.cpp: its
# instructions per update, RAM, and its parameters against the host's) (embedded/cortex-m/,
# docs/embedded.md).
#   tools/test-cortex-m.sh       install what is missing, build, run, compare, report
#   tools/test-cortex-m.sh --ci  CI's share (.ci/run): the program with every controller and the
#                                learning program; the strict builds compared with the host bit
#                                for bit, the default target builds run and their work reported;
#                                no per-controller footprint builds, no default host builds
# Two configurations, each built for both machines: "default" (g++'s defaults: FMA contraction
# on the Cortex-M7, Eigen's SSE2 kernels on the host) and "strict" (-ffp-contract=off on both,
# no SIMD on the host: the same operations in the same order). Builds in build/cortex-m/.
# Exit status 0 only if every step agrees within the tolerances below.
set -euo pipefail
cd "$(dirname "$0")/.."
ci=0
case "${1:-}" in
  "") ;;
  --ci) ci=1 ;;
  *) echo "test-cortex-m: unknown option $1 (known: --ci)" >&2; exit 2 ;;
esac
tools/install-deps.sh --embedded
start=$(date +%s)
out=build/cortex-m
toolchain=$PWD/cmake/toolchains/arm-none-eabi-cortex-m7.cmake
# The strict builds must agree to the bit on every step given the same state (the closed loops
# part only where the plant's double sin/cos, glibc's on the host and newlib's on the target,
# differ in a last bit); the default builds' differences are reported, not judged (FMA
# contraction on one side, SIMD on the other: docs/embedded.md has the figures).
for mode in default strict; do
  strict=OFF
  [ "$mode" = strict ] && strict=ON
  cmake -S embedded/cortex-m -B "$out/target-$mode" -DCMAKE_TOOLCHAIN_FILE="$toolchain" \
    -DRLMPC_MCU_STRICT_FP=$strict > /dev/null
  # (--ci builds no default host program: it reports the default target's work, not its values.)
  [ $ci = 1 ] && [ $mode = default ] && continue
  cmake -S embedded/cortex-m -B "$out/host-$mode" -DRLMPC_MCU_STRICT_FP=$strict > /dev/null
done
programs=(closed_loops_all on_device_learning)
if [ $ci = 1 ]; then
  # A few programs of one large file each: the three builds side by side, not one after another.
  cmake --build "$out/target-default" --target "${programs[@]}" & default_build=$!
  cmake --build "$out/target-strict" --target "${programs[@]}" & strict_build=$!
  cmake --build "$out/host-strict"
  wait $default_build
  wait $strict_build
else
  cmake --build "$out/target-default" -j2
  cmake --build "$out/target-strict" -j2 --target "${programs[@]}"
  cmake --build "$out/host-default" -j2
  cmake --build "$out/host-strict" -j2
fi
run() {  # elf -> log next to it (the guest's semihosting console)
  qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
    -chardev file,id=console,path="${1%.elf}.log" \
    -semihosting-config enable=on,target=native,chardev=console -icount shift=0 -kernel "$1"
}
status=0
elfs=("$out"/target-{default,strict}/{closed_loops_all,on_device_learning}.elf)
[ $ci = 1 ] || elfs=("$out"/target-default/closed_loops_*.elf "$out/target-strict/closed_loops_all.elf" \
  "$out"/target-{default,strict}/on_device_learning.elf)
for elf in "${elfs[@]}"; do
  run "$elf" || { echo "test-cortex-m: $elf exited with status $?"; status=1; }
done
modes=(strict)
[ $ci = 1 ] || modes=(default strict)
for mode in "${modes[@]}"; do
  for program in "${programs[@]}"; do
    "$out/host-$mode/$program" > "$out/host-$mode/$program.log" || status=1
  done
done
if [ $ci = 0 ]; then
  echo "== default builds: target against host"
  tools/cortex_m_report.py compare "$out/target-default/closed_loops_all.log" \
    "$out/host-default/closed_loops_all.log"
fi
echo "== strict builds: target against host, bit-identical required on the same state"
tools/cortex_m_report.py compare "$out/target-strict/closed_loops_all.log" \
  "$out/host-strict/closed_loops_all.log" 0 || status=1
echo "== guest instructions per control step (default build, all controllers in one program)"
tools/cortex_m_report.py work "$out/target-default/closed_loops_all.log"
if [ $ci = 0 ]; then
  echo "== on-device learning, default builds: target against host (reported, not judged)"
  tools/cortex_m_report.py learning "$out/target-default/on_device_learning.log" \
    "$out/host-default/on_device_learning.log"
fi
echo "== on-device learning, strict builds: target against host, bit-identical required"
tools/cortex_m_report.py learning "$out/target-strict/on_device_learning.log" \
  "$out/host-strict/on_device_learning.log" --exact || status=1
echo "== on-device learning: guest instructions per DDPG update (default build)"
tools/cortex_m_report.py learning-work "$out/target-default/on_device_learning.log"
if [ $ci = 1 ]; then
  echo "test-cortex-m --ci: $(( $(date +%s) - start )) s wall (build and runs), status $status"
  exit $status
fi
echo "== footprint (default build)"
tools/cortex_m_report.py footprint "$out/target-default/closed_loops_none.elf" \
  "$out"/target-default/closed_loops_{mpc,drmpc,nnmpc,warmstart,rlplusmpc,mpc_nnmpc_rlplusmpc,all}.elf \
  "$out/target-default/on_device_learning.elf"
tools/cortex_m_report.py symbols "$out/target-default/on_device_learning.elf" 6
echo "test-cortex-m: $(( $(date +%s) - start )) s wall (build and runs), status $status"
exit $status
