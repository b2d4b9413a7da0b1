#!/usr/bin/python3
"""Load–displacement curve of one or more lpm-dr runs (PNG), from OUT_DIR/history.csv.

    tools/plot_history.py OUT_DIR [OUT_DIR ...] [--png FILE] [--x COLUMN] [--y COLUMN]
                          [--label TEXT ...] [--bonds] [--abs] [--title TEXT]

By default the curve is the loaded group's mean displacement against its reaction force along
the loaded component (`loaded_group` / `loaded_component` of OUT_DIR/summary.json, e.g.
`right_ux` and `right_fx`; without a summary, the first group whose displacement is prescribed in
the config, else the first group with a non-zero force column). `--x`/`--y` take any history.csv
column name (`--x load_factor`, `--y strain_energy`, ...).

Every history row is a point of the curve: the converged state of each load step, every
re-equilibration after bonds broke (same displacement, lower force: the vertical drops) and the
sub-steps of cut-back (bisected) increments. The curve starts at the unloaded state (0, 0). Rows
in which bonds broke are marked (x), the peak of the y column with a dot. `--bonds` adds a second
panel: cumulative broken bonds per family group (fibre / matrix / shear / interface) against the
history row (cascades happen at one load, so against the displacement they would be vertical),
with the y column in grey on a second axis. Several OUT_DIRs are overlaid (labels: `--label` once per run, else the summary's title
or the directory name). Axis units come from summary.json `units` (or the config's).

Writes --png (default OUT_DIR/history.png for one run, history_compare.png in the current
directory for several). Exit status: 0 written, 2 bad input (no history.csv, unknown column, ...).
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FAMILIES = ("fibre", "matrix", "shear", "interface")
FAMILY_COLOURS = {"fibre": "tab:blue", "matrix": "tab:orange", "shear": "tab:green", "interface": "tab:red"}
# Columns whose unloaded-state value is not 0 or not meaningful: no origin point is prepended.
NO_ORIGIN = {"increment", "iterations", "residual", "wall_seconds", "bonds_broken_in_row"}


class InputProblem(Exception):
    """Bad input: printed as 'plot_history: ...' and exit status 2."""


# ---------------------------------------------------------------------------------------------
# Run data
# ---------------------------------------------------------------------------------------------


def strip_json_comments(text: str) -> str:
    """The scene parser accepts // and /* */ comments (outside strings); json does not."""
    out, i, n, in_string = [], 0, len(text), False
    while i < n:
        c = text[i]
        if in_string:
            out.append(c)
            if c == "\\" and i + 1 < n:
                out.append(text[i + 1])
                i += 1
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
            out.append(c)
        elif text.startswith("//", i):
            while i < n and text[i] != "\n":
                i += 1
            continue
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            i = n if end < 0 else end + 2
            continue
        else:
            out.append(c)
        i += 1
    return "".join(out)


def load_config(out_dir: Path, summary: dict, explicit: str | None = None) -> dict | None:
    """The run's scene (summary.json 'config', tried as given, from the repository and the output
    directory's parent); None when it cannot be found or read."""
    candidates = []
    if explicit:
        candidates.append(Path(explicit))
    name = summary.get("config")
    if name:
        p = Path(name)
        candidates += [p] if p.is_absolute() else [p, ROOT / p, out_dir / p, out_dir.parent / p]
    for p in candidates:
        try:
            return json.loads(strip_json_comments(p.read_text()))
        except (OSError, ValueError):
            continue
    if explicit:
        raise InputProblem(f"cannot read the config '{explicit}'")
    return None


