#!/usr/bin/python3
"""Mode II delamination: end-notched flexure (ENF) against corrected beam theory and a 3-D CalculiX
model of the same cracked beam, and the DCB (mode I) against the same FE (issue 15, item 5;
docs/validation/enf.md).

ENF: UD 0° IM7/8552 beam, two arms h = 1 mm, width b = 1 mm, span 2L = 20 mm, a mid-plane
delamination pre-crack from the left end, crack-face contact on (`lattice.contact`).  Supports: one
particle column of the bottom layer at each support (u_z = 0); load: one column of the top layer
at mid-span (u_z prescribed).  Crack length a = tip − support, the tip at the last cut diagonal
crossing + R/2 (as the DCB test of tests/failure).  Measured: load-point compliance C = δ/P and the
mid-plane deflection of mid-span relative to the supports (no indentation under the columns).

* lpm-dr, elastic, 3 crack lengths × 2 resolutions (R = 0.125, 0.0625: 4 and 8 layers per arm);
* lpm-dr, energy criterion (G1c = 0.21, G2c = 0.84 N/mm at the interface), R = 0.125, a ≈ 6 mm:
  the critical load;
* CalculiX (tools/fe/enf.py, crack faces tied in u_z: frictionless bilateral contact) at the same
  geometry, two meshes;
* beam theory: simple (Russell & Street / Carlsson–Gillespie–Pipes) and corrected (crack length
  a + 0.42 χ h, Wang & Williams 1992) with Timoshenko shear of the whole span added here;
  ASTM D7905's compliance calibration C = A + m a³ gives G = 3 m P² a² / (2b) from each data set.

DCB: configs/dcb.json's geometry (20 × 1 × 2 mm, surface correction) elastic at 3 crack lengths,
against corrected beam theory (χ = 2.02) and CalculiX (load on the end face plane through the arm,
far end u_x = u_y = 0), G from dC/da (ASTM D5528 modified beam theory fit).

    /usr/bin/python3 tools/validation/enf.py [--lpm build/release/lpm-dr] [--skip-failure]

writes configs/validation/enf/*.json, out/validation_enf/<case>/, docs/img/enf.png and
docs/validation/enf.json.  Runs use --threads 1 and OMP_WAIT_POLICY=passive.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tools" / "fe"))
import enf as FE  # noqa: E402

MAT = {"E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290, "G23": 3500,
       "nu12": 0.32, "nu13": 0.32, "nu23": 0.30}
E11, E22, G13 = MAT["E1"], MAT["E2"], MAT["G13"]
G1C, G2C = 0.21, 0.84
H, B, L = 1.0, 1.0, 10.0          # arm thickness, width, half span
CONFIG_DIR = REPO / "configs" / "validation" / "enf"
OUT_DIR = REPO / "out" / "validation_enf"
DELTA = 0.01                      # elastic runs: load-point displacement (mm)


def chi() -> float:
    """Williams' root-rotation factor (ASTM D5528/D6671, ISO 15024): the root over the product."""
    g = 1.18 * math.sqrt(E11 * E22) / G13
    return math.sqrt(E11 / (11 * G13) * (3 - 2 * (g / (1 + g)) ** 2))


def enf_beam(a: float, corrected: bool) -> dict:
    """ENF beam theory, arms h, width b, span 2L.  Simple: C = (2L³ + 3a³)/(8 E b h³),
    G = 9 P² a² / (16 b² E h³).  Corrected: a → a + 0.42 χ h (Wang & Williams 1992) and the
    Timoshenko shear deflection of the span, P L / (4 κ G13 b h) with κ = 5/6 (the same in the
    cracked part: each arm carries half the shear on half the area), which does not depend on a."""
    ae = a + (0.42 * chi() * H if corrected else 0.0)
    C = (2 * L ** 3 + 3 * ae ** 3) / (8 * E11 * B * H ** 3)
    if corrected:
        C += L / (4 * (5 / 6) * G13 * B * H)
    G_per_P2 = 9 * ae ** 2 / (16 * B ** 2 * E11 * H ** 3)
    return {"C": C, "G_per_P2": G_per_P2, "P_c": math.sqrt(G2C / G_per_P2)}


def dcb_beam(a: float) -> dict:
    ae = a + chi() * H
    C = 8 * ae ** 3 / (E11 * B * H ** 3)
    G_per_P2 = 12 * ae ** 2 / (B ** 2 * E11 * H ** 3)
    return {"C": C, "G_per_P2": G_per_P2, "P_c": math.sqrt(G1C / G_per_P2)}


