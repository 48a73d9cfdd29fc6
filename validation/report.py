#!/usr/bin/env python3
"""Writes validation/report.md from validation/results.txt (`key value` lines of validation/run).
Each measured figure stands beside its reference; PNG bar plots are added if matplotlib exists."""
import re
import sys

res, md = sys.argv[1], sys.argv[2]
vals, heap = {}, []
for line in open(res):
    parts = line.split(None, 1)
    if len(parts) < 2:
        continue
    if parts[0] == "heap_stop":
        heap.append("stopped: " + parts[1].strip()[:300])
        continue
    if parts[0] == "heap":
        heap.append(parts[1].strip())
        continue
    try:
        vals[parts[0]] = float(parts[1])
    except ValueError:
        vals[parts[0]] = parts[1].strip()


def pct(a, b):
    return f"{100.0 * (a / b - 1.0):+.1f} %"


out = ["# CoarseMP-PIC validation (issue 13)", "",
       f"Mode: {vals.get('mode', '?')} (quick: the reduced cases of `cargo test`, 120-bead heap; full: "
       "the #[ignore]d full cases, 500-bead heap).", "",
       f"Load (1-min average) before/after: {vals.get('load_before')} / {vals.get('load_after')}. "
       "CPU seconds per test binary: "
       + ", ".join(f"{k[4:]} {v:.0f} s" for k, v in vals.items() if k.startswith("cpu.")), ""]
out += ["## Hindered settling (14 mm glass beads in water, closed tank, 10 mm cells, WenYu)", "",
        "Reference: the WenYu force balance in a closed tank, u_p = u_r (1 - phi) (derivation in "
        "tests/coarse_validation.rs); n is the exponent it implies, ln(u/u_t)/ln(1-phi).", "",
        "| case | phi0 | interface speed (m/s) | reference (m/s) | diff | n | u_t (m/s) | bed height (m) | "
        "H0 phi0/alphaPacked (m) | diff | max smoothed fraction |",
        "|---|---|---|---|---|---|---|---|---|---|---|"]
tags = sorted({k.rsplit(".", 1)[0] for k in vals if k.endswith(".interface")})
for t in tags:
    g = lambda k: vals[f"{t}.{k}"]
    out.append(f"| {t} | {g('phi0')} | {g('interface'):.4f} | {g('reference'):.4f} | "
               f"{pct(g('interface'), g('reference'))} | {g('n'):.3f} | {g('u_t'):.4f} | {g('bed'):.4f} | "
               f"{g('bed_reference'):.4f} | {pct(g('bed'), g('bed_reference'))} | {g('max_fraction'):.3f} |")
out += ["", "(The reduced case runs 0.2 s only: its bed has not formed, its bed column is not a result.)", ""]
out += ["## Polydisperse 2/8/20 mm mix settling in still water", "",
        "| case | d (mm) | mean speed (m/s) | single sphere (m/s) | hindered at the mix's phi (m/s) | "
        "speed/hindered |", "|---|---|---|---|---|---|"]
polys = sorted({k.split(".")[0] for k in vals if k.endswith(".volume_error")})
for p in polys:
    for d in (2, 8, 20):
        t = f"{p}.d{d}"
        if f"{t}.speed" in vals:
            s, u1, uh = vals[f"{t}.speed"], vals[f"{t}.single"], vals[f"{t}.hindered"]
            out.append(f"| {p} (phi {vals[p + '.phi']:.3f}) | {d} | {s:.4f} | {u1:.4f} | {uh:.4f} | {pct(s, uh)} |")
    out.append(f"| {p} | total solid volume seen vs beads, worst write | {vals[p + '.volume_error']:.2e} | | | |")
out += ["", "## Heap of 14 mm beads on the floor (10 mm cells)", "",
        "alphaMax 0.9, alphaPacked 0.6; height = twice the beads' mean height.", ""]
out += ["| model | max smoothed fraction | lowest bead z (m) | bed height (m) | packed height (m) | "
        "largest speed at the end (m/s) |", "|---|---|---|---|---|---|"]
for h in heap:
    m = re.match(r"(\w+): Heap \{ max_fraction: ([^,]+), z_min: ([^,]+), height: ([^,]+), packed: ([^,]+), u_max: ([^ ]+) \}", h)
    if m:
        n, a, z, hh, p, u = m.groups()
        out.append(f"| {n} | {float(a):.3f} | {float(z):.4f} | {float(hh):.4f} | {float(p):.4f} | {float(u):.3g} |")
    else:
        out.append(f"| {h} | | | | | |")
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if tags:
        fig, ax = plt.subplots()
        x = range(len(tags))
        ax.bar([i - 0.2 for i in x], [vals[f"{t}.interface"] for t in tags], 0.4, label="coarsefoam")
        ax.bar([i + 0.2 for i in x], [vals[f"{t}.reference"] for t in tags], 0.4, label="WenYu balance")
        ax.set_xticks(list(x), tags)
        ax.set_ylabel("interface speed (m/s)")
        ax.legend()
        fig.savefig(md.replace("report.md", "hindered.png"))
        out += ["", "![hindered settling](hindered.png)"]
except ImportError:
    out += ["", "(python3 has no matplotlib here: tables only.)"]
open(md, "w").write("\n".join(out) + "\n")
