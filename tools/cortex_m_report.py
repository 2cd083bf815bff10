#!/usr/bin/env python3
"""Compares the Cortex-M closed loops with their host build and reports the work and footprint.

  tools/cortex_m_report.py compare TARGET_LOG HOST_LOG [TOLERANCE_V]
      Every step of every controller: the target's input against the host's (decoded from the
      exact float bits both print). Prints max |du| [V], the bit-identical steps, any status
      mismatch and where the first difference arose. With TOLERANCE_V: exit status 1 if a step
      given the same state on both machines (before the two closed loops part) differs by more
      than TOLERANCE_V or in its status, or a controller is missing on either side.
  tools/cortex_m_report.py work TARGET_LOG
      Guest instructions per control step (SysTick ticks x the calibrated instructions per
      tick under -icount shift=0): median and max over the loop, and over its QP-solver steps.
  tools/cortex_m_report.py footprint BASELINE_ELF ELF...
      Flash and static RAM per program (arm-none-eabi-size -A), and what each adds to the
      baseline program (start-up, runtime and output, no controller); the stack and heap
      figures the program printed are read from ELF's log (ELF with .log instead of .elf).
  tools/cortex_m_report.py learning TARGET_LOG HOST_LOG [--exact]
      On-device learning (on_device_learning.cpp) against its host build: the closed loop's
      steps (voltage, plant state, mode, updates), the parameter hashes every 32 updates and
      every parameter of the actor and the critic at the end: bit-identical counts and the
      largest differences. With --exact: exit status 1 unless all of it is bit-identical and
      both runs ended without a stop.
  tools/cortex_m_report.py learning-work TARGET_LOG [CLOCK_MHZ]
      Guest instructions per DDPG update and per control step with its update (the plant's
      integration excluded), median and max, and their time at CLOCK_MHZ (default 480) at one
      and at two cycles per instruction, against the 10 ms sample period.
  tools/cortex_m_report.py symbols ELF [COUNT]
      The COUNT (default 6) largest objects in RAM (.data, .bss) of ELF (arm-none-eabi-nm -S).
"""
import struct
import subprocess
import sys

FLASH = (".isr_vector", ".text", ".ARM.extab", ".ARM.exidx", ".preinit_array", ".init_array",
         ".fini_array", ".data")


def steps(path):
    out = {}
    with open(path) as f:
        for line in f:
            p = line.split()
            if p and p[0] == "step":
                name, k = p[1], int(p[2])
                u = struct.unpack(">f", bytes.fromhex(p[3]))[0]
                out.setdefault(name, []).append(
                    dict(k=k, bits=p[3], u=u, status=int(p[5]), qp=int(p[6]), iterations=int(p[7]),
                         solver=p[8] == "1", ticks=int(p[9]), x=tuple(p[10:14])))
    return out


def log_values(path, key):
    with open(path) as f:
        for line in f:
            p = line.split()
            if p and p[0] == key:
                return p
    return None


def compare(target_log, host_log, tolerance=None):
    t, h = steps(target_log), steps(host_log)
    ok = True
    for name in sorted(set(t) | set(h)):
        if name not in t or name not in h:
            print(f"{name}: missing on the {'target' if name not in t else 'host'}")
            ok = False
            continue
        a, b = t[name], h[name]
        if len(a) != len(b):
            print(f"{name}: {len(a)} target steps, {len(b)} host steps")
            ok = False
            continue
        du = [abs(x["u"] - y["u"]) for x, y in zip(a, b)]
        worst = max(range(len(du)), key=lambda i: du[i])
        identical = sum(x["bits"] == y["bits"] for x, y in zip(a, b))
        status = [x["k"] for x, y in zip(a, b) if x["status"] != y["status"]]
        failures = sum(x["status"] != 0 for x in a)
        # The first step whose output differs: on the same state (the two builds computed
        # differently) or on another one (the loops had diverged before; not possible as the
        # first difference, kept as a check).
        first = next((x for x, y in zip(a, b) if x["bits"] != y["bits"]), None)
        same_state = first is not None and first["x"] == b[a.index(first)]["x"]
        print(f"{name:10s} max|du| {du[worst]:.3e} V (step {a[worst]['k']}), bit-identical "
              f"{identical}/{len(a)}, status mismatches {len(status)}"
              + (f" (first at step {status[0]})" if status else "")
              + f", non-Ok steps on the target {failures}"
              + (f"; first difference at step {first['k']} on "
                 + ("the same state" if same_state else "another state") if first else ""))
        if tolerance is not None:
            same = [i for i, (x, y) in enumerate(zip(a, b)) if x["x"] == y["x"]]
            worst_same = max((du[i] for i in same), default=0.0)
            status_same = [i for i in same if a[i]["status"] != b[i]["status"]]
            print(f"{'':10s} on the {len(same)} steps given the same state: max|du| {worst_same:.3e} V, "
                  f"status mismatches {len(status_same)}")
            ok = ok and worst_same <= tolerance and not status_same
    return ok


