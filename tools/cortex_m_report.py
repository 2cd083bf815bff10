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


def main():
    mode = sys.argv[1]
    if mode == "compare":
        tolerance = float(sys.argv[4]) if len(sys.argv) > 4 else None
        sys.exit(0 if compare(sys.argv[2], sys.argv[3], tolerance) else 1)
    if mode == "work":
        work(sys.argv[2])
    elif mode == "footprint":
        footprint(sys.argv[2], sys.argv[3:])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
