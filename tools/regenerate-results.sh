#!/usr/bin/env bash
# Regenerates the results report: builds the examples and benchmarks in release mode, runs them
# with their full settings and fixed seeds, and writes docs/results.md and docs/img/*.png.
#
#   tools/regenerate-results.sh            full run (minutes); rewrites docs/results.md, docs/img/
#   tools/regenerate-results.sh --short    CI mode: short runs, output under build/results-short/
#                                          only; docs/ is not touched and nothing is committed
#   tools/regenerate-results.sh --quick    as full, but RL trained 10 + 100 episodes on 2 seeds
#                                          (minutes instead of the full run's ~15 min)
#   --no-build                             use the binaries already in build/release
#   --quiet                                no per-episode/epoch progress lines from the examples
#   --install-deps                         only install what the report needs (.ci/run does it
#                                          early, in the background) and exit
set -euo pipefail
cd "$(dirname "$0")/.."
mode=full
quiet=()
build=yes
for arg in "$@"; do
  case "$arg" in
    --short) mode=short ;;
    --quick) mode=quick ;;
    --quiet) quiet=(--quiet) ;;
    --no-build) build=no ;;
    --install-deps) mode=deps ;;
    *) echo "usage: $0 [--short | --quick] [--no-build] [--quiet] | --install-deps"; exit 2 ;;
  esac
done

tools/install-deps.sh python3-matplotlib
[ "$mode" = deps ] && exit 0
if [ "$build" = yes ]; then
  cmake --preset release >/dev/null
  cmake --build --preset release
fi

if [ "$mode" != short ]; then
  out=build/results
  img=docs/img
  report=docs/results.md
  rl_args=(--evaluate --full --seeds 5)
  [ "$mode" = quick ] && rl_args=(--evaluate --episodes 100 --pretrain 10 --seeds 2)
  bench_args=(--benchmark_repetitions=5 --benchmark_report_aggregates_only=true)
else
  out=build/results-short
  img=$out/img
  report=$out/results.md
  rl_args=(--evaluate --episodes 2 --pretrain 1 --seeds 1)
  bench_args=(--benchmark_min_time=0.001)
fi
rm -rf "$out"
mkdir -p "$out" "$img"
bin=${RLMPC_BUILD_DIR:-build/release}  # --no-build with another build tree: RLMPC_BUILD_DIR=...
ex=$bin/examples
bench=$bin/bench

run() {  # run <log name> <allowed exit codes> <command...>: keeps the output for the report
  local name=$1 allowed=$2
  shift 2
  echo "+ $*"
  local t0 rc
  t0=$(date +%s)
  set +e
  "$@" | tee "$out/$name.txt"
  rc=${PIPESTATUS[0]}
  set -e
  echo "  (exit $rc, $(( $(date +%s) - t0 )) s)"
  [[ " $allowed " == *" $rc "* ]] || { echo "$name failed with exit code $rc"; exit 1; }
  echo "$rc" >"$out/$name.rc"
}

run pendulum_compare 0 "$ex/pendulum_compare" --out "$out"
run reference_downsampling 0 "$ex/reference_downsampling" --out "$out"
# train_rlmpc exits 1 when a training run ended in a safety fault: a result to report, not a
# pipeline failure.
run train_rlmpc "0 1" "$ex/train_rlmpc" "${rl_args[@]}" "${quiet[@]}" --out "$out"
run bench_control 0 "$bench/bench_control" "${bench_args[@]}" \
  --benchmark_out="$out/bench_control.json" --benchmark_out_format=json

machine="$(lscpu | sed -n 's/^Model name: *//p' | head -n1), $(nproc) cores"
date_utc=$(date -u +%Y-%m-%d)
commit=$(git rev-parse --short HEAD)
stamp="rlmpc $commit, $machine, g++ -O3 -march=native, $date_utc"

