#!/usr/bin/python3
"""Self-check of tools/plot_history.py, tools/plot_damage.py and tools/plot_dcb.py (not in CTest).

    tools/test_plots.py [BINARY]      # BINARY: lpm-dr (default build/release/lpm-dr)

Runs a tiny [90/0] coupon to first transverse cracking three times (~1 s each, in a temporary
directory): with damage_by_family snapshots, with plain damage snapshots and without snapshots.
Then checks that both tools write non-empty PNGs (one and several runs, other columns, a given
.vtu, the family fields, mean and max), that the .vtu reader agrees with the run (particle count,
lattice positions, ply indices, damage in [0, 1] and non-zero exactly when bonds broke), and the
error paths (exit 2 with a message that says what to do): missing directory, unknown column,
wrong number of labels, no snapshot, field not written, truncated file.
Exit status: 0 all passed, 1 a check failed, 2 no binary.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

TOOLS = Path(__file__).resolve().parent
ROOT = TOOLS.parent
HISTORY = TOOLS / "plot_history.py"
DAMAGE = TOOLS / "plot_damage.py"
DCB = TOOLS / "plot_dcb.py"

SCENE = {
    "title": "tiny [90/0] coupon",
    "units": "mm-N-MPa",
    "lattice": {"radius": 0.0625},
    "materials": {
        "IM7/8552": {
            "E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290, "G23": 3500,
            "nu12": 0.32, "nu13": 0.32, "nu23": 0.30,
            "failure": {"criterion": "strength", "Xt": 2326, "Yt": 62.3, "S12": 92.3},
        }
    },
    "laminate": {
        "plies": [{"material": "IM7/8552", "angle": 90, "thickness": 0.25},
                  {"material": "IM7/8552", "angle": 0, "thickness": 0.25}],
        "interface": {"failure": {"criterion": "strength", "Zt": 62.3, "S13": 92.3}},
    },
    "specimen": {"length": 2.0, "width": 0.5},
    "boundary": [
        {"name": "left", "region": {"face": "x-"}, "fix": ["x"]},
        {"name": "pin_z", "region": {"box": [[0, 0, 0], [0.125, 0.5, 0.0625]]}, "fix": ["z"]},
        {"name": "pin_y", "region": {"box": [[0, 0.1875, 0], [0.125, 0.3125, 0.5]]}, "fix": ["y"]},
        {"name": "right", "region": {"face": "x+"}, "displacement": {"x": 0.018}},
    ],
    "loading": {"increments": 6},
    "solver": {"tolerance": 1e-4},
    "failure": {"enabled": True, "stop_at_load_fraction": 0.5, "max_rebalances": 200},
    "output": {"vtk_every": 3, "checkpoint_every": 0,
               "fields": ["displacement", "damage", "damage_by_family", "ply"]},
}

failures: list[str] = []


def check(ok: bool, what: str) -> None:
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        failures.append(what)


def run(*args, expect: int = 0, contains: str | None = None) -> subprocess.CompletedProcess:
    p = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    what = " ".join(Path(str(a)).name if i == 0 else str(a) for i, a in enumerate(args))
    ok = p.returncode == expect and (contains is None or contains in p.stderr + p.stdout)
    check(ok, f"{what}  -> exit {p.returncode}" + (f", says '{contains}'" if contains else ""))
    if not ok:
        print("      stdout: " + p.stdout.strip().replace("\n", "\n              "))
        print("      stderr: " + p.stderr.strip().replace("\n", "\n              "))
    return p


def png_ok(path: Path, what: str) -> None:
    good = path.is_file() and path.stat().st_size > 5000 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    size = path.stat().st_size if path.is_file() else 0
    check(good, f"{what}: {path.name} is a PNG ({size} bytes)")


def simulate(binary: Path, work: Path, name: str, output: dict) -> Path:
    scene = json.loads(json.dumps(SCENE))
    scene["output"].update(output)
    config = work / f"{name}.json"
    config.write_text(json.dumps(scene, indent=1))
    out = work / name
    p = subprocess.run([str(binary), "--config", str(config), "--output", str(out), "--threads", "1", "--quiet"],
                       capture_output=True, text=True)
    check(p.returncode == 0 and (out / "history.csv").is_file(), f"lpm-dr run '{name}' (exit {p.returncode})")
    if p.returncode != 0:
        print(p.stdout + p.stderr)
    return out


def check_reader(full: Path) -> None:
    """The hand-written .vtu parser against what the run says independently."""
    import numpy as np
    sys.path.insert(0, str(TOOLS))
    from plot_damage import last_snapshot, read_vtu

    summary = json.loads((full / "summary.json").read_text())
    vtu = last_snapshot(full / "vtk" / "series.pvd")
    check(vtu.name == f"snapshot_{SCENE['loading']['increments']:06d}.vtu" or summary.get("broken_bonds", 0) > 0,
          f"last snapshot of the series: {vtu.name}")
    snap = read_vtu(vtu)
    pd = snap["point_data"]
    n = len(snap["points"])
    check(n == summary["particles"], f"reader: {n} points, summary says {summary['particles']} particles")
    check(sorted(pd) == ["damage", "damage_fibre", "damage_interface", "damage_matrix", "damage_shear",
                         "displacement", "ply"], f"reader: arrays {sorted(pd)}")
    ref = snap["points"] - pd["displacement"]
    spacing = 2 * SCENE["lattice"]["radius"]
    grid = (ref - spacing / 2) / spacing
    check(np.allclose(grid, np.rint(grid), atol=1e-9), "reader: points minus displacement lie on the lattice")
    check(set(np.unique(pd["ply"]).tolist()) == {0, 1}, "reader: ply indices 0 and 1")
    z_ok = np.all((ref[:, 2] < 0.25) == (pd["ply"] == 0))
    check(bool(z_ok), "reader: ply 0 is the bottom half")
    d = pd["damage"]
    broken = summary.get("broken_bonds", 0)
    check(bool(np.all((d >= 0) & (d <= 1))), "reader: damage in [0, 1]")
    check((d.max() > 0) == (broken > 0), f"reader: max damage {d.max():.3g} with {broken} broken bonds")
    check(snap["time"] is not None and snap["time"] == float(vtu.stem.split("_")[1]),
          f"reader: TimeValue {snap['time']} matches the file name")


def main(argv: list[str]) -> int:
    binary = Path(argv[0]) if argv else ROOT / "build" / "release" / "lpm-dr"
    if not binary.is_file():
        print(f"test_plots: no lpm-dr binary at '{binary}' (usage: tools/test_plots.py BINARY)", file=sys.stderr)
        return 2
    binary = binary.resolve()
    work = Path(tempfile.mkdtemp(prefix="lpm_test_plots_"))
    try:
        full = simulate(binary, work, "family", {})
        plain = simulate(binary, work, "plain", {"fields": ["displacement", "damage", "ply"]})
        nosnap = simulate(binary, work, "nosnap", {"vtk_every": 0})
        if failures:
            return 1

        # plot_history
        run(HISTORY, full)
        png_ok(full / "history.png", "history, default columns")
        run(HISTORY, full, plain, "--label", "family", "plain", "--bonds", "--png", work / "two.png")
        png_ok(work / "two.png", "history, two runs overlaid, bonds panel")
        run(HISTORY, full, "--x", "load_factor", "--y", "strain_energy", "--png", work / "energy.png")
        png_ok(work / "energy.png", "history, other columns")
        run(HISTORY, full, "--x", "no_such_column", "--png", work / "x.png", expect=2, contains="no column")
        run(HISTORY, work / "missing", expect=2, contains="does not exist")
        run(HISTORY, full, plain, "--label", "one", expect=2, contains="--label")
        empty = work / "empty"
        empty.mkdir()
        (empty / "history.csv").write_text((full / "history.csv").read_text().splitlines()[0] + "\n")
        run(HISTORY, empty, expect=2, contains="no rows")

        # plot_damage
        run(DAMAGE, full)
        png_ok(full / "damage.png", "damage map, last snapshot")
        run(DAMAGE, full, "--field", "damage_matrix", "--reduce", "mean", "--png", work / "matrix.png")
        png_ok(work / "matrix.png", "damage_matrix map, mean through thickness")
        vtus = sorted((full / "vtk").glob("snapshot_*.vtu"))
        run(DAMAGE, vtus[0], "--field", "damage_interface")
        png_ok(vtus[0].with_name(vtus[0].stem + "_damage_interface.png"), "given .vtu")
        run(DAMAGE, full, "--deformed", "--png", work / "deformed.png")
        png_ok(work / "deformed.png", "deformed positions")
        run(DAMAGE, plain, "--field", "damage_matrix", expect=2, contains='add "damage_by_family" to output.fields')
        run(DAMAGE, plain, "--field", "damage_typo", expect=2, contains="damage_matrix")
        run(DAMAGE, nosnap, expect=2, contains="output.vtk_every")
        run(DAMAGE, empty, expect=2, contains="no VTK snapshot")
        broken = work / "truncated.vtu"
        data = vtus[-1].read_bytes()
        broken.write_bytes(data[: len(data) - 4000])
        run(DAMAGE, broken, expect=2, contains="truncated")

        # plot_dcb: a synthetic DCB history (linear to 3 N at 0.16 mm opening, then falling)
        dcb = work / "dcb"
        dcb.mkdir()
        lines = ["increment,top_uz,top_fz"]
        for k in range(1, 21):
            uz = 0.01 * k
            lines.append(f"{k},{uz},{min(37.5 * uz, 3.0 * (0.08 / uz) ** 0.5 if uz > 0.08 else 37.5 * uz)}")
        (dcb / "history.csv").write_text("\n".join(lines) + "\n")
        run(DCB, dcb, "--png", work / "dcb.png", "--g-eff", "0.16")
        png_ok(work / "dcb.png", "DCB against beam theory")
        run(DCB, dcb, dcb, "--label", "one", expect=2, contains="--label")
        run(DCB, full, expect=2, contains="top_uz")
        run(DCB, work / "missing", expect=2, contains="output directory")

        check_reader(full)
    finally:
        if failures:
            print(f"test_plots: files kept in {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    print(f"test_plots: {len(failures)} check(s) failed" if failures else "test_plots: all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