def read_summary(out_dir: Path) -> dict:
    try:
        return json.loads((out_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return {}


def read_history(out_dir: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    path = out_dir / "history.csv"
    if not path.is_file():
        if not out_dir.exists():
            raise InputProblem(f"'{out_dir}' does not exist")
        raise InputProblem(f"'{path}' does not exist (is '{out_dir}' an lpm-dr output directory?)")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise InputProblem(f"'{path}' is empty")
    header = rows[0]
    body = [r for r in rows[1:] if len(r) == len(header)]  # a torn last line of a running job
    if not body:
        raise InputProblem(f"'{path}' has no rows yet (the run wrote only the header)")
    try:
        values = np.array([[float(v) for v in r] for r in body])
    except ValueError as e:
        raise InputProblem(f"'{path}': {e}") from None
    return header, {name: values[:, k] for k, name in enumerate(header)}


def group_names(header: list[str]) -> list[str]:
    return [c[: -len("_ux")] for c in header if c.endswith("_ux")]


def default_columns(header, data, summary, config) -> tuple[str, str]:
    group, comp = summary.get("loaded_group"), summary.get("loaded_component")
    if not group and config:
        for g in config.get("boundary", []):
            disp = g.get("displacement") or {}
            if disp:
                group = g.get("name")
                comp = max(disp, key=lambda a: abs(float(disp[a])))
                break
    if not group:
        for g in group_names(header):
            for a in "xyz":
                col = f"{g}_f{a}"
                if col in data and np.any(data[col] != 0):
                    group, comp = g, a
                    break
            if group:
                break
    if not group:
        raise InputProblem("cannot tell the loaded group (no summary.json, no config, no non-zero force "
                           "column); give --x and --y")
    return f"{group}_u{comp}", f"{group}_f{comp}"


def unit_system(summary: dict, config: dict | None) -> str | None:
    return summary.get("units") or (config or {}).get("units")


def axis_label(column: str, units: str | None) -> str:
    length, force, energy = {"SI": ("m", "N", "J"), "mm-N-MPa": ("mm", "N", "N·mm")}.get(units, (None, None, None))

    def with_unit(text, unit):
        return f"{text} [{unit}]" if unit else text

    for a in "xyz":
        if column.endswith(f"_u{a}"):
            return with_unit(f"{column[:-3]}: displacement u{a}", length)
        if column.endswith(f"_f{a}"):
            return with_unit(f"{column[:-3]}: force F{a}", force)
    if column in ("strain_energy", "external_work", "released_energy", "relaxation_loss"):
        return with_unit(column.replace("_", " "), energy)
    if column == "wall_seconds":
        return "wall time [s]"
    return column.replace("_", " ")


class Run:
    def __init__(self, out_dir: str, config_path: str | None = None):
        self.dir = Path(out_dir)
        self.header, self.data = read_history(self.dir)
        self.summary = read_summary(self.dir)
        self.config = load_config(self.dir, self.summary, config_path)
        self.units = unit_system(self.summary, self.config)
        self.increments = self.summary.get("increments") or (self.config or {}).get("loading", {}).get("increments")

    def column(self, name: str) -> np.ndarray:
        if name not in self.data:
            raise InputProblem(f"'{self.dir / 'history.csv'}' has no column '{name}'; columns: " + ", ".join(self.header))
        return self.data[name]

    def sub_step_rows(self) -> np.ndarray:
        """Rows at a load factor between increments: the sub-steps of a cut-back increment."""
        lf = self.data["load_factor"]
        if not self.increments:
            return np.zeros(len(lf), dtype=bool)
        k = lf * self.increments
        return np.abs(k - np.rint(k)) > 1e-9


# ---------------------------------------------------------------------------------------------
# Plot
# ---------------------------------------------------------------------------------------------


def plot(runs: list[Run], labels: list[str], xcol: str, ycol: str, png: Path, with_bonds: bool, magnitude: bool,
         title: str | None) -> None:
    panels = 2 if with_bonds else 1
    fig, axes = plt.subplots(panels, 1, figsize=(7.5, 4.8 if panels == 1 else 7.6), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 2]} if panels == 2 else None)
    ax = axes[0, 0]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (run, label) in enumerate(zip(runs, labels)):
        colour = colours[k % len(colours)]
        x, y = run.column(xcol).copy(), run.column(ycol).copy()
        if magnitude:
            x, y = np.abs(x), np.abs(y)
        origin = xcol not in NO_ORIGIN and ycol not in NO_ORIGIN
        cx, cy = (np.concatenate([[0.0], x]), np.concatenate([[0.0], y])) if origin else (x, y)
        broke = run.data.get("bonds_broken_in_row", np.zeros(len(x))) > 0
        n_sub = int(np.count_nonzero(run.sub_step_rows()))
        info = f"{len(x)} rows, {int(np.count_nonzero(broke))} with breaks"
        if n_sub:
            info += f", {n_sub} cut-back sub-steps"
        ax.plot(cx, cy, "-", color=colour, lw=1.3, label=f"{label} ({info})")
        if np.any(broke):
            ax.plot(x[broke], y[broke], "x", color=colour, ms=4, mew=0.9, alpha=0.8)
        peak = int(np.argmax(np.abs(y)))
        ax.plot([x[peak]], [y[peak]], "o", color=colour, ms=6, mfc="white", mew=1.5)
        right = x[peak] > 0.7 * np.max(x) if np.max(x) > np.min(x) else False
        ax.annotate(f"peak {y[peak]:.4g}", (x[peak], y[peak]), textcoords="offset points",
                    xytext=(-8, 6) if right else (6, 6), ha="right" if right else "left", fontsize=8, color=colour)
        if with_bonds:
            # Against the history row: cascades of breaks happen at one load, so against the
            # displacement they would be vertical lines.
            bx = axes[1, 0]
            rows = np.arange(1, len(x) + 1)
            for fam in FAMILIES:
                col = f"broken_{fam}"
                if col not in run.data or not np.any(run.data[col]):
                    continue
                style = "-" if len(runs) == 1 else ["-", "--", ":", "-."][k % 4]
                bx.step(rows, run.data[col], style, where="post", color=FAMILY_COLOURS[fam], lw=1.3,
                        label=fam if len(runs) == 1 else f"{fam} ({label})")
            if len(runs) == 1:
                tx = bx.twinx()
                tx.plot(rows, y, "-", color="0.55", lw=1.0)
                tx.set_ylabel(axis_label(ycol, run.units) + (" (magnitude)" if magnitude else ""), color="0.45",
                              fontsize=8)
                tx.tick_params(axis="y", colors="0.45", labelsize=8)
    # Legend proxies for the markers.
    ax.plot([], [], "x", color="0.3", ms=4, label="row with broken bonds")
    ax.plot([], [], "o", color="0.3", mfc="white", ms=6, label="peak")
    ax.set_ylabel(axis_label(ycol, runs[0].units) + (" (magnitude)" if magnitude else ""))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if title is None:
        title = runs[0].summary.get("title", runs[0].dir.name) if len(runs) == 1 else "load–displacement"
    ax.set_title(title)
    ax.set_xlabel(axis_label(xcol, runs[0].units) + (" (magnitude)" if magnitude else ""))
    if with_bonds:
        bx = axes[1, 0]
        bx.set_xlabel("history row (every re-equilibration)" + ("; grey: " + ycol if len(runs) == 1 else ""))
        bx.set_ylabel("broken bonds (cumulative)")
        bx.grid(True, alpha=0.3)
        if bx.get_legend_handles_labels()[0]:
            bx.legend(fontsize=8, loc="upper left")
        else:
            bx.text(0.5, 0.5, "no broken bonds", transform=bx.transAxes, ha="center", va="center", color="0.4")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=130)
    plt.close(fig)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="plot_history.py", description=__doc__.split("\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="\n".join(__doc__.split("\n")[4:]))
    parser.add_argument("out_dirs", nargs="+", metavar="OUT_DIR", help="lpm-dr output directory (history.csv)")
    parser.add_argument("--png", help="output PNG (default OUT_DIR/history.png, or ./history_compare.png)")
    parser.add_argument("--x", help="history.csv column on the x axis (default: loaded group's displacement)")
    parser.add_argument("--y", help="history.csv column on the y axis (default: loaded group's reaction force)")
    parser.add_argument("--label", nargs="+", action="extend", default=None, help="one legend label per OUT_DIR")
    parser.add_argument("--bonds", action="store_true", help="second panel: cumulative broken bonds per family group")
    parser.add_argument("--abs", action="store_true", help="plot magnitudes (e.g. compression as positive)")
    parser.add_argument("--title", help="plot title (default: the summary's title)")
    parser.add_argument("--config", help="scene file, if summary.json's 'config' path does not resolve")
    args = parser.parse_args(argv)
    try:
        runs = [Run(d, args.config) for d in args.out_dirs]
        if args.label is not None and len(args.label) != len(runs):
            raise InputProblem(f"{len(args.label)} --label values for {len(runs)} OUT_DIRs")
        xcol, ycol = args.x, args.y
        if xcol is None or ycol is None:
            dx, dy = default_columns(runs[0].header, runs[0].data, runs[0].summary, runs[0].config)
            xcol, ycol = xcol or dx, ycol or dy
        for run in runs:
            run.column(xcol), run.column(ycol)
        if args.label is not None:
            labels = args.label
        else:
            titles = [r.summary.get("title") for r in runs]
            unique = all(titles) and len(set(titles)) == len(titles)
            labels = titles if unique else [r.dir.name or str(r.dir) for r in runs]
        png = Path(args.png) if args.png else (runs[0].dir / "history.png" if len(runs) == 1
                                               else Path("history_compare.png"))
        plot(runs, labels, xcol, ycol, png, args.bonds, args.abs, args.title)
    except InputProblem as e:
        print(f"plot_history: {e}", file=sys.stderr)
        return 2
    print(f"plot_history: wrote {png} ({xcol} vs {ycol}, {len(runs)} run(s))")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