tracking_policies='[["MPC", "mpc"], ["DRMPC", "drmpc"]'
[ -f "$out/nonlinear_sin_t_nnmpc.csv" ] && tracking_policies+=', ["NNMPC", "nnmpc"]'
tracking_policies+=']'
cat >"$out/plots.json" <<JSON
{
  "tracking": {"prefix": "nonlinear_sin_t_", "policies": $tracking_policies,
               "title": "sin(t) from x = 0, nominal nonlinear plant"},
  "lab": {"prefix": "trajectory_",
          "policies": [["MPC", "mpc_1.0sin"], ["Offset-free MPC", "offsetfree_1.0sin"], ["NNMPC", "nnmpc_1.0sin"],
                       ["Warm Start RL", "warm_1.0sin"], ["RL + MPC", "plus_1.0sin"]],
          "title": "sin(t) on the simulated lab plant, 7-14 s", "t_from": 7.0},
  "training": [["Warm Start RL", "rlmpc_warm_seed*_returns.csv"],
               ["RL + MPC", "rlmpc_plus_seed*_returns.csv"]],
  "latency": [
    ["MPC fast path (no QP solve, double)", "bench_control.json", "TableIV/MPC/fast_path/double", null,
     {"time": "median_us", "p99": "p99_us", "floor_multiple": "x_floor_median"}],
    ["MPC constrained step (QP solve, double)", "bench_control.json", "TableIV/MPC/constrained/double", 220.2,
     {"time": "median_us", "p99": "p99_us", "floor_multiple": "x_floor_median"}],
    ["NNMPC", "bench_control.json", "TableIV/NNMPC/latency", 0.0838],
    ["Warm Start RL", "bench_control.json", "TableIV/WarmStartRL/latency", 0.0850],
    ["RL + MPC", "bench_control.json", "TableIV/RLplusMPC/latency", 0.2513],
    ["DDPG update (batch 64, critic 2x128)", "bench_control.json", "TableIV/DDPGupdate/critic_2x128/batch_64", null],
    ["DDPG update (batch 64, critic 1x128)", "bench_control.json", "TableIV/DDPGupdate/critic_1x128/batch_64", null],
    ["DDPG update (batch 128, critic 2x128)", "bench_control.json", "TableIV/DDPGupdate/critic_2x128/batch_128", null],
    ["DDPG update (batch 128, critic 1x128)", "bench_control.json", "TableIV/DDPGupdate/critic_1x128/batch_128", null]
  ],
  "calibration": [["bench_control.json", "Calibration/FmaPeak/float"],
                  ["bench_control.json", "Calibration/FmaPeak/double"]]
}
JSON
/usr/bin/python3 tools/plot_results.py --results "$out" --img "$img" --config "$out/plots.json" \
  --stamp "$stamp"

# The report: the examples' own tables verbatim, the plots, and how they were made.
rel_img=img
[ "$mode" = short ] && rel_img=img
{
  echo "# Results"
  echo
  echo "Generated by \`tools/regenerate-results.sh\` ($mode mode) on $date_utc, commit $commit,"
  echo "on $machine (Debian 12, g++ 12, \`-O3 -march=native\`). Every number below is printed by"
  echo "the example or benchmark named above it; rerun the script to reproduce them: bit for bit with the"
  echo "same binary, to the amounts in [reproducibility.md](reproducibility.md) on another build or CPU."
  echo
  echo "## Table II analog: MPC, DRMPC, NNMPC on the nominal plant"
  echo
  echo "\`build/release/examples/pendulum_compare --out build/results\`"
  echo
  echo '```'
  cat "$out/pendulum_compare.txt"
  echo '```'
  echo
  echo "![MPC, DRMPC and NNMPC tracking sin(t)]($rel_img/tracking_sin_t.png)"
  echo
  echo "## Reference downsampling (the paper's Figure 3)"
  echo
  echo '```'
  cat "$out/reference_downsampling.txt"
  echo '```'
  echo
  echo "![downsampling]($rel_img/downsampling.png)"
  echo
  echo "## Table III analog: MPC, offset-free MPC, NNMPC, Warm Start RL, RL + MPC on the simulated lab plant"
  echo
  echo "\`build/release/examples/train_rlmpc ${rl_args[*]} --out build/results\`"
  echo
  echo '```'
  cat "$out/train_rlmpc.txt"
  echo '```'
  if [ "$(cat "$out/train_rlmpc.rc")" != 0 ]; then
    echo
    echo "At least one training run above ended in a safety fault: after a soft-constraint violation"
    echo "the plant reached a hard limit, and the supervisor commanded 0 V and stopped the run."
    echo "Its actor is evaluated as it was at that moment. See docs/rlmpc.md."
  fi
  echo
  echo "![lab plant tracking]($rel_img/lab_sin_t.png)"
  echo
  echo "![training returns]($rel_img/training_returns.png)"
  echo
  echo "## Table IV analog: latency per control step"
  echo
  echo "\`build/release/bench/bench_control ${bench_args[*]}\` (median of the repetitions; the"
  echo "MPC's fast-path and constrained steps are shown apart, each with its p99)"
  echo
  cat "$out/latency_table.md"
  echo
  echo "![latency]($rel_img/latency.png)"
} >"$report"
echo "wrote $report and the plots in $img"
