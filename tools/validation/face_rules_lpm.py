#!/usr/bin/python3
"""The free-face rules measured with lpm-dr itself (issue 15 item 4, docs/validation/free_edge.md §5).

    tools/validation/face_rules_lpm.py [--only strip,bending] [--rules off,twin,mirror] [--force]

Runs build/release/lpm-dr with lattice.surface_correction = "off", "twin" and "mirror" on

* strip:   the free-edge strips of configs/validation/free_edge/ (finite strips, N2 layers long, the
           scenes of tools/validation/free_edge.py), compared with the CalculiX model stored in
           docs/validation/free_edge.json at the same points (width contraction dW, thickness change
           dH at the edge column); "off" and "twin" are lpm-dr's runs stored there (plain and
           corrected), rerun for the two cheapest cases;
* bending: the cylindrical-bending and square-plate scenes of tools/verify ([0/90/0] and
           [0/90/90/0], Pagano's exact solutions), at the resolutions docs/verification.md uses
           (the plates up to ~30 000 particles).

and writes docs/validation/face_rules_lpm.json and prints the tables of docs/validation/free_edge.md
§5 and docs/surface_correction.md.  The prototype of the same rules (tools/validation/face_rules.py) is
an independent linear model; this is the engine.  lpm-dr runs with --threads 1 and OMP_WAIT_POLICY=passive;
runs are cached in build/validation/free_edge/<case>/<rule>_N<N2>/ and build/verify/<case>_<rule>/.
"""
from __future__ import annotations

import argparse
import importlib.machinery
import importlib.util
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools" / "validation"))
import free_edge as FEV  # noqa: E402  (tools/validation/free_edge.py: scenes, runs, measures)


def load_verify():
    loader = importlib.machinery.SourceFileLoader("lpm_verify", str(ROOT / "tools" / "verify"))
    spec = importlib.util.spec_from_loader("lpm_verify", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


STORED = {"off": "plain", "twin": "corrected"}
RERUN = {"0-90s_WH1.5_n2", "90-0s_WH1.5_n2"}


def strips(rules, force, log=print):
    stored = json.loads((ROOT / "docs" / "validation" / "free_edge.json").read_text())["cases"]
    out = []
    for name, c in FEV.all_cases().items():
        if name not in stored:
            continue
        ref = stored[name]
        N2, R, W, H = c["N2"], ref["R"], ref["W"], ref["H"]
        rec = {"case": name, "stack": ref["stack"], "WH": c["WH"], "n": c["n"], "N2": N2,
               "fe_dW": ref["fe"]["dW"], "fe_dH_edge": ref["fe"]["dH_edge"], "rules": {}}
        for rule in rules:
            if rule in STORED and name not in RERUN:
                # lpm-dr's own runs of tools/validation/free_edge.py (plain = "off", corrected =
                # "twin"); RERUN repeats one case to show they are reproduced.
                cmp = ref["compare"][STORED[rule]]
                run = ref["runs"][f"{STORED[rule]}_N{N2}"]
                rec["rules"][rule] = {k: cmp[k] for k in ("dW_err_pct", "dH_edge_err_pct", "szz_rms_err_pct_of_max",
                                                          "syz_rms_err_pct_of_max")}
                rec["rules"][rule].update(particles=run["particles"], iterations=run["iterations"],
                                          wall_seconds=run["wall_seconds"], source="docs/validation/free_edge.json")
                continue
            sc = FEV.scene(c["stack"], c["WH"], c["n"], N2)
            sc["lattice"]["surface_correction"] = rule
            run = FEV.run_lpm(name, f"{rule}_N{N2}", sc, force)
            lat = FEV.lattice_measures(FEV.load_section(name, f"{rule}_N{N2}"), W, H, R)
            cmp = FEV.compare(lat, ref["fe"], H, R)
            rec["rules"][rule] = {"dW_err_pct": cmp["dW_err_pct"], "dH_edge_err_pct": cmp["dH_edge_err_pct"],
                                  "szz_rms_err_pct_of_max": cmp["szz_rms_err_pct_of_max"],
                                  "syz_rms_err_pct_of_max": cmp["syz_rms_err_pct_of_max"],
                                  "particles": run["particles"], "iterations": run["iterations"],
                                  "wall_seconds": run["wall_seconds"]}
            log(f"strip {name:>16s} {rule:>6s}: dW {cmp['dW_err_pct']:+7.2f} %  dH {cmp['dH_edge_err_pct']:+7.2f} %  "
                f"({run['particles']} particles, {run['wall_seconds']:.1f} s)")
        out.append(rec)
    return out


def bending(rules, force, log=print):
    V = load_verify()
    cases = [V.cylindrical_case(S, n) for S, ns in ((4, (2, 4, 8, 12)), (10, (4, 6, 8)), (20, (2, 3, 4, 6)))
             for n in ns]
    # The square plates at the resolutions of docs/verification.md up to ~30 000 particles.
    cases += [V.plate_case(ang, S, n, full=True) for (ang, S), ns in
              ((((0, 90, 0), 4), (2, 3, 4)), (((0, 90, 0), 10), (1, 2)), (((0, 90, 90, 0), 4), (1, 2, 3)),
               (((0, 90, 90, 0), 10), (1,))) for n in ns]
    out = []
    for name, scene, meta in cases:
        rec = {"case": name, "meta": {k: v for k, v in meta.items() if not isinstance(v, (list, dict))},
               "rules": {}}
        for rule in rules:
            sc = json.loads(json.dumps(scene))
            sc["lattice"]["surface_correction"] = rule
            t0 = time.perf_counter()
            summary, cached = V.run_case(f"{name}_{rule}", sc, 1, force, False)
            ev = V.evaluate(meta, V.WORK / f"{name}_{rule}" / "out")
            keep = {k: v for k, v in ev.items() if isinstance(v, (int, float))}
            keep["particles"] = summary.get("particles")
            keep["iterations"] = summary.get("iterations", summary.get("total_iterations"))
            keep["wall_seconds"] = summary.get("tool_wall_seconds", time.perf_counter() - t0)
            rec["rules"][rule] = keep
            log(f"bending {name:>22s} {rule:>6s}: w err {keep.get('w_err', float('nan')):+7.2f} %  "
                f"({keep['particles']} particles, {keep['wall_seconds']:.1f} s{', cached' if cached else ''})")
        out.append(rec)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="strip,bending")
    ap.add_argument("--rules", default="off,twin,mirror")
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--json", type=Path, default=ROOT / "docs" / "validation" / "face_rules_lpm.json")
    a = ap.parse_args()
    os.environ["OMP_WAIT_POLICY"] = "passive"
    rules = [r.strip() for r in a.rules.split(",") if r.strip()]
    only = {s.strip() for s in a.only.split(",")}
    result = json.loads(a.json.read_text()) if a.json.exists() else {}
    result["generated_by"] = "tools/validation/face_rules_lpm.py"
    if "strip" in only:
        result["strip"] = strips(rules, a.force)
    if "bending" in only:
        result["bending"] = bending(rules, a.force)
    a.json.write_text(json.dumps(result, indent=1))
    print(f"wrote {a.json.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
