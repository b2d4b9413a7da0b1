#!/usr/bin/python3
"""Failure-at-scale benchmark (docs/solvers.md): an open-hole [0/90]s IM7/8552 family of fixed
shape (4 x 2 x 0.5 mm, hole diameter 0.5 mm: W/D = 4, L/W = 2) at n = 1..5 particle layers per
0.125 mm ply (R = 0.0625/n: 2 048, 16 384, 55 296, 131 072, 256 000 lattice sites minus the hole),
run to final failure (load below 50 % of the peak) with each solver method under a wall-time cap.

Reports per run: wall time to the first break, to the peak and to the end, rows, iterations per row
(median and 90th percentile over the rows after the first break), seconds per row, peak memory
(GNU time), and whether the run finished. Runs that hit the cap are marked and their per-row cost
is what the extrapolation uses. Measures only; never a pass/fail test.

--together runs the methods of one size at the same time (one process each: a side-by-side
ratio on a shared machine); --trace sets LPM_DEBUG_NEWTON and adds per-relaxation Newton steps and
per-step CG iterations of the Newton methods (docs/solvers.md, diagnostics). --config FILE runs
that scene instead of the family member (its failure, loading and solver blocks are kept; the
method and the output directory are replaced).

A method "M+local" runs M with local re-equilibration of the failure rows (solver.local, its
defaults), "M+local2" with 2 hops; plain "M" runs with it off (it is on by default).

Usage: tools/bench_failure.py [--sizes 1,2,3] [--methods adr,newton-factor] [--cap SECONDS]
                              [--threads 2] [--out bench/results/failure_family.json] [--plot PNG]
                              [--together] [--trace] [--config FILE]
"""
import argparse
import csv
import json
import math
import os
import re
import signal
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scene(n, method, out_dir):
    R = 0.0625 / n
    h = 2 * R
    W, L, T = 2.0, 4.0, 0.5
    return {
        "title": f"open-hole [0/90]s family n={n}",
        "units": "mm-N-MPa",
        "lattice": {"radius": R},
        "materials": {"IM7/8552": {
            "E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290, "G23": 3500,
            "nu12": 0.32, "nu13": 0.32, "nu23": 0.30,
            "failure": {"criterion": "strength", "Xt": 2326, "Yt": 62.3, "S12": 92.3}}},
        "laminate": {"plies": [{"material": "IM7/8552", "angle": a, "thickness": 0.125}
                               for a in (0, 90, 90, 0)]},
        "specimen": {"length": L, "width": W,
                     "cutouts": [{"type": "hole", "center": [L / 2, W / 2], "radius": 0.25}]},
        "boundary": [
            {"name": "left", "region": {"face": "x-"}, "fix": ["x"]},
            {"name": "pin_z", "region": {"box": [[0, 0, 0], [h, W, h / 2]]}, "fix": ["z"]},
            {"name": "pin_y", "region": {"box": [[0, W / 2 - h, 0], [h, W / 2, T]]}, "fix": ["y"]},
            {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.06}}],
        "loading": {"increments": 60},
        "solver": {"method": method, "tolerance": 1e-6, "max_iterations": 5000000},
        "failure": {"enabled": True, "batch_fraction": 0.98, "scatter": 0.02, "seed": 7,
                    "stop_at_load_fraction": 0.5, "max_rebalances": 20000},
        "output": {"directory": out_dir, "vtk_every": 0, "checkpoint_every": 0},
    }


def start_one(binary, n, method, threads, work, trace, config):
    out_dir = os.path.join(work, f"n{n}_{method}")
    cfg = out_dir + ".json"
    # "METHOD+local": METHOD with local re-equilibration of the failure rows (solver.local with
    # its defaults, docs/solvers.md); "METHOD+localH": with H hops.
    base, _, local = method.partition("+")
    if config:
        with open(config) as f:  # the configs start with // comment lines
            sc = json.loads("".join(l for l in f if not l.lstrip().startswith("//")))
        sc.setdefault("solver", {})["method"] = base
        sc.setdefault("output", {})["directory"] = out_dir
    else:
        sc = scene(n, base, out_dir)
    if local:
        hops = local[len("local"):]
        sc["solver"]["local"] = {"hops": int(hops)} if hops else {}
    else:  # off (it is on by default)
        sc["solver"]["local"] = {"enabled": False}
    with open(cfg, "w") as f:
        json.dump(sc, f)
    env = dict(os.environ, OMP_WAIT_POLICY="passive")
    if trace:
        env["LPM_DEBUG_NEWTON"] = "1"
    cmd = ["/usr/bin/time", "-v", binary, "--config", cfg, "--threads", str(threads), "--quiet"]
    # At the cap the run is interrupted (SIGINT), as a user would stop it: the engine then writes
    # its history and a checkpoint of the last completed increment, so the per-row costs of the
    # increments done are kept.
    # A session of its own, so that the interrupt reaches the engine (GNU time ignores SIGINT).
    # stderr to a file: a Newton trace can be long.
    err_path = out_dir + ".stderr"
    err_file = open(err_path, "w")
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err_file, text=True, env=env,
                         start_new_session=True)
    return {"p": p, "start": time.time(), "out_dir": out_dir, "err_path": err_path,
            "err_file": err_file, "n": n, "method": method}


