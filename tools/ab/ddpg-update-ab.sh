#!/usr/bin/env bash
# A/B of the DDPG update between a baseline commit and the working tree, in one process:
#   tools/ab/ddpg-update-ab.sh <baseline-commit>
# Builds tools/ab/ddpg_update_ab.cpp against the baseline's include/ (git archive) and against
# the working tree's include/ with the same flags as the benchmarks (-O3 -march=native), links
# both and prints the mean update time of each version and the ratio (chunks alternate, so both
# see the same load). Needs the packages of tools/install-deps.sh (g++, Eigen).
set -euo pipefail
cd "$(dirname "$0")/../.."
baseline=${1:?usage: $0 <baseline-commit>}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git archive "$baseline" include | tar -x -C "$work"
flags=(-O3 -march=native -DNDEBUG -std=c++20 -isystem /usr/include/eigen3 -w)
g++ "${flags[@]}" -Drlmpc=rlmpc_baseline -DRUN_NAME=run_baseline -I"$work/include" \
  -c tools/ab/ddpg_update_ab.cpp -o "$work/baseline.o" &
g++ "${flags[@]}" -DRUN_NAME=run_candidate -Iinclude -c tools/ab/ddpg_update_ab.cpp -o "$work/candidate.o"
wait
g++ "${flags[@]}" -DAB_DRIVER tools/ab/ddpg_update_ab.cpp "$work/baseline.o" "$work/candidate.o" -o "$work/ab"
echo "baseline $(git rev-parse --short "$baseline"), candidate: working tree ($(git rev-parse --short HEAD)$(git diff --quiet -- include || echo ', modified'))"
"$work/ab"
