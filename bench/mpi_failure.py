#!/usr/bin/env python3
"""A failure run in 1 x 1, 1 x 2 (threads) and 2 x 1 (processes) layouts, side by side
(docs/distributed.md, "Failure across processes: measured").

Runs the whole scene (default tests/distributed/open_hole_failure.json: ADR with the failure
protocol) with `mpirun -np P build/mpi/lpm-dr --threads T` in each layout, alternating the
layouts for --repeats rounds so that all see the same machine, and reports per layout the wall
time, the rows and iterations (deterministic: the same in every layout), the time per row, and
process 0's message counts and the seconds it spent in them (waiting included). Every layout's
history.csv must equal the first one's in every column but wall_seconds. Writes one JSON file.
Usage: bench/mpi_failure.py --build build/mpi [--config FILE] [--repeats 2] [--json FILE]
"""
import argparse
import csv
import json
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile


def env():
    e = dict(os.environ, OMP_WAIT_POLICY="passive")
    if os.geteuid() == 0:
        e.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    return e


def history(directory):
    with open(directory / "history.csv", newline="") as f:
        rows = list(csv.reader(f))
    keep = [k for k, name in enumerate(rows[0]) if name != "wall_seconds"]
    return [[row[k] for k in keep] for row in rows]


REPORT = re.compile(r": (\d+) particles, (\d+) rows, (\d+) iterations, ([0-9.]+) s")
MESSAGES = re.compile(r"process 0's messages: (\d+) ghost exchanges \(([0-9.]+) s\), (\d+) flag "
                      r"merges \(([0-9.]+) s\), (\d+) scalar reductions \(([0-9.]+) s\), block "
                      r"sums ([0-9.]+) s")


def run(build, config, processes, threads, out):
    cmd = ["mpirun", "--oversubscribe", "-np", str(processes), str(build / "lpm-dr"), "--config",
           config, "--output", str(out), "--threads", str(threads), "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env())
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
    m, c = REPORT.search(r.stdout), MESSAGES.search(r.stdout)
    if not m or not c:
        sys.exit(f"no closing report in:\n{r.stdout}")
    rows, seconds = int(m.group(2)), float(m.group(4))
    return {"particles": int(m.group(1)), "rows": rows, "iterations": int(m.group(3)),
            "wall_seconds": seconds, "ms_per_row": 1e3 * seconds / rows,
            "ms_per_iteration": 1e3 * seconds / int(m.group(3)),
            "ghost_exchanges": int(c.group(1)), "exchange_seconds": float(c.group(2)),
            "flag_merges": int(c.group(3)), "merge_seconds": float(c.group(4)),
            "scalar_reductions": int(c.group(5)), "reduction_seconds": float(c.group(6)),
            "block_sum_seconds": float(c.group(7)), "load_average": os.getloadavg()[0]}


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--build", default="build/mpi")
    p.add_argument("--config", default="tests/distributed/open_hole_failure.json")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--json", default="bench/results/mpi_failure.json")
    args = p.parse_args()
    build = pathlib.Path(args.build)
    layouts = {"1x1": (1, 1), "1x2": (1, 2), "2x1": (2, 1)}
    runs = {name: [] for name in layouts}
    reference = None
    load_at_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(args.repeats):
            for name, (processes, threads) in layouts.items():
                out = pathlib.Path(tmp) / f"{name}_{repeat}"
                result = run(build, args.config, processes, threads, out)
                rows = history(out)
                if reference is None:
                    reference = rows
                elif rows != reference:
                    sys.exit(f"{name}: history.csv differs from the first layout's")
                runs[name].append(result)
                print(f"{name}: {result['wall_seconds']:.2f} s, {result['rows']} rows, "
                      f"{result['ms_per_row']:.0f} ms per row, load {result['load_average']:.1f}",
                      flush=True)
    summary = {}
    for name, results in runs.items():
        summary[name] = {
            "median_wall_seconds": statistics.median(r["wall_seconds"] for r in results),
            "median_ms_per_row": statistics.median(r["ms_per_row"] for r in results),
            "rows": results[0]["rows"], "iterations": results[0]["iterations"],
        }
    ratio = summary["2x1"]["median_wall_seconds"] / summary["1x2"]["median_wall_seconds"]
    doc = {"config": args.config, "repeats": args.repeats, "load_average_at_start": load_at_start,
           "cores": os.cpu_count(), "runs": runs, "summary": summary,
           "ratio_2x1_over_1x2": ratio,
           "note": "wall times on a shared 2-core machine (other engineers' jobs running): "
                   "indicative; rows and iterations are deterministic"}
    pathlib.Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
    for name, s in summary.items():
        print(f"{name}: median {s['median_wall_seconds']:.2f} s, {s['median_ms_per_row']:.0f} ms "
              f"per row ({s['rows']} rows, {s['iterations']} iterations)")
    print(f"2x1 / 1x2 = {ratio:.3f}; written {args.json}")


if __name__ == "__main__":
    main()
