#!/usr/bin/python3
"""Draws the result figures from the CSV files the examples write, and the latency chart from
Google Benchmark JSON. Called by tools/regenerate-results.sh; needs Debian's python3-matplotlib.

  plot_results.py --results DIR --img DIR [--stamp "machine, date"]

Every figure it cannot draw because an input is missing is an error (exit 1): the pipeline
must not silently publish fewer plots than it claims.
"""
import argparse
import csv
import json
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path} is empty")
    return rows


# Every closed-loop CSV is eval/csv_log.hpp's: columns t, x1.., u1.., reference, status.
def column(rows, name):
    if name in rows[0]:
        return [float(r[name]) if r[name] != "" else math.nan for r in rows]
    raise KeyError(f"no column {name} in CSV (has {', '.join(rows[0])})")


def stamp_figure(fig, stamp):
    if stamp:
        fig.text(0.99, 0.005, stamp, ha="right", va="bottom", fontsize=7, color="0.4")


def tracking_figure(results, img, stamp, prefix, policies, title, out_name, t_from=None):
    """Arm angle with its reference, and the differences the tables are about: each policy's
    tracking error, its arm angle and voltage minus the first policy's (the MPC's), and the
    voltage. The controllers' arm angles often lie within a few mrad of each other, so the
    first panel alone cannot show them apart."""
    fig, axes = plt.subplots(5, 1, figsize=(8, 11), sharex=True)
    first = None
    for index, (label, file) in enumerate(policies):
        rows = read_csv(results / f"{prefix}{file}.csv")
        t = column(rows, "t")
        keep = [i for i, v in enumerate(t) if t_from is None or v >= t_from - 1e-9]
        t = [t[i] for i in keep]
        pick = lambda name: [column(rows, name)[i] for i in keep]  # noqa: E731
        reference, x1, u = pick("reference"), pick("x1"), pick("u1")
        colour = f"C{index}"
        if first is None:
            axes[0].plot(t, reference, "k--", lw=1.2, label="reference")
            first = (label, x1, u)
        axes[0].plot(t, x1, lw=1.2, color=colour, label=label)
        axes[1].plot(t, [a - r for a, r in zip(x1, reference)], lw=1.0, color=colour, label=label)
        axes[3].plot(t, u, lw=1.0, color=colour, label=label)
        if index > 0 and len(x1) == len(first[1]):
            name = f"{label} - {first[0]}"
            axes[2].plot(t, [1e3 * (a - b) for a, b in zip(x1, first[1])], lw=1.0, color=colour,
                         label=name)
            axes[4].plot(t, [a - b for a, b in zip(u, first[2])], lw=1.0, color=colour, label=name)
    axes[0].set_ylabel("arm angle theta [rad]")
    axes[1].set_ylabel("theta - reference [rad]")
    axes[2].set_ylabel(f"theta - theta_{first[0]} [mrad]")
    axes[3].set_ylabel("voltage u [V]")
    axes[4].set_ylabel(f"u - u_{first[0]} [V]")
    axes[4].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    fig.suptitle(title)
    stamp_figure(fig, stamp)
    fig.tight_layout()
    fig.savefig(img / out_name, dpi=110)
    plt.close(fig)


def downsampling_figure(results, img, stamp):
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, name, title in zip(axes, ("sine", "square"),
                               ("(a) sine, period 0.4 pi s, amplitude 1",
                                "(b) square wave, period 0.4 pi s, amplitude 0.5")):
        rows = read_csv(results / f"downsampling_{name}.csv")
        t = column(rows, "t")
        ax.plot(t, column(rows, "reference"), "k-", lw=1.5, label="horizon reference W")
        ax.plot(t, column(rows, "linear"), "C0--", lw=1.2, label="regenerated W_ext (linear)")
        ax.plot(t, column(rows, "cubic"), "C2:", lw=1.2, label="regenerated (cubic)")
        ax.plot(t, column(rows, "kept"), "o", color="C3", ms=6, label="kept points C")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    stamp_figure(fig, stamp)
    fig.tight_layout()
    fig.savefig(img / "downsampling.png", dpi=110)
    plt.close(fig)


def moving_mean(values, window):
    return [sum(values[max(0, i - window + 1):i + 1]) / len(values[max(0, i - window + 1):i + 1])
            for i in range(len(values))]


