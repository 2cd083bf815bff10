#!/usr/bin/env bash
# Instructions the QP solver executes inside the paper's MPC over the S3 and S4 closed loops
# (docs/qp.md, "Speed of the solver steps"):
#   tools/ab/qp-callgrind.sh [commit]     (default: the working tree)
# Builds tools/ab/qp_callgrind.cpp against that version's include/ with -O3 -march=x86-64-v3
# (valgrind does not emulate AVX-512) and prints callgrind's instruction count inside
# ActiveSetSolver::solve_impl for the warm and the cold replay, with the number of solver calls.
# Needs valgrind (apt-get install valgrind), g++, Eigen and Google Benchmark's headers.
set -euo pipefail
cd "$(dirname "$0")/../.."
command -v valgrind >/dev/null || { echo "qp-callgrind: needs valgrind (apt-get install valgrind)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
include=include
if [ $# -ge 1 ]; then
  git archive "$1" include | tar -x -C "$work"
  include=$work/include
fi
g++ -O3 -march=x86-64-v3 -g -DNDEBUG -std=c++20 -w -isystem /usr/include/eigen3 -I"$include" -Ibench \
  tools/ab/qp_callgrind.cpp -lbenchmark -pthread -o "$work/driver"
for mode in 0 1; do
  echo "--- $([ $mode = 0 ] && echo warm || echo cold) replay"
  valgrind --tool=callgrind --toggle-collect='*ActiveSetSolver*solve_impl*' --dump-instr=no \
    --callgrind-out-file="$work/cg.$mode" "$work/driver" $mode 2>&1 | grep -E "refs|solver calls"
done
