#!/usr/bin/env python3
"""The rlmpc / libtorch table of docs/benchmarks.md from bench_torch's JSON output.

Run bench_torch with repetitions (and their aggregates) and JSON output, then
    tools/bench_torch_table.py out.json [more.json ...]
Each row pairs <row>/rlmpc with <row>/libtorch of the SAME file (one process): median CPU times,
their ratio and each one's share of that process's float FMA peak. The BLAS libtorch loaded and
the load average come from the file's context (bench/bench_torch.cpp writes the BLAS there).
"""
import json
import re
import sys

UNIT = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}  # to microseconds


def medians(benchmarks):
    """{run name: (CPU time in us, peak share)} of the median aggregates (or of single runs)."""
    out = {}
    for b in benchmarks:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b["run_name"].removesuffix("/process_time")  # MeasureProcessCPUTime's suffix
        out[name] = (b["cpu_time"] * UNIT[b["time_unit"]], b.get("peak_share", float("nan")))
    return out


def table(path):
    with open(path) as f:
        data = json.load(f)
    context = data["context"]
    rows = medians(data["benchmarks"])
    load = ", ".join(f"{x:.1f}" for x in context.get("load_avg", []))
    print(f"{path}: libtorch BLAS {context.get('libtorch_blas', '?')} "
          f"(OpenBLAS: {context.get('openblas', '?')}), load average {load}")
    print("| work | rlmpc [us] | libtorch [us] | rlmpc / libtorch | rlmpc peak share | libtorch peak share |")
    print("|---|---|---|---|---|---|")
    # The forward first, then the updates by critic and batch (numbers compared as numbers).
    order = sorted((n[: -len("/rlmpc")] for n in rows if n.endswith("/rlmpc")),
                   key=lambda r: (r.startswith("DdpgUpdate"), [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", r)]))
    for row in order:
        ours, our_share = rows[row + "/rlmpc"]
        theirs, their_share = rows.get(row + "/libtorch", (float("nan"), float("nan")))
        faster = theirs / ours
        print(f"| {row} | {ours:.3g} | {theirs:.3g} | {ours / theirs:.3g} (x{faster:.{1 if faster < 10 else 0}f}) | "
              f"{100 * our_share:.1f} % | {100 * their_share:.2f} % |")
    print()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for p in sys.argv[1:]:
        table(p)