def training_figure(results, img, stamp, runs):
    """runs: list of (label, glob of the seeds' returns CSVs). Per architecture: the mean over
    seeds of each seed's 10-episode moving mean of the return, with the band from the lowest to
    the highest seed, for the critic pre-training on the model (negative episodes) and the
    training on the lab plant (from 0)."""
    fig, axes = plt.subplots(1, len(runs), figsize=(5 * len(runs), 3.8), squeeze=False)
    window = 10
    for ax, (label, pattern) in zip(axes[0], runs):
        files = sorted(results.glob(pattern))
        if not files:
            raise ValueError(f"no returns file matches {pattern}")
        seeds = [read_csv(f) for f in files]
        sim_length = min(len([r for r in rows if r.get("phase") == "sim"]) for rows in seeds)
        for phase, colour, name in (("sim", "C7", "model (critic pre-training)"),
                                    ("lab", "C0", "lab plant")):
            curves = []
            for rows in seeds:
                part = [r for r in rows if r.get("phase", "lab") == phase]
                curves.append(moving_mean(column(part, "return"), window))
            length = min(len(c) for c in curves)
            if length == 0:
                continue
            offset = -sim_length if phase == "sim" else 0
            episodes = [e + offset for e in range(length)]
            mean = [sum(c[e] for c in curves) / len(curves) for e in range(length)]
            low = [min(c[e] for c in curves) for e in range(length)]
            high = [max(c[e] for c in curves) for e in range(length)]
            ax.fill_between(episodes, low, high, color=colour, alpha=0.25,
                            label=f"{name}: lowest to highest seed")
            ax.plot(episodes, mean, "-", lw=1.5, color="C3" if phase == "sim" else "C1",
                    label=f"{name}: mean over {len(curves)} seeds")
        if sim_length:
            ax.axvline(0, color="0.3", lw=0.8, ls=":")
        ax.set_title(f"{label} (return: {window}-episode moving mean)", fontsize=10)
        ax.set_xlabel("episode (lab plant from 0)")
        ax.set_ylabel("return")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    stamp_figure(fig, stamp)
    fig.tight_layout()
    fig.savefig(img / "training_returns.png", dpi=110)
    plt.close(fig)


def median_benchmark(results, file, name):
    """The median aggregate (or the single run) of benchmark `name` in Google Benchmark JSON;
    None if the file has no such benchmark."""
    data = json.loads((results / file).read_text())
    match = [b for b in data["benchmarks"]
             if b["name"].startswith(name) and b.get("aggregate_name", "median") == "median"]
    return match[0] if match else None


def latency_figure(results, img, stamp, picks):
    """picks: list of (label, json file, benchmark name, paper figure in us or None[, options]).
    Without options the time is the benchmark's CPU time (robust to a shared machine) and its
    share of the FMA peak the "peak_share" counter (FLOP / (CPU time x peak), bench/flop_count.hpp).
    options (for the per-step distributions of UseManualTime benchmarks such as the MPC's):
    {"time": counter of the median [us], "p99": counter of the p99 [us],
     "floor_multiple": counter of the median step's time / its FLOP floor (share = 1 / it)}.
    Returns rows (label, median us, paper us, p99 us or None, FLOP or None, share or None)."""
    rows = []
    for pick in picks:
        label, file, name, paper_us = pick[:4]
        options = pick[4] if len(pick) > 4 else {}
        b = median_benchmark(results, file, name)
        if b is None:
            raise ValueError(f"benchmark {name} not found in {file}")
        if "time" in options:
            us = b[options["time"]]
        else:
            scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3}[b["time_unit"]]
            us = b["cpu_time"] * scale
        p99 = b.get(options["p99"]) if "p99" in options else None
        if "floor_multiple" in options:
            multiple = b.get(options["floor_multiple"])
            share = 1.0 / multiple if multiple else None
        else:
            share = b.get("peak_share")
        rows.append((label, us, paper_us, p99, b.get("FLOP"), share))
    labels = [r[0] for r in rows]
    ours = [r[1] for r in rows]
    paper = [r[2] for r in rows]
    fig, ax = plt.subplots(figsize=(max(8, 1.3 * len(labels)), 4.5))
    x = range(len(labels))
    ax.bar([i - 0.2 for i in x], ours, 0.4, label="rlmpc (this machine), median")
    tails = [(i - 0.2, r[3]) for i, r in zip(x, rows) if r[3] is not None]
    if tails:
        ax.plot([t[0] for t in tails], [t[1] for t in tails], "k_", markersize=14, label="rlmpc p99")
    ax.bar([i + 0.2 for i in x], [p if p is not None else 0 for p in paper], 0.4,
           label="paper (Table IV)")
    ax.set_yscale("log")
    ax.set_xticks(list(x))
    ax.set_xticklabels([label.replace(" (", "\n(").replace(", ", ",\n") for label in labels], fontsize=7)
    ax.set_ylabel("time per call [us] (log)")
    tops = ours + [p for p in paper if p is not None] + [t[1] for t in tails]
    ax.set_ylim(top=max(tops) * 30)  # room for the legend
    ax.grid(alpha=0.3, axis="y")
    ax.legend(loc="upper left", fontsize=8)
    stamp_figure(fig, stamp)
    fig.tight_layout(rect=(0, 0.03, 1, 1))  # the stamp below the three-line labels
    fig.savefig(img / "latency.png", dpi=110)
    plt.close(fig)
    return rows