# ---------------------------------------------------------------------------------------------
# Scenes
# ---------------------------------------------------------------------------------------------
def enf_layout(R: float) -> dict:
    """Support and load columns: column centres (i + ½)·2R; for R = 0.125 the supports at 0.375 and
    20.375, for R = 0.0625 at 0.4375 and 20.4375 (the nearest centres), span 20 either way."""
    x1 = 0.375 if R == 0.125 else 0.4375
    return {"x1": x1, "x2": x1 + 2 * L, "xm": x1 + L, "length": 20.75 if R == 0.125 else 20.875}


def column(x: float, R: float, z0: float, z1: float) -> list:
    return [[x - R / 2, 0, z0], [x + R / 2, B, z1]]


def enf_scene(R: float, a_cut: float, failure: bool, name: str) -> dict:
    lay = enf_layout(R)
    s = 2 * R
    energy = {"criterion": "energy", "G1c": G1C, "G2c": G2C}
    mat = dict(MAT)
    if failure:  # plies by strength (IM7/8552 as in tests/failure), the interface by energy
        mat["failure"] = {"criterion": "strength", "Xt": 2326, "Yt": 62.3, "S12": 92.3}
    lam = {"plies": [{"material": "IM7/8552", "angle": 0, "thickness": H},
                     {"material": "IM7/8552", "angle": 0, "thickness": H}]}
    if failure:
        lam["interface"] = {"failure": energy}
    dz = -0.5 if failure else -DELTA
    xm = lay["xm"]
    scene = {
        "title": f"ENF, UD 0 IM7/8552, a_cut = {a_cut:g}, R = {R:g}" + (", energy criterion" if failure else ""),
        "units": "mm-N-MPa",
        "lattice": {"radius": R, "surface_correction": "off", "contact": True},
        "materials": {"IM7/8552": mat},
        "laminate": lam,
        "specimen": {"length": lay["length"], "width": B,
                     "cutouts": [{"type": "delamination", "z": H, "from": [0, 0], "to": [a_cut, B]}]},
        "boundary": [
            {"name": "left", "region": {"box": column(lay["x1"], R, 0, s)}, "fix": ["z"]},
            {"name": "right", "region": {"box": column(lay["x2"], R, 0, s)}, "fix": ["z"]},
            {"name": "pin", "region": {"box": column(xm, R, H - R, H + R)}, "fix": ["x"]},
            {"name": "side", "region": {"box": [[xm - R / 2, 0, 0], [xm + R / 2, s, 2 * H]]}, "fix": ["y"]},
            {"name": "load", "region": {"box": column(xm, R, 2 * H - s, 2 * H)}, "displacement": {"z": dz}},
            {"name": "midl", "region": {"box": column(lay["x1"], R, H - R, H + R)}},
            {"name": "midr", "region": {"box": column(lay["x2"], R, H - R, H + R)}},
            {"name": "midc", "region": {"box": column(xm, R, H - R, H + R)}},
        ],
        "loading": {"increments": 50 if failure else 1},
        "output": {"directory": f"out/validation_enf/{name}", "vtk_every": 10 if failure else 0,
                   "checkpoint_every": 0, "fields": ["displacement", "damage", "damage_by_family"]},
    }
    if failure:
        # no-fail zones around the load and support columns (local crushing under a line load)
        scene["failure"] = {"enabled": True, "stop_at_load_fraction": 0.6, "max_rebalances": 2000,
                            "no_fail": [{"box": [[x - 0.5, 0, 0], [x + 0.5, B, 2 * H]]}
                                        for x in (lay["x1"], xm, lay["x2"])]}
    return scene


def dcb_scene(R: float, a_cut: float, name: str) -> dict:
    s = 2 * R
    return {
        "title": f"DCB elastic, UD 0 IM7/8552, a_cut = {a_cut:g}, R = {R:g}",
        "units": "mm-N-MPa",
        "lattice": {"radius": R, "surface_correction": True},
        "materials": {"IM7/8552": dict(MAT)},
        "laminate": {"plies": [{"material": "IM7/8552", "angle": 0, "thickness": H},
                               {"material": "IM7/8552", "angle": 0, "thickness": H}]},
        "specimen": {"length": 20.0, "width": B,
                     "cutouts": [{"type": "delamination", "z": H, "from": [0, 0], "to": [a_cut, B]}]},
        "boundary": [
            {"name": "top", "region": {"box": [[0, 0, H], [s, B, 2 * H]]}, "displacement": {"z": DELTA}},
            {"name": "bottom", "region": {"box": [[0, 0, 0], [s, B, H]]}, "displacement": {"z": -DELTA}},
            {"name": "far", "region": {"face": "x+"}, "fix": ["x", "y"]},
        ],
        "loading": {"increments": 1},
        "output": {"directory": f"out/validation_enf/{name}", "vtk_every": 0, "checkpoint_every": 0},
    }