def median(values):
    s = sorted(values)
    return s[len(s) // 2] if s else 0


def work(target_log):
    cal = log_values(target_log, "calibration")
    per_tick = float(cal[cal.index("instructions_per_tick") + 1])
    print(f"instructions per SysTick tick: {per_tick:g} (resolution of every figure below)")
    print("| controller | steps | QP steps | median instr. | max instr. | median QP step | max QP step |")
    print("|---|---|---|---|---|---|---|")
    for name, s in steps(target_log).items():
        all_i = [x["ticks"] * per_tick for x in s]
        qp = [x["ticks"] * per_tick for x in s if x["solver"]]
        print(f"| {name} | {len(s)} | {len(qp)} | {median(all_i):,.0f} | {max(all_i):,.0f} | "
              + (f"{median(qp):,.0f} | {max(qp):,.0f} |" if qp else "- | - |"))


def sections(elf):
    text = subprocess.run(["arm-none-eabi-size", "-A", elf], check=True, capture_output=True,
                          text=True).stdout
    out = {}
    for line in text.splitlines():
        p = line.split()
        if len(p) >= 2 and p[0].startswith(".") and p[1].isdigit():
            out[p[0]] = int(p[1])
    return out


def footprint(baseline, elfs):
    def figures(elf):
        s = sections(elf)
        flash = sum(s.get(k, 0) for k in FLASH)
        static_ram = s.get(".data", 0) + s.get(".bss", 0)
        log = elf[: -len(".elf")] + ".log"
        stacks = {}
        with open(log) as f:
            for line in f:
                p = line.split()
                if p and p[0] == "stack":
                    stacks[p[1]] = (int(p[2]), int(p[6]), int(p[8]))
        return flash, static_ram, stacks

    b_flash, b_ram, _ = figures(baseline)
    print("| program | flash [B] | .data + .bss [B] | stack: construction / steps [B] | heap peak [B] | "
          "mallocs in the loops | flash over baseline | .data + .bss over baseline |")
    print("|---|---|---|---|---|---|---|---|")
    for elf in [baseline] + elfs:
        flash, ram, stacks = figures(elf)
        name = elf.rsplit("/", 1)[-1][: -len(".elf")]
        c = stacks.get("construction", (0, 0, 0))
        loops = stacks.get("loops", (0, 0, 0))
        heap = max(v[1] for v in stacks.values()) if stacks else 0
        print(f"| {name} | {flash:,} | {ram:,} | {c[0]:,} / {loops[0]:,} | {heap:,} | "
              f"{loops[2] - c[2]} | {flash - b_flash:+,} | {ram - b_ram:+,} |")


def learning_log(path):
    out = dict(steps=[], hashes={}, params={}, done=None, settings=None)
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "step" and p[1] == "learning":
                out["steps"].append(dict(k=int(p[2]), mode=int(p[3]), status=int(p[4]), updates=int(p[5]),
                                         u=p[6], ticks=int(p[7]), update_ticks=int(p[8]),
                                         plant_ticks=int(p[9]), x=tuple(p[10:14])))
            elif p[0] == "hash":
                out["hashes"][int(p[1])] = (p[2], p[3])
            elif p[0] == "param":
                out["params"].setdefault(p[1], []).append(p[3])
            elif p[0] == "done":
                out["done"] = dict(zip(p[1::2], p[2::2]))
            elif p[0] == "learner":
                out["settings"] = dict(zip(p[1::2], p[2::2]))
    return out


def decode(bits):
    return struct.unpack(">f", bytes.fromhex(bits))[0]


def learning(target_log, host_log, exact):
    t, h = learning_log(target_log), learning_log(host_log)
    ok = t["done"] is not None and h["done"] is not None
    if not ok:
        print("learning: a run did not finish (no done line)")
        return False
    ok = t["done"]["status"] == "0" and h["done"]["status"] == "0" and len(t["steps"]) == len(h["steps"])
    same = [a["u"] == b["u"] and a["x"] == b["x"] and a["mode"] == b["mode"] and a["updates"] == b["updates"]
            for a, b in zip(t["steps"], h["steps"])]
    first = next((a["k"] for a, s in zip(t["steps"], same) if not s), None)
    du = max(abs(decode(a["u"]) - decode(b["u"])) for a, b in zip(t["steps"], h["steps"]))
    print(f"steps {len(t['steps'])} (host {len(h['steps'])}), updates {t['done']['updates']} "
          f"(host {h['done']['updates']}): bit-identical steps {sum(same)}/{len(same)}"
          + (f", first difference at step {first}" if first is not None else "") + f", max |du| {du:.3e} V")
    common = sorted(set(t["hashes"]) & set(h["hashes"]))
    equal = [n for n in common if t["hashes"][n] == h["hashes"][n]]
    print(f"parameter hashes (every 32 updates): {len(equal)}/{len(common)} equal"
          + (f", first difference after update {next(n for n in common if n not in equal)}"
             if len(equal) < len(common) else ""))
    ok = ok and len(common) == len(t["hashes"]) == len(h["hashes"]) and len(equal) == len(common)
    for name in ("actor", "critic"):
        a, b = t["params"].get(name, []), h["params"].get(name, [])
        if not a or len(a) != len(b):
            print(f"{name}: {len(a)} target parameters, {len(b)} host parameters")
            ok = False
            continue
        d = [abs(decode(x) - decode(y)) for x, y in zip(a, b)]
        scale = max(abs(decode(y)) for y in b)
        identical = sum(x == y for x, y in zip(a, b))
        print(f"{name:6s} parameters after the run: bit-identical {identical}/{len(a)}, max |d| {max(d):.3e} "
              f"(max |theta| {scale:.3e}, relative {max(d) / scale:.3e})")
        ok = ok and identical == len(a)
    ok = ok and all(same)
    if exact:
        print("learning: " + ("bit-identical" if ok else "NOT bit-identical"))
    return ok


def learning_work(target_log, clock_mhz):
    cal = log_values(target_log, "calibration")
    per_tick = float(cal[cal.index("instructions_per_tick") + 1])
    log = learning_log(target_log)
    st = log["settings"]
    updates = [x["update_ticks"] * per_tick for x in log["steps"] if x["updates"] > 0]
    with_update = [(x["ticks"] - x["plant_ticks"]) * per_tick for x in log["steps"] if x["updates"] > 0]
    without = [(x["ticks"] - x["plant_ticks"]) * per_tick for x in log["steps"] if x["updates"] == 0]
    period = 10.0  # ms
    print(f"batch {st['batch']}, replay capacity {st['capacity']}, an update every {st['update_every']} "
          f"training step(s); {len(log['steps'])} control steps, {len(updates)} with an update; "
          f"instructions per SysTick tick {per_tick:g}")
    print(f"| what | count | median instr. | max instr. | max at {clock_mhz:g} MHz, CPI 1 | CPI 2 |")
    print("|---|---|---|---|---|---|")
    for name, v in (("DDPG update", updates), ("control step + update", with_update),
                    ("control step without update", without)):
        if not v:
            continue
        worst = max(v)
        ms = worst / (clock_mhz * 1e3)
        print(f"| {name} | {len(v)} | {median(v):,.0f} | {worst:,.0f} | {ms:.2f} ms ({100 * ms / period:.0f} % of "
              f"{period:g} ms) | {2 * ms:.2f} ms |")


def symbols(elf, count):
    text = subprocess.run(["arm-none-eabi-nm", "-S", "-C", "--size-sort", "-r", elf], check=True,
                          capture_output=True, text=True).stdout
    rows = []
    for line in text.splitlines():
        p = line.split(maxsplit=3)
        if len(p) == 4 and p[2] in "bBdD":
            rows.append((int(p[1], 16), p[3]))
    name = elf.rsplit("/", 1)[-1]
    print(f"largest objects in RAM of {name}: " + "; ".join(f"{n} {size:,} B" for size, n in rows[:count]))


def main():
    mode = sys.argv[1]
    if mode == "compare":
        tolerance = float(sys.argv[4]) if len(sys.argv) > 4 else None
        sys.exit(0 if compare(sys.argv[2], sys.argv[3], tolerance) else 1)
    if mode == "work":
        work(sys.argv[2])
    elif mode == "footprint":
        footprint(sys.argv[2], sys.argv[3:])
    elif mode == "learning":
        exact = "--exact" in sys.argv[4:]
        same = learning(sys.argv[2], sys.argv[3], exact)
        sys.exit(1 if exact and not same else 0)
    elif mode == "symbols":
        symbols(sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 6)
    elif mode == "learning-work":
        learning_work(sys.argv[2], float(sys.argv[3]) if len(sys.argv) > 3 else 480.0)
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
