#!/usr/bin/python3
"""Load–opening curves of DCB runs against corrected beam theory (PNG).

Reads history.csv of one or more lpm-dr output directories of a double-cantilever-beam scene
(configs/dcb.json: a loaded group "top" opened along z; the opening is twice its displacement) and
draws, on the same axes, the linear-elastic fracture mechanics curve of corrected beam theory
(Williams 1989 / ISO 15024 / ASTM D6671): C(a) = 8 (a + chi h)^3 / (E11 b h^3), the initial line
up to P_c = b / (a + chi h) sqrt(G1c E11 h^3 / 12), then propagation at G = G1c, with
chi = sqrt(E11 / (11 G13) * (3 - 2 (Gamma / (1 + Gamma))^2)) (the root over the whole product;
2.02 for IM7/8552), Gamma = 1.18 sqrt(E11 E22) / G13.
The dashed curve is the same at the lattice's measured fracture energy when --g-eff is given.

Usage: tools/plot_dcb.py OUT_DIR [OUT_DIR ...] [--label L ...] [--png FILE]
       [--a 10 --b 1 --h 1 --E11 171420 --E22 9080 --G13 5290 --G1c 0.21] [--g-eff G]
Needs Debian's python3-numpy and python3-matplotlib (hence /usr/bin/python3).
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def beam_theory(a0, b, h, E11, E22, G13, G, a_max):
    gamma = 1.18 * math.sqrt(E11 * E22) / G13
    chi = math.sqrt(E11 / (11 * G13) * (3 - 2 * (gamma / (1 + gamma)) ** 2))

    def compliance(a):
        return 8 * (a + chi * h) ** 3 / (E11 * b * h ** 3)

    def critical_load(a):
        return b / (a + chi * h) * math.sqrt(G * E11 * h ** 3 / 12)

    p_c = critical_load(a0)
    opening = [0.0, compliance(a0) * p_c]
    load = [0.0, p_c]
    for a in np.linspace(a0, a_max, 200)[1:]:
        p = critical_load(a)
        opening.append(compliance(a) * p)
        load.append(p)
    return np.array(opening), np.array(load), chi


class InputProblem(Exception):
    """Bad input: reported on stderr with exit code 2."""


def read_run(out_dir):
    path = os.path.join(out_dir, "history.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputProblem(f"{path}: {e.strerror}; give an lpm-dr output directory")
    if not rows or "top_uz" not in rows[0] or "top_fz" not in rows[0]:
        raise InputProblem(f"{path}: expected columns top_uz and top_fz (a DCB scene with a loaded "
                           "group named \"top\", as configs/dcb.json)")
    opening = np.array([2 * float(r["top_uz"]) for r in rows])
    load = np.array([float(r["top_fz"]) for r in rows])
    return opening, load


def main(argv):
    ap = argparse.ArgumentParser(prog="plot_dcb.py", description=__doc__.split("\n")[0])
    ap.add_argument("out_dirs", nargs="+", metavar="OUT_DIR")
    ap.add_argument("--label", nargs="+", default=None, help="one legend label per OUT_DIR")
    ap.add_argument("--png", default="dcb_curve.png")
    ap.add_argument("--a", type=float, default=10.0, help="pre-crack length (mm)")
    ap.add_argument("--b", type=float, default=1.0, help="width (mm)")
    ap.add_argument("--h", type=float, default=1.0, help="arm thickness (mm)")
    ap.add_argument("--E11", type=float, default=171420.0)
    ap.add_argument("--E22", type=float, default=9080.0)
    ap.add_argument("--G13", type=float, default=5290.0)
    ap.add_argument("--G1c", type=float, default=0.21)
    ap.add_argument("--g-eff", type=float, default=None, help="also draw beam theory at this toughness")
    args = ap.parse_args(argv)
    try:
        if args.label and len(args.label) != len(args.out_dirs):
            raise InputProblem("--label needs one label per OUT_DIR")
        runs = [read_run(d) for d in args.out_dirs]
    except InputProblem as e:
        print(f"plot_dcb.py: {e}", file=sys.stderr)
        return 2
    a_max = args.a + 8.0
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for k, (opening, load) in enumerate(runs):
        label = args.label[k] if args.label else args.out_dirs[k]
        ax.plot(opening, load, "o-", ms=3, lw=1.2, label=label)
    x, y, chi = beam_theory(args.a, args.b, args.h, args.E11, args.E22, args.G13, args.G1c, a_max)
    ax.plot(x, y, "k-", lw=1.5, label=f"corrected beam theory, G1c = {args.G1c:g} N/mm (χ = {chi:.2f})")
    if args.g_eff:
        x, y, _ = beam_theory(args.a, args.b, args.h, args.E11, args.E22, args.G13, args.g_eff, a_max)
        ax.plot(x, y, "k--", lw=1.0, label=f"corrected beam theory at G = {args.g_eff:g} N/mm")
    x_max = max(float(o.max()) for o, _ in runs)
    ax.set_xlim(0, 1.05 * x_max)
    ax.set_ylim(0, None)
    ax.set_xlabel("opening δ (mm)")
    ax.set_ylabel("load P (N)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    tmp = args.png + ".tmp.png"
    fig.savefig(tmp, dpi=130)
    os.replace(tmp, args.png)  # atomic: never a half-written picture
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