def write_scene(name: str, scene: dict, comment: str) -> Path:
    CONFIG_DIR.mkdir(parents=True, exist_ok=True)
    p = CONFIG_DIR / f"{name}.json"
    text = "".join(f"// {l}\n" for l in comment.splitlines()) + json.dumps(scene, indent=1) + "\n"
    p.write_text(text)
    return p


def run_lpm(lpm: str, cfg: Path, name: str) -> dict:
    out = OUT_DIR / name
    env = dict(os.environ, OMP_WAIT_POLICY="passive")
    t0 = time.perf_counter()
    p = subprocess.run([lpm, "--config", str(cfg), "--threads", "1", "--quiet", "--output", str(out)],
                       env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"lpm-dr failed on {cfg}: {p.stderr[-2000:]}")
    rows = list(csv.DictReader(open(out / "history.csv")))
    summary = json.load(open(out / "summary.json"))
    return {"rows": rows, "wall_seconds": wall, "particles": summary.get("particles")}


def enf_elastic_result(run: dict) -> dict:
    r = run["rows"][-1]
    P = -float(r["load_fz"])
    d = -float(r["load_uz"])
    wmid = -(float(r["midc_uz"]) - 0.5 * (float(r["midl_uz"]) + float(r["midr_uz"])))
    return {"P": P, "C_load_point": d / P, "C_mid_plane": wmid / P}