def newton_trace(err):
    """Newton steps per relaxation and CG iterations per Newton step from LPM_DEBUG_NEWTON."""
    steps, cg = [], []
    for line in err.splitlines():
        m = re.match(r"\[newton (\d+)\] (residual|cg) ([0-9.e+-]+)", line)
        if not m:
            continue
        if m.group(2) == "residual":
            k = int(m.group(1))
            if k == 0:
                steps.append(0)
            elif steps:
                steps[-1] = k
        else:
            cg.append(int(m.group(3)))
    return steps, cg


def finish_one(run, cap, trace):
    p = run["p"]
    remaining = cap - (time.time() - run["start"])
    try:
        p.wait(timeout=max(remaining, 0.1))
        finished = p.returncode == 0
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGINT)
        p.wait()
        finished = False
    wall = time.time() - run["start"]
    run["err_file"].close()
    with open(run["err_path"]) as f:
        err = f.read()
    n, method, out_dir = run["n"], run["method"], run["out_dir"]
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", err)
    rss = int(m.group(1)) * 1024 if m else None
    rows = []
    hist = os.path.join(out_dir, "history.csv")
    if os.path.exists(hist):
        with open(hist) as f:
            rows = list(csv.DictReader(f))
    res = {"n": n, "method": method, "finished": finished, "wall_s": wall, "peak_rss_bytes": rss,
           "rows": len(rows)}
    if trace and method.startswith("newton"):
        steps, cg = newton_trace(err)
        if steps:
            res["newton_steps_per_relaxation_median"] = statistics.median(steps)
            res["newton_steps_per_relaxation_p90"] = sorted(steps)[int(0.9 * (len(steps) - 1))]
            res["relaxations_traced"] = len(steps)
        if cg:
            res["cg_iterations_per_newton_step_median"] = statistics.median(cg)
            res["cg_iterations_per_newton_step_p90"] = sorted(cg)[int(0.9 * (len(cg) - 1))]
            res["cg_iterations_total"] = sum(cg)
    m = re.search(r"BoomerAMG of .*", err)
    if m:
        res["amg_note"] = m.group(0)
    m = re.search(r"sparse factor of .*", err)
    if m:
        res["factor_note"] = m.group(0)
    if not rows:
        return res, rows
    load = [abs(float(r["right_fx"])) for r in rows]
    t = [float(r["wall_seconds"]) for r in rows]
    its = [int(r["iterations"]) for r in rows]
    broken = [int(r["broken_bonds"]) for r in rows]
    first = next((i for i, b in enumerate(broken) if b > 0), None)
    peak = max(range(len(load)), key=lambda i: load[i])
    res.update({"particles": None, "t_first_break_s": t[first] if first is not None else None,
                "t_peak_s": t[peak], "t_end_s": t[-1], "peak_load_N": load[peak],
                "load_first_break_N": load[first - 1] if first else None,
                "final_fraction_of_peak": load[-1] / load[peak], "broken_bonds": broken[-1]})
    if first is not None and len(rows) > first + 1:
        after = its[first:]
        res["iterations_per_row_median"] = statistics.median(after)
        res["iterations_per_row_p90"] = sorted(after)[int(0.9 * (len(after) - 1))]
        res["failure_rows"] = len(after)
        res["seconds_per_failure_row"] = (t[-1] - t[first - 1 if first else 0]) / len(after)
    summ = os.path.join(out_dir, "summary.json")
    if os.path.exists(summ):
        with open(summ) as f:
            res["particles"] = json.load(f).get("particles")
    return res, rows


