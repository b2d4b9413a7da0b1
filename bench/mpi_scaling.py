#!/usr/bin/env python3
"""1 process x 2 threads against 2 processes x 1 thread (and 1 x 1), side by side
(docs/distributed.md).

The scene is --config (default configs/open_hole_coupon.json, about 1.3e5 particles) made elastic
for ADR: failure off, solver.method adr, no VTK or checkpoints. bench_distributed runs a fixed
number of ADR sweeps of its first increment in each layout, alternating A B A B ... so that both
see the same machine; the ratio is of the medians. bench_halo compares the engine's ghost exchange
with PETSc DMDA's on the same grid with 2 processes. Writes one JSON file.
Usage: bench/mpi_scaling.py --build build/mpi [--sweeps 300] [--repeats 3] [--json FILE]
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile


def env():
    e = dict(os.environ, OMP_WAIT_POLICY="passive")
    if os.geteuid() == 0:
        e.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    return e


def elastic_copy(config, directory):
    text = pathlib.Path(config).read_text()
    scene = json.loads("\n".join(l for l in text.splitlines() if not l.lstrip().startswith("//")))
    scene["failure"] = {"enabled": False}
    scene["solver"]["method"] = "adr"
    scene["output"] = {"directory": str(directory / "out"), "vtk_every": 0, "checkpoint_every": 0}
    path = directory / "elastic.json"
    path.write_text(json.dumps(scene, indent=1))
    return path


def run_json(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env())
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    return json.loads(r.stdout)


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--build", default="build/mpi")
    p.add_argument("--config", default="configs/open_hole_coupon.json")
    p.add_argument("--sweeps", type=int, default=300)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--json", default="bench/results/mpi_scaling.json")
    args = p.parse_args()
    bench = pathlib.Path(args.build) / "bench"
    load_at_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        scene = str(elastic_copy(args.config, pathlib.Path(tmp)))
        layouts = {"1x1": (1, 1), "1x2": (1, 2), "2x1": (2, 1)}
        runs = {name: [] for name in layouts}
        for _ in range(args.repeats):
            for name, (ranks, threads) in layouts.items():
                rec = run_json(["mpirun", "--oversubscribe", "-np", str(ranks),
                                str(bench / "bench_distributed"), "--config", scene, "--sweeps",
                                str(args.sweeps), "--threads", str(threads)])
                runs[name].append(rec)
                print(f"{name}: {rec['seconds_per_sweep'] * 1e3:.2f} ms per sweep", flush=True)
        halo = None
        if (bench / "bench_halo").exists():
            halo = run_json(["mpirun", "--oversubscribe", "-np", "2", str(bench / "bench_halo"),
                             "--config", scene, "--repeats", "200"])
    medians = {n: statistics.median(r["seconds_per_sweep"] for r in runs[n]) for n in runs}
    residuals = {n: sorted({r["residual_after_sweeps"] for r in runs[n]}) for n in runs}
    result = {
        "config": args.config,
        "scene": "elastic copy: failure off, solver.method adr, no VTK/checkpoints",
        "sweeps": args.sweeps,
        "repeats": args.repeats,
        "load_average_at_start": load_at_start,
        "load_average_at_end": os.getloadavg()[0],
        "median_seconds_per_sweep": medians,
        "ratio_2x1_over_1x2": medians["2x1"] / medians["1x2"],
        "target": "2x1 no slower than 1x2 by more than 20 % (ratio <= 1.2)",
        "residual_after_sweeps": residuals,
        "runs": runs,
        "halo_exchange_engine_vs_petsc_dmda": halo,
    }
    pathlib.Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: result[k] for k in ("median_seconds_per_sweep", "ratio_2x1_over_1x2",
                                             "residual_after_sweeps")}, indent=2))


if __name__ == "__main__":
    main()
