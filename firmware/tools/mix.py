#!/usr/bin/env python3
"""Dynamic instruction mix of each section of a control period, from a QEMU trace.

Builds the firmware with the `markers` feature (never-inlined marker
functions at the section boundaries) for a short run, runs it under QEMU with
`-d in_asm,exec,nochain` (every executed translation block is logged, and
each block's instructions once, when it is translated), and attributes every
executed instruction to the section whose enter marker ran last. Prints, per
section and per period: instructions, VFP divisions and square roots, loads,
stores, branches, calls by callee, instructions by function (each
function's own, with what the compiler inlined into it) and a rough
Cortex-M4 cycle estimate.

    python3 firmware/tools/mix.py [periods]      (default 100: ~15 s, ~350 MB of trace, deleted after)

Analysis only: timings asserted nowhere. The timed build has no markers.
"""

import collections
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
FW = os.path.dirname(HERE)
TARGET_DIR = os.path.join(FW, "target", "markers")
ELF = os.path.join(TARGET_DIR, "thumbv7em-none-eabihf", "release", "pneu-firmware")
QEMU = [
    "qemu-system-arm", "-cpu", "cortex-m4", "-machine", "mps2-an386", "-nographic",
    "-semihosting-config", "enable=on,target=native",
    "-icount", "shift=0,align=off,sleep=off",
]
SECTIONS = ["reference", "sensors", "controller", "rig"]


def build(periods):
    # The 10 kHz run shortened the same way (its 30 000 periods would make a
    # trace of tens of GB).
    env = dict(os.environ, PNEU_PERIODS=str(periods), PNEU_PERIODS_10KHZ=str(periods))
    subprocess.run(
        ["cargo", "build", "--release", "--features", "markers", "--target-dir", TARGET_DIR],
        cwd=FW, env=env, check=True,
    )


def symbols():
    out = subprocess.run(["llvm-objdump", "-t", ELF], capture_output=True, text=True, check=True).stdout
    marks = {}
    for line in out.splitlines():
        m = re.match(r"^([0-9a-f]+)\s.*\s(pneu_marker_(enter|leave)_(\w+))$", line)
        if m:
            marks[int(m.group(1), 16) & ~1] = (m.group(3), m.group(4))
    return marks


def trace(periods):
    log = os.path.join(TARGET_DIR, "trace.log")
    # Exit status not checked: a run shorter than the settling window has no
    # metrics and the firmware reports that as a failure.
    subprocess.run(QEMU + ["-d", "in_asm,exec,nochain", "-D", log, "-kernel", ELF],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return log


def classify(mn):
    """Coarse classes with Cortex-M4 cycle costs (TRM, ARM DDI 0439): most
    instructions 1 cycle; loads 2 (pipelined neighbours 1); VDIV/VSQRT 14;
    VMLA/VMLS 3; push/pop/ldm/stm 1+n; taken branches 1+1..3 (refill)."""
    if mn.startswith(("vdiv",)):
        return "vdiv"
    if mn.startswith(("vsqrt",)):
        return "vsqrt"
    if mn.startswith(("bl",)) and not mn.startswith(("bls", "blt", "ble", "blo")):
        return "call"
    if re.match(r"^(b|bx|cbz|cbnz|tbb|tbh)(\.|$|eq|ne|cs|cc|hs|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)", mn):
        return "branch"
    if mn.startswith(("push", "pop", "ldm", "stm", "vpush", "vpop", "vldm", "vstm")):
        return "multi"
    if mn.startswith(("ldr", "vldr", "ldrd")):
        return "load"
    if mn.startswith(("str", "vstr", "strd")):
        return "store"
    if mn.startswith(("vmla", "vmls", "vnmla", "vnmls")):
        return "vmla"
    if mn.startswith("v"):
        return "vfp"
    return "int"


def main():
    periods = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    build(periods)
    marks = symbols()
    log = trace(periods)
    blocks = {}       # pc -> (symbol, [mnemonics])
    cur_pc, cur_sym, cur = None, None, None
    section = None
    mix = {s: collections.Counter() for s in SECTIONS}
    calls = {s: collections.Counter() for s in SECTIONS}
    own = {s: collections.Counter() for s in SECTIONS}   # instructions by function
    pending_call = None
    entered = collections.Counter()
    with open(log, errors="replace") as f:
        for line in f:
            if line.startswith("IN:"):
                cur_sym = line[3:].strip()
                cur = None
                continue
            m = re.match(r"^0x([0-9a-f]+):\s+(?:[0-9a-f]{4}(?: [0-9a-f]{4})?)\s+(\S+)", line)
            if m:
                pc = int(m.group(1), 16)
                if cur is None:
                    cur_pc, cur = pc, []
                    blocks[cur_pc] = (cur_sym, cur)
                cur.append(m.group(2))
                continue
            m = re.match(r"^Trace \d+: \S+ \[[0-9a-f]+/([0-9a-f]+)/", line)
            if not m:
                continue
            pc = int(m.group(1), 16)
            if pc in marks:
                kind, name = marks[pc]
                section = name if kind == "enter" else None
                if kind == "enter":
                    entered[name] += 1
                pending_call = None
                continue
            sym, insns = blocks.get(pc, ("?", []))
            if section is None:
                continue
            if pending_call:
                calls[section][sym] += 1
                pending_call = None
            own[section][sym] += len(insns)
            for mn in insns:
                mix[section][classify(mn)] += 1
                mix[section]["total"] += 1
            if insns and classify(insns[-1]) == "call":
                pending_call = True
    os.remove(log)
    print(f"dynamic instruction mix per period ({periods} periods, markers build)")
    for s in SECTIONS:
        n = max(entered[s], 1)
        c = {k: v / n for k, v in mix[s].items()}
        extra = 13 * (c.get("vdiv", 0) + c.get("vsqrt", 0)) + 2 * c.get("vmla", 0)
        lo = c.get("total", 0) + extra
        hi = lo + c.get("load", 0) + 2 * c.get("branch", 0) + 2 * c.get("call", 0) + 3 * c.get("multi", 0)
        print(f"  {s}: {c.get('total', 0):.0f} instructions; vdiv {c.get('vdiv', 0):.1f}, "
              f"vsqrt {c.get('vsqrt', 0):.1f}, vmla/vmls {c.get('vmla', 0):.0f}, other vfp {c.get('vfp', 0):.0f}, "
              f"loads {c.get('load', 0):.0f}, stores {c.get('store', 0):.0f}, push/pop/ldm/stm {c.get('multi', 0):.0f}, "
              f"branches {c.get('branch', 0):.0f}, calls {c.get('call', 0):.1f}; "
              f"M4 cycles ~{lo:.0f}..{hi:.0f}")
        top = sorted(calls[s].items(), key=lambda kv: -kv[1])[:12]
        if top:
            print("    calls per period: " + ", ".join(
                f"{re.sub(r'17h[0-9a-f]{16}E$', '', k)[-48:]} {v / n:.1f}" for k, v in top))
        top = sorted(own[s].items(), key=lambda kv: -kv[1])[:12]
        if top:
            print("    instructions per period by function (own, inlined callees included): " + ", ".join(
                f"{re.sub(r'17h[0-9a-f]{16}E$', '', k)[-48:]} {v / n:.0f}" for k, v in top))


if __name__ == "__main__":
    main()
