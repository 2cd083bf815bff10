#!/usr/bin/env python3
"""Guest profile of one control step of a Cortex-M closed loop, by source line.

Build a closed-loop program with the step's markers and debug lines, run it under qemu with a
log of every executed translation block, then count here only the blocks executed between the
markers (docs/embedded.md, "The worst step profiled"):

  cmake -S embedded/cortex-m -B build/cortex-m/profile \\
      -DCMAKE_TOOLCHAIN_FILE=$PWD/cmake/toolchains/arm-none-eabi-cortex-m7.cmake \\
      -DCMAKE_CXX_FLAGS="-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard -g -DRLMPC_MCU_PROFILE_STEP=196"
  cmake --build build/cortex-m/profile --target closed_loops_mpc
  qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \\
      -chardev file,id=console,path=build/cortex-m/profile/run.log \\
      -semihosting-config enable=on,target=native,chardev=console -icount shift=0 \\
      -kernel build/cortex-m/profile/closed_loops_mpc.elf \\
      -d in_asm,exec,nochain -D build/cortex-m/profile/trace.log
  tools/cortex_m_step_profile.py build/cortex-m/profile/closed_loops_mpc.elf build/cortex-m/profile/trace.log

(the log is ~700 MB for the MPC program; `nochain` makes qemu log every block it executes).
Prints the step's guest instructions by innermost library function and line (inlined frames
resolved with addr2line -i), and the instructions inside calls of functions that are not
inlined (Eigen's matrix-vector kernel) by their call site. Every marked step is summed (one
per closed loop in the program: use a single-controller program).
"""
import collections
import os
import re
import subprocess
import sys


def symbols(elf):
    """name -> (start, end) of every function symbol."""
    out = subprocess.run(["arm-none-eabi-nm", "-S", "-C", elf], capture_output=True, text=True, check=True).stdout
    table = {}
    for line in out.splitlines():
        parts = line.split(None, 3)
        if len(parts) == 4 and parts[2] in "tTwW":
            start = int(parts[0], 16) & ~1
            table[parts[3]] = (start, start + int(parts[1], 16))
    return table


def frames(elf, pcs):
    """pc -> [(function, file:line), ...], innermost first."""
    out = subprocess.run(["arm-none-eabi-addr2line", "-C", "-f", "-i", "-a", "-e", elf] + [hex(p) for p in pcs],
                         capture_output=True, text=True, check=True).stdout
    result = {}
    for block in re.split(r"\n(?=0x[0-9a-f]{8}\n)", out.strip()):
        lines = block.split("\n")
        clean = [re.sub(r" \(discriminator \d+\)", "", l) for l in lines[1:]]
        result[int(lines[0], 16)] = list(zip(clean[0::2], clean[1::2]))
    return result


def short(location):
    for marker in ("include/rlmpc/", "eigen3/Eigen/src/"):
        if marker in location:
            return ("Eigen/" if "Eigen" in marker else "") + location.split(marker, 1)[1]
    return location


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: cortex_m_step_profile.py ELF TRACE_LOG")
    elf, trace = sys.argv[1], sys.argv[2]
    for path in (elf, trace):
        if not os.path.isfile(path):
            sys.exit(f"cortex_m_step_profile: no such file: {path}")
    try:
        table = symbols(elf)
    except (subprocess.CalledProcessError, FileNotFoundError) as e:
        sys.exit(f"cortex_m_step_profile: cannot read the symbols of {elf} with arm-none-eabi-nm "
                 f"(tools/install-deps.sh --embedded installs it): {e}")
    try:
        begin = table["rlmpc_mcu_profile_begin"][0]
        end = table["rlmpc_mcu_profile_end"][0]
    except KeyError:
        sys.exit(f"{elf} has no step markers: build it with -DRLMPC_MCU_PROFILE_STEP=<step>")
    kernels = [r for name, r in table.items() if "general_matrix_vector_product" in name]

    def in_kernel(pc):
        return any(a <= pc < b for a, b in kernels)

    blocks = {}  # first pc of a translation block -> its instructions' pcs
    executed = collections.Counter()
    kernel_by_site = collections.Counter()
    calls_by_site = collections.Counter()
    current = None
    active = False
    previous = None
    site = None
    with open(trace, errors="replace") as f:
        for line in f:
            if line.startswith("IN:"):
                current = []
                continue
            if current is not None:
                m = re.match(r"0x([0-9a-f]+):", line)
                if m:
                    current.append(int(m.group(1), 16))
                    continue
                if not line.strip() and current:
                    blocks[current[0]] = current
                    current = None
                    continue
            if not line.startswith("Trace"):
                continue
            m = re.search(r"\[[0-9a-f]+/([0-9a-f]+)/", line)
            if not m:
                continue
            pc = int(m.group(1), 16)
            if pc == begin:
                active = True
            elif pc == end:
                active = False
            elif active:
                executed[pc] += 1
                if in_kernel(pc):
                    if site is None:
                        site = blocks.get(previous, [previous])[-1]
                        calls_by_site[site] += 1
                    kernel_by_site[site] += len(blocks.get(pc, []))
                else:
                    site = None
            previous = pc
    count = collections.Counter()
    for start, n in executed.items():
        for pc in blocks.get(start, []):
            count[pc] += n
    total = sum(count.values())
    if total == 0:
        sys.exit("no instructions between the markers: was the marked step reached?")
    info = frames(elf, sorted(set(count) | set(kernel_by_site)))
    by_function = collections.Counter()
    by_line = collections.Counter()
    for pc, n in count.items():
        chain = info.get(pc, [("?", "?")])
        library = [(fn, loc) for fn, loc in chain if "include/rlmpc/" in loc]
        fn, loc = library[0] if library else chain[0]
        by_function[re.sub(r"<[^<>]*(<[^<>]*>[^<>]*)*>", "<>", fn)[:90]] += n
        by_line[short(loc)] += n
    print(f"guest instructions between the markers: {total}")
    print("== by innermost library function (inlined frames resolved)")
    for name, n in by_function.most_common(25):
        print(f"{n:10d} {100 * n / total:5.1f} %  {name}")
    print("== by innermost library line")
    for name, n in by_line.most_common(30):
        print(f"{n:10d} {100 * n / total:5.1f} %  {name}")
    print("== inside Eigen's matrix-vector kernel, by call site")
    for pc, n in kernel_by_site.most_common():
        chain = [short(loc) for _, loc in info.get(pc, []) if "include/rlmpc/" in loc]
        print(f"{n:10d} {100 * n / total:5.1f} %  calls {calls_by_site[pc]:3d}  " + " <- ".join(chain[:3]))


if __name__ == "__main__":
    main()