def latency_table(results, rows, calibrations):
    """The Table IV markdown: each row's median and p99, FLOP count, share of the FMA peak."""
    def num(v, fmt):
        return format(v, fmt) if v is not None else "-"
    out = ["| step | rlmpc median [us] | p99 [us] | FLOP | share of the FMA peak | paper [us] |",
           "|---|---|---|---|---|---|"]
    for label, us, paper, p99, flop, share in rows:
        share_text = f"{100 * share:.1f} %" if share is not None else "-"
        out.append(f"| {label} | {us:.4g} | {num(p99, '.4g')} | {num(flop, '.4g')} | {share_text} | "
                   f"{paper if paper is not None else '-'} |")
    out.append("")
    out.append("Median: the CPU time of one call (median of the repetitions); for the two MPC rows, the "
               "median over all their steps in 1000-step closed loops of the square reference (S3), "
               "each step timed on its own, and p99 over the same steps. The fast path is a step whose "
               "unconstrained plan is feasible (no QP solve, 0 iterations); the constrained step calls "
               "the QP solver (the paper's 220 us is a QP solve). FLOP: the multiply-add work of one "
               "call from the problem and network sizes (bench/flop_count.hpp); share: FLOP / (time x "
               "the FMA peak of the same process, float for float code, double for double); for the "
               "MPC rows the median step's FLOP floor / its time.")
    for file, name in calibrations:
        peak = median_benchmark(results, file, name)
        if peak is not None:
            out.append("")
            out.append(f"This machine's single-core FMA peak in the same run ({name}): "
                       f"{peak['GFLOPs'] / 1e9:.1f} GFLOP/s.")
    return "\n".join(out) + "\n"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--results", required=True, type=pathlib.Path)
    parser.add_argument("--img", required=True, type=pathlib.Path)
    parser.add_argument("--stamp", default="")
    parser.add_argument("--config", required=True, type=pathlib.Path,
                        help="JSON naming the inputs of each figure (written by the shell script)")
    args = parser.parse_args()
    args.img.mkdir(parents=True, exist_ok=True)
    config = json.loads(args.config.read_text())
    failures = []

    def attempt(name, fn, *a):
        try:
            return fn(*a)
        except Exception as e:  # report every missing figure, then fail
            failures.append(f"{name}: {e}")
            return None

    attempt("tracking", tracking_figure, args.results, args.img, args.stamp,
            config["tracking"]["prefix"], config["tracking"]["policies"],
            config["tracking"]["title"], "tracking_sin_t.png")
    attempt("downsampling", downsampling_figure, args.results, args.img, args.stamp)
    if "lab" in config:
        attempt("lab", tracking_figure, args.results, args.img, args.stamp,
                config["lab"]["prefix"], config["lab"]["policies"], config["lab"]["title"],
                "lab_sin_t.png", config["lab"].get("t_from"))
    if "training" in config:
        attempt("training", training_figure, args.results, args.img, args.stamp,
                config["training"])
    if "latency" in config:
        rows = attempt("latency", latency_figure, args.results, args.img, args.stamp,
                       config["latency"])
        if rows:
            calibrations = config.get("calibration", [])
            if calibrations and isinstance(calibrations[0], str):  # one [file, name] pair
                calibrations = [calibrations]
            (args.results / "latency_table.md").write_text(
                latency_table(args.results, rows, calibrations))
    for line in failures:
        print("plot_results: cannot draw", line, file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