# ---------------------------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lpm", default=str(REPO / "build" / "release" / "lpm-dr"))
    ap.add_argument("--skip-failure", action="store_true")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    out = {"chi": chi(), "material": MAT, "G1c": G1C, "G2c": G2C, "enf": {"elastic": []}, "dcb": {}}
    # ---- ENF elastic ----
    cuts = {0.125: [5.25, 6.25, 7.25], 0.0625: [5.375, 6.375, 7.375]}
    for R, acs in cuts.items():
        lay = enf_layout(R)
        for ac in acs:
            name = f"enf_R{R:g}_a{ac:g}".replace(".", "p")
            a = ac + R / 2 - lay["x1"]
            cfg = write_scene(name, enf_scene(R, ac, False, name),
                              f"ENF elastic (tools/validation/enf.py, docs/validation/enf.md): crack length "
                              f"a = {a:g} mm\nfrom the left support, R = {R:g}, crack-face contact on; "
                              f"load-point displacement {DELTA} mm.")
            run = run_lpm(args.lpm, cfg, name)
            res = enf_elastic_result(run)
            tip = ac + R / 2
            fe = FE.cracked_beam("enf", tip, lay["length"], supports=(lay["x1"], lay["x2"]),
                                 load_x=lay["xm"], w_patch=0.0)
            rec = {"R": R, "a_cut": ac, "a": a, "particles": run["particles"],
                   "wall_seconds": run["wall_seconds"], **res,
                   "fe": {k: fe[k] for k in ("C_load_point", "C_mid_plane", "dofs", "wall_seconds", "mesh")},
                   "beam_simple": enf_beam(a, False), "beam_corrected": enf_beam(a, True)}
            out["enf"]["elastic"].append(rec)
            print(f"ENF R={R:g} a={a:.4f}: C_lp {res['C_load_point']:.5e} (FE {fe['C_load_point']:.5e}) "
                  f"C_mid {res['C_mid_plane']:.5e} (FE {fe['C_mid_plane']:.5e}, CBT "
                  f"{rec['beam_corrected']['C']:.5e})  {run['wall_seconds']:.1f} s", flush=True)
    # FE convergence at the middle crack length of R = 0.125
    lay = enf_layout(0.125)
    fine = FE.cracked_beam("enf", 6.3125, lay["length"], supports=(lay["x1"], lay["x2"]), load_x=lay["xm"],
                           w_patch=0.0, nz=8, ny=2, h_far=0.125, h_tip=0.03125)
    out["enf"]["fe_fine_a5.9375"] = {k: fine[k] for k in ("C_load_point", "C_mid_plane", "dofs", "wall_seconds", "mesh")}
    # G from dC/da (ASTM D7905 compliance calibration) for each data set, at the middle crack length
    out["enf"]["G_per_P2"] = {}
    for R in cuts:
        recs = [r for r in out["enf"]["elastic"] if r["R"] == R]
        a = [r["a"] for r in recs]
        am = a[1]
        g = {}
        for key, Cs in (("lattice_load_point", [r["C_load_point"] for r in recs]),
                        ("lattice_mid_plane", [r["C_mid_plane"] for r in recs]),
                        ("fe_load_point", [r["fe"]["C_load_point"] for r in recs]),
                        ("fe_mid_plane", [r["fe"]["C_mid_plane"] for r in recs])):
            f = FE.fit_enf(a, Cs)
            g[key] = {"A": f["A"], "m": f["m"], "G_per_P2": float(f["dCda"](am)) / (2 * B)}
        g["beam_simple"] = enf_beam(am, False)["G_per_P2"]
        g["beam_corrected"] = enf_beam(am, True)["G_per_P2"]
        g["a"] = am
        out["enf"]["G_per_P2"][f"R{R:g}"] = g
    # ---- ENF with the energy criterion ----
    if not args.skip_failure:
        R, ac = 0.125, 6.25
        name = "enf_R0p125_a6p25_energy"
        a = ac + R / 2 - enf_layout(R)["x1"]
        cfg = write_scene(name, enf_scene(R, ac, True, name),
                          f"ENF: interface by the energy criterion (G1c = {G1C}, G2c = {G2C} N/mm), plies by strength, "
                          f"a = {a:g} mm,\nR = {R:g}, crack-face contact on; load point to -0.5 mm in 50 "
                          "increments, stop at 60 % of the peak; no-fail zones 1 mm wide at the load and support columns\n(tools/validation/enf.py).")
        run = run_lpm(args.lpm, cfg, name)
        rows = run["rows"]
        P = [-float(r["load_fz"]) for r in rows]
        d = [-float(r["load_uz"]) for r in rows]
        k = max(range(len(P)), key=lambda i: P[i])
        g = out["enf"]["G_per_P2"]["R0.125"]
        out["enf"]["failure"] = {
            "R": R, "a": a, "particles": run["particles"], "wall_seconds": run["wall_seconds"],
            "rows": len(rows), "P_max": P[k], "delta_at_P_max": d[k],
            "broken_bonds": int(rows[-1]["broken_bonds"]),
            "broken_by_group": {g_: int(rows[-1][f"broken_{g_}"]) for g_ in ("fibre", "matrix", "shear", "interface")
                                if f"broken_{g_}" in rows[-1]},
            "P_c_beam_simple": enf_beam(a, False)["P_c"], "P_c_beam_corrected": enf_beam(a, True)["P_c"],
            "P_c_fe_dCda": math.sqrt(G2C / g["fe_load_point"]["G_per_P2"]),
            "P_c_lattice_dCda": math.sqrt(G2C / g["lattice_load_point"]["G_per_P2"]),
            "curve": {"delta": d, "P": P},
        }
        print(f"ENF energy: P_max {P[k]:.3f} N at {d[k]:.4f} mm; CBT {enf_beam(a, True)['P_c']:.3f}; "
              f"FE dC/da {out['enf']['failure']['P_c_fe_dCda']:.3f}; {run['wall_seconds']:.0f} s", flush=True)
    # ---- DCB elastic ----
    R = 0.125
    recs = []
    for ac in (9.0, 10.0, 11.0):
        name = f"dcb_R0p125_a{ac:g}".replace(".", "p")
        cfg = write_scene(name, dcb_scene(R, ac, name),
                          f"DCB elastic (configs/dcb.json's geometry, surface correction; tools/validation/enf.py):\n"
                          f"pre-crack to x = {ac:g}, opening 2 x {DELTA} mm.")
        run = run_lpm(args.lpm, cfg, name)
        r = run["rows"][-1]
        C = 2 * float(r["top_uz"]) / float(r["top_fz"])
        a = ac + R / 2 - R      # from the load line (first column, x = R)
        fe = FE.cracked_beam("dcb", a, 20.0 - R, w_load=0.0)
        recs.append({"a_cut": ac, "a": a, "C": C, "particles": run["particles"], "wall_seconds": run["wall_seconds"],
                     "fe": {k: fe[k] for k in ("C", "dofs", "wall_seconds", "mesh")}, "beam_corrected": dcb_beam(a)})
        print(f"DCB a={a:.4f}: C {C:.5e} FE {fe['C']:.5e} CBT {dcb_beam(a)['C']:.5e}", flush=True)
    am = recs[1]["a"]
    fl = FE.fit_dcb([r["a"] for r in recs], [r["C"] for r in recs])
    ff = FE.fit_dcb([r["a"] for r in recs], [r["fe"]["C"] for r in recs])
    fine = FE.cracked_beam("dcb", am, 20.0 - R, w_load=0.0, nz=8, ny=2, h_far=0.125, h_tip=0.03125)
    out["dcb"] = {"elastic": recs, "a": am,
                  "G_per_P2": {"lattice": float(fl["dCda"](am)) / (2 * B), "fe": float(ff["dCda"](am)) / (2 * B),
                               "beam_corrected": dcb_beam(am)["G_per_P2"]},
                  "Delta_mbt": {"lattice": fl["Delta"], "fe": ff["Delta"], "chi_h": chi() * H},
                  "fe_fine": {k: fine[k] for k in ("C", "dofs", "wall_seconds", "mesh")}}
    out["wall_seconds_total"] = time.perf_counter() - t_start
    (REPO / "docs" / "validation").mkdir(parents=True, exist_ok=True)
    (REPO / "docs" / "validation" / "enf.json").write_text(json.dumps(out, indent=1))
    plot(out)
    print(f"wrote docs/validation/enf.json, docs/img/enf.png ({out['wall_seconds_total']:.0f} s)")


