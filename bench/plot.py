#!/usr/bin/python3
"""Log-log plot of the time to equilibrium per load increment vs particle count:
lpm-dr (ADR, 1 and 2 threads; Cauchy cube and orthotropic [0/90]s plate) and LAMMPS
(min_style cg and fire, 1 process, Cauchy cube only)."""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--lpm", required=True, nargs="+", help="bench_lpm JSON (several: merged, first wins per scene)")
    ap.add_argument("--lammps", default=None, nargs="*", help="lammps_peer JSON (several: merged likewise)")
    ap.add_argument("--out", required=True, help="PNG file")
    args = ap.parse_args()

    def merged(paths, key):
        out = {"scenes": []}
        for path in paths or []:
            if not os.path.exists(path):
                continue
            have = {sc["name"] for sc in out["scenes"] if sc.get(key)}
            for sc in json.load(open(path))["scenes"]:
                if sc["name"] not in have and sc.get(key):
                    out["scenes"].append(sc)
        return out

    lpm = merged(args.lpm, "relax")
    lmp = merged(args.lammps, "minimize")

    series, evals = {}, {}

    def add(label, n, t, e):
        series.setdefault(label, []).append((n, t))
        evals.setdefault(label, []).append((n, e))

    for sc in lpm["scenes"]:
        what = "Cauchy cube" if sc["material"] == "cauchy" else "[0/90]s plate"
        for r in sc.get("relax", []):
            if r["tag"] == "tol" and r["converged"]:
                method = "Newton-PCG" if r.get("method") == "newton_pcg" else "ADR"
                # Newton-PCG: count its tangent products (CG iterations) with the force evaluations.
                work = r["force_evaluations"] + (r["iterations"] - r.get("newton_steps", 0)
                                                 if r.get("method") == "newton_pcg" else 0)
                add(f"lpm-dr {method}, {r['threads']} thread{'s' if r['threads'] > 1 else ''} ({what})",
                    sc["particles"], r["seconds"], work)
    for sc in lmp["scenes"]:
        for m in sc.get("minimize", []):
            if m["tag"] == "tol":
                add(f"LAMMPS {m['style']}, 1 process (Cauchy cube)", sc["particles"], m["seconds"],
                    m["force_evaluations"])

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.2), dpi=110)
    styles = {"lpm-dr Newton": ("-.", "D"), "lpm-dr": ("-", "o"), "LAMMPS cg": ("--", "s"),
              "LAMMPS fire": ("--", "^")}
    for label in sorted(series):
        ls, mk = next((v for k, v in styles.items() if label.startswith(k)), ("-", "o"))
        if "plate" in label:
            ls = ":"
        pts = sorted(series[label])
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], ls, marker=mk, label=label)
        pts = sorted(evals[label])
        bx.loglog([p[0] for p in pts], [p[1] for p in pts], ls, marker=mk, label=label)
    tol = lpm.get("tolerance", 1e-6)
    ax.set_xlabel("particles")
    ax.set_ylabel("time to equilibrium per increment [s]")
    ax.set_title("wall time (shared machine: a measurement)", fontsize=10)
    bx.set_xlabel("particles")
    bx.set_ylabel("force evaluations (+ tangent products) to equilibrium")
    bx.set_title("force evaluations (deterministic)", fontsize=10)
    for a_ in (ax, bx):
        a_.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(f"One load increment from rest to relative residual {tol:g} (block in tension)")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
