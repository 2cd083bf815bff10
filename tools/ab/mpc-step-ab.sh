#!/usr/bin/env bash
# A/B of the paper's MPC step between a baseline commit and the working tree, in one process:
#   tools/ab/mpc-step-ab.sh <baseline-commit> [passes]
# Builds tools/ab/mpc_step_ab.cpp against the baseline's include/ and bench/ (git archive) and
# against the working tree's with the benchmarks' flags (-O3 -march=native), links both and prints
# per-step median / p99 / max of each version over the S1, S3, S4 closed loops and S3's cold
# steps (passes alternate, so both see the same load). Needs g++, Eigen and Google Benchmark
# (its header only: DoNotOptimize). CANDIDATE_FLAGS adds compiler flags to the candidate's build
# only, e.g. CANDIDATE_FLAGS=-DRLMPC_COMPACT_STORAGE=1 (the Cortex-M storage layout,
# include/rlmpc/core/storage_layout.hpp) against the baseline's default.
set -euo pipefail
cd "$(dirname "$0")/../.."
baseline=${1:?usage: $0 <baseline-commit> [passes]}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git archive "$baseline" include bench | tar -x -C "$work"
mkdir -p "$work/tools/ab"
cp tools/ab/mpc_step_ab.cpp "$work/tools/ab/"
flags=(-O3 -march=native -DNDEBUG -std=c++20 -isystem /usr/include/eigen3 -w)
g++ "${flags[@]}" -Drlmpc=rlmpc_baseline -Drlmpc_bench=rlmpc_bench_baseline -DRUN_NAME=run_baseline \
  -I"$work/include" -c "$work/tools/ab/mpc_step_ab.cpp" -o "$work/baseline.o" &
g++ "${flags[@]}" ${CANDIDATE_FLAGS:-} -DRUN_NAME=run_candidate -Iinclude -c tools/ab/mpc_step_ab.cpp -o "$work/candidate.o"
wait
g++ "${flags[@]}" -DAB_DRIVER tools/ab/mpc_step_ab.cpp "$work/baseline.o" "$work/candidate.o" -lbenchmark -pthread -o "$work/ab"
echo "baseline $(git rev-parse --short "$baseline"), candidate: working tree ($(git rev-parse --short HEAD)$(git diff --quiet -- include bench || echo ', modified'))${CANDIDATE_FLAGS:+ with $CANDIDATE_FLAGS}"
"$work/ab" "${2:-20}"
