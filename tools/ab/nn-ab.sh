#!/usr/bin/env bash
# A/B of the network kernels (single-sample forward, batch critic, DDPG update) between a
# baseline commit and the working tree, in one process (issue 20):
#   tools/ab/nn-ab.sh <baseline-commit> [rounds] [case filter, a substring of the case name]
# Builds tools/ab/nn_ab.cpp against the baseline's include/ (git archive) and against the working
# tree's include/ with the benchmarks' flags (-O3 -march=native), links both and prints, per case,
# the median over the rounds of each version, its share of this process's FMA peak and the median
# of the per-round ratios (rounds alternate the order of the versions; the load average is
# printed before and after). Needs g++, Eigen and Google Benchmark (its header: fma_peak.hpp).
set -euo pipefail
cd "$(dirname "$0")/../.."
baseline=${1:?usage: $0 <baseline-commit> [rounds] [case filter]}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
baseline_rev=$(git rev-parse --short "$baseline")  # now: the name could move while compiling (HEAD)
git archive "$baseline" include | tar -x -C "$work"
flags=(-O3 -march=native -DNDEBUG -std=c++20 -isystem /usr/include/eigen3 -w)
g++ "${flags[@]}" -Drlmpc=rlmpc_baseline -Drlmpc_bench=rlmpc_bench_baseline -DRUN_NAME=run_baseline -DHASH_NAME=hash_baseline \
  -I"$work/include" -c tools/ab/nn_ab.cpp -o "$work/baseline.o" &
g++ "${flags[@]}" -DRUN_NAME=run_candidate -DHASH_NAME=hash_candidate -Iinclude -c tools/ab/nn_ab.cpp -o "$work/candidate.o"
wait
g++ "${flags[@]}" -DAB_DRIVER -Iinclude tools/ab/nn_ab.cpp "$work/baseline.o" "$work/candidate.o" -lbenchmark -pthread -o "$work/ab"
echo "baseline $baseline_rev, candidate: working tree ($(git rev-parse --short HEAD)$(git diff --quiet -- include || echo ', modified')); $(lscpu | sed -n 's/^Model name: *//p'), g++ $(g++ -dumpversion) -O3 -march=native"
"$work/ab" "${2:-15}" "${3:-}"