def plot(out: dict):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    el = out["enf"]["elastic"]
    aa = np.linspace(4.5, 7.5, 50)
    for R, mk in ((0.125, "o"), (0.0625, "s")):
        rs = [r for r in el if r["R"] == R]
        ax[0].plot([r["a"] for r in rs], [1e3 * r["C_mid_plane"] for r in rs], mk + "-", label=f"lpm-dr R = {R:g}")
        ax[0].plot([r["a"] for r in rs], [1e3 * r["fe"]["C_mid_plane"] for r in rs], mk + "--", mfc="none",
                   color="k", label=f"CalculiX (geometry of R = {R:g})")
    ax[0].plot(aa, [1e3 * enf_beam(a, True)["C"] for a in aa], "r-", label="corrected beam theory")
    ax[0].plot(aa, [1e3 * enf_beam(a, False)["C"] for a in aa], "r:", label="simple beam theory")
    ax[0].set_xlabel("crack length a (mm)")
    ax[0].set_ylabel("ENF mid-plane compliance (µm/N)")
    ax[0].set_title("ENF compliance (2L = 20, h = 1, b = 1 mm)")
    ax[0].legend(fontsize=7)
    ax[0].grid(alpha=0.3)
    if "failure" in out["enf"]:
        f = out["enf"]["failure"]
        ax[1].plot(f["curve"]["delta"], f["curve"]["P"], "o-", ms=3, label=f"lpm-dr, energy criterion, R = {f['R']:g}")
        for key, st, lab in (("P_c_beam_corrected", "r-", "P_c corrected beam theory"),
                             ("P_c_fe_dCda", "k--", "P_c from CalculiX dC/da"),
                             ("P_c_lattice_dCda", "b:", "P_c from lattice dC/da (G2c)")):
            ax[1].axhline(f[key], ls=st[1:], color=st[0], label=f"{lab}: {f[key]:.1f} N")
        ax[1].set_xlabel("load-point displacement δ (mm)")
        ax[1].set_ylabel("load P (N)")
        ax[1].set_title(f"ENF, a = {f['a']:g} mm, G2c = {G2C} N/mm")
        ax[1].legend(fontsize=7)
        ax[1].grid(alpha=0.3)
    d = out["dcb"]["elastic"]
    ad = np.linspace(8.5, 11.5, 50)
    ax[2].plot([r["a"] for r in d], [r["C"] for r in d], "o-", label="lpm-dr R = 0.125 (surface correction)")
    ax[2].plot([r["a"] for r in d], [r["fe"]["C"] for r in d], "ks--", mfc="none", label="CalculiX")
    ax[2].plot(ad, [dcb_beam(a)["C"] for a in ad], "r-", label=f"corrected beam theory (χ = {out['chi']:.2f})")
    ax[2].set_xlabel("crack length a from the load line (mm)")
    ax[2].set_ylabel("DCB compliance 2δ/P (mm/N)")
    ax[2].set_title("DCB (configs/dcb.json geometry)")
    ax[2].legend(fontsize=7)
    ax[2].grid(alpha=0.3)
    fig.tight_layout()
    p = REPO / "docs" / "img" / "enf.png"
    fig.savefig(str(p) + ".tmp.png", dpi=120)
    os.replace(str(p) + ".tmp.png", p)


if __name__ == "__main__":
    main()