def same_path(a, rows_a, b, rows_b):
    """How far two runs of one scene follow the same rows (loads, broken bonds, times)."""
    k = min(len(rows_a), len(rows_b))
    if k == 0:
        return None
    fa = [abs(float(r["right_fx"])) for r in rows_a[:k]]
    fb = [abs(float(r["right_fx"])) for r in rows_b[:k]]
    ba = [int(r["broken_bonds"]) for r in rows_a[:k]]
    bb = [int(r["broken_bonds"]) for r in rows_b[:k]]
    equal = next((i for i in range(k) if ba[i] != bb[i]), k)
    rel = [abs(x - y) / max(abs(x), 1e-300) for x, y in zip(fa[:equal], fb[:equal])]
    return {"methods": [a, b], "rows_compared": k, "rows_with_equal_broken_bond_count": equal,
            "max_relative_load_difference_while_equal": max(rel) if rel else None,
            f"{a}_time_to_row_{k}_s": float(rows_a[k - 1]["wall_seconds"]),
            f"{b}_time_to_row_{k}_s": float(rows_b[k - 1]["wall_seconds"]),
            f"{a}_iterations_to_row_{k}": sum(int(r["iterations"]) for r in rows_a[:k]),
            f"{b}_iterations_to_row_{k}": sum(int(r["iterations"]) for r in rows_b[:k])}


def run_one(binary, n, method, cap, threads, work, trace=False, config=None):
    return finish_one(start_one(binary, n, method, threads, work, trace, config), cap, trace)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(ROOT, "build/release/lpm-dr"))
    ap.add_argument("--sizes", default="1,2")
    ap.add_argument("--methods", default="adr,newton-factor")
    ap.add_argument("--cap", type=float, default=3600)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--work", default="/tmp/lpm_bench_failure")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench/results/failure_family.json"))
    ap.add_argument("--plot", default=os.path.join(ROOT, "docs/img/bench_failure_time.png"))
    ap.add_argument("--together", action="store_true")
    ap.add_argument("--trace", action="store_true")
    ap.add_argument("--config", default=None)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    results = []
    if os.path.exists(a.out):
        with open(a.out) as f:
            results = json.load(f).get("runs", [])
    comparisons = []

    def save():
        os.makedirs(os.path.dirname(a.out), exist_ok=True)
        with open(a.out + ".tmp", "w") as f:
            doc = {"machine": os.uname().nodename, "threads": a.threads, "cap_s": a.cap,
                   "runs": results}
            if comparisons:
                doc["same_path"] = comparisons
            json.dump(doc, f, indent=1)
        os.replace(a.out + ".tmp", a.out)

    for n in [int(s) for s in a.sizes.split(",")]:
        methods = a.methods.split(",")
        if a.together:
            started = [start_one(a.binary, n, m, a.threads, a.work, a.trace, a.config)
                       for m in methods]
            done = [finish_one(r, a.cap, a.trace) for r in started]
        else:
            done = [run_one(a.binary, n, m, a.cap, a.threads, a.work, a.trace, a.config)
                    for m in methods]
        for (r, _), method in zip(done, methods):
            print(json.dumps(r), flush=True)
            results = [x for x in results if not (x["n"] == n and x["method"] == method)] + [r]
        for i in range(len(done)):
            for j in range(i + 1, len(done)):
                c = same_path(methods[i], done[i][1], methods[j], done[j][1])
                if c:
                    c["n"] = n
                    comparisons.append(c)
                    print(json.dumps(c), flush=True)
        save()
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4.2))
        for method, mk in (("adr", "o"), ("newton-pcg", "^"), ("newton-factor", "s"),
                           ("newton-amg", "D")):
            pts = sorted((r["particles"], r) for r in results
                         if r["method"] == method and r.get("particles"))
            if not pts:
                continue
            xs = [p for p, _ in pts]
            ys = [r["t_end_s"] if r["finished"] else r["wall_s"] for _, r in pts]
            ax.loglog(xs, ys, mk + "-", label=method)
            for (p, r), y in zip(pts, ys):
                if not r["finished"]:
                    ax.annotate("cap", (p, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
        ax.set_xlabel("particles")
        ax.set_ylabel("wall time to final failure [s] (2 threads)")
        ax.set_title("open-hole [0/90]s family, 50 % load drop")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(a.plot + ".tmp.png", dpi=120)
        os.replace(a.plot + ".tmp.png", a.plot)


if __name__ == "__main__":
    sys.exit(main())
