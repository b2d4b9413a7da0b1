#!/usr/bin/python3
"""Tables and plots of tools/verify: docs/verification.md and docs/img/verify_*.png.

    /usr/bin/python3 tools/verify_report.py   # rewrite the report from build/verify/results.json

Called by tools/verify after its runs; reads nothing but the results dict (and, for the stress
profile plots, the exact solutions of tools/lpm_ref).
"""
from __future__ import annotations

import datetime
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))


def verify_module():
    """tools/verify (no .py suffix) as a module, for its exact-solution helpers."""
    from importlib.machinery import SourceFileLoader
    return SourceFileLoader("verify_tool", str(ROOT / "tools" / "verify")).load_module()


def _git(*args):
    try:
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "?"


def f(v, n=4):
    return "" if v is None else f"{v:.{n}f}"


def e(v, n=2):
    return "" if v is None else f"{v:+.{n}f}"


def orders(ns, errs):
    """Observed order between successive resolutions (error ~ (1/n)^p), '—' when the error
    changes sign or does not decrease."""
    out = []
    for (n1, e1), (n2, e2) in zip(zip(ns, errs), zip(ns[1:], errs[1:])):
        if e1 * e2 <= 0 or abs(e2) >= abs(e1):
            out.append("—")
        else:
            out.append(f"{math.log(abs(e1) / abs(e2)) / math.log(n2 / n1):.2f}")
    return out


def family(results, prefix):
    rows = [(k, v) for k, v in results.items() if k.startswith(prefix)]
    key = (lambda kv: kv[1]["meta"].get("n", kv[1]["meta"].get("m", 0)))
    return sorted(rows, key=key)


METHOD = """
## How the comparison is made

* **Material of the Pagano problems**: E1/E2 = 25, E3 = E2, G12 = G13 = 0.5 E2, G23 = 0.2 E2,
  ν12 = ν13 = ν23 = 0.25 (E2 = 10⁶, h = 1, q0 = 1). **`lpm-dr --validate` accepts it as specified**:
  k3 = k5 = 4R(C22 − C23 − G12) = 4R·(0.80 − 0.50)·E2 = 4R·0.30 E2 > 0, stability margin
  min(k1,k3,k5)/max = 1.22 % (k1 = 4R·24.57 E2). docs/theory.md §4's shortcut "G23 > G12/2" (which this
  material would fail, 0.2 < 0.25) assumes transverse isotropy, C22 − C23 = 2G23; Pagano's ply is not
  transversely isotropic (G23 = 0.2 E2 ≠ E2/(2(1+ν23)) = 0.4 E2), and C22 − C23 = E2/(1+ν23) does not
  depend on G23. So no variant was needed, and the exact solutions are for the material as given.
* **Supports** (Pagano's: w = 0 and tangential displacement 0 through the whole thickness, normal
  stress free) act on particle layers. To support at span a, the lattice is a + 2R long: the support
  layers sit at x' = x − R = 0 and a, and the lattice overhangs each by the particle's half cell.
  Corner columns are given to one support group and their missing component to a third group.
* **Load**: q0 sin(πx'/a) [sin(πy'/b)] downward as a `traction` with a `distribution` on the top
  particle layer (z = h − R): each particle gets q0·p·(2R)². The load group leaves out the support
  columns (their w is fixed; the profile is 0 there anyway).
* **Plane strain** (cylindrical bending): u_y = 0 on every particle of a strip 2 particles wide;
  u_x = 0 on the mid-span layer, which is exact for the full-span model (it only removes the rigid x
  translation). Width 2, 4 and 8 particles give the same w̄ to 6·10⁻⁵ (§1).
* **Sample points**: the exact solution (tools/lpm_ref) is evaluated at the particles' own
  positions, from the `output.profiles` CSV files. w̄: mid-plane, linear interpolation between the
  two particles around z = h/2 (the centre column lies exactly at the centre). σx: the top particle
  layer (z = h/2 − R, so the exact values are below Pagano's surface values); for the plates one
  column off the centre, divided by sin(πx'/a) sin(πy'/b). τxz: the column next to the x' = 0 support
  (the support column's bond virial is one-sided), divided by cos(πx'/a)[sin(πy'/b)]. Pagano's
  solution has exactly these harmonic dependences, so the mapped exact values are the reference
  values at Pagano's points and the errors are point-by-point.
* **Resolution**: n particle layers per ply, spacing 2R = h/(plies·n). Particles grow as n² (strip)
  and n³ (plate). The finest resolution of each family was chosen to stay within a few minutes.
* **Solver**: newton-pcg, named in every scene (it was the default when these runs were made; the
  default is now adr), relative residual 10⁻⁶, one load increment. On the S = 20 strip
  (4 layers/ply) w̄ is the same to 9 digits for tolerances 10⁻⁶, 10⁻⁷ and 10⁻⁸, so the tables show
  discretisation errors only. (Tolerances ≤ 10⁻⁹ are not reached: the residual stalls near 2·10⁻⁹ and
  the run ends with "did not converge in 200000 iterations" although it stopped far earlier.)
* **Errors** are relative, in %, negative when the lattice value is smaller in magnitude.
  "Observed order" p between two resolutions n1 < n2 is ln(e1/e2)/ln(n2/n1) (error ∝ R^p); "—" when
  the error changes sign or grows.
"""

SYMMETRY = """
**Symmetry planes are expressible but not exact in the lattice.** Fixing the normal displacement of
the particle layer in the symmetry plane is what a continuum model does, but the lattice's energy is
a sum over bonds and particles: in the full plate the bonds *inside* the symmetry layer are shared by
the two halves, and in the quarter model they count fully (they should count half); the layer's
nonlocal sums Σδl, ΣTδl miss the mirrored bonds; and its particles carry a whole cell's load (this
tool halves it, a quarter on the corner column — without that the error is larger still). The
stiffening is an O(2R/a) effect — the symmetry layers' in-plane bonds (the 0° fibres in the y = b/2
plane, the 90° fibres in x = a/2) add one extra lattice layer of bending stiffness — which matches the
measured ≈ 2·(2R/(a/2))·100 % (8 % at 2, 4 % at 4 layers per ply). The virial stress of a
symmetry-layer particle is one-sided (about half): read stresses one layer inside. Exact symmetry would
need mirrored ghost particles (or halved in-plane bonds and mirrored nonlocal sums on the symmetry
layer), which the engine does not have. **The plate results of §2 are therefore full plates.**
"""


def _finest(results, prefix):
    rows = [v for k, v in results.items() if k.startswith(prefix) and "_w" not in k.split("_n")[-1]]
    rows.sort(key=lambda v: v["meta"].get("n", v["meta"].get("m", 0)))
    return rows


def findings(results):
    """The accuracy summary and the weak points, with the numbers of this run."""
    L = ["## Summary", ""]
    L.append("| problem | finest resolution | particles | w̄ (or E, K) error % | σ̄x top layer error % | τ̄xz mid error % "
             "| error % at the coarsest resolution (w̄) |")
    L.append("|---|---|---:|---:|---:|---:|---:|")
    for prefix, label in [("cyl_S4_n", "cylindrical bending S = 4"), ("cyl_S10_n", "cylindrical bending S = 10"),
                          ("cyl_S20_n", "cylindrical bending S = 20"), ("platefull_0-90-0_S4_n", "plate [0/90/0] S = 4"),
                          ("platefull_0-90-0_S10_n", "plate [0/90/0] S = 10"),
                          ("platefull_0-90-90-0_S4_n", "plate [0/90/90/0] S = 4"),
                          ("platefull_0-90-90-0_S10_n", "plate [0/90/90/0] S = 10")]:
        rows = _finest(results, prefix)
        if not rows:
            continue
        r = rows[-1]
        L.append(f"| {label} | {r['meta']['n']} layers/ply | {r['particles']} | {e(r['w_err'])} | {e(r['sx_top_err'])} | "
                 f"{e(r['txz_err'])} | {e(rows[0]['w_err'])} ({rows[0]['meta']['n']} layers/ply) |")
    rows = _finest(results, "tension_n")
    if rows:
        r = rows[-1]
        L.append(f"| [0/90]s coupon: E_gauge vs CLT | {r['meta']['n']} layers/ply | {r['particles']} | {e(r['E_err'])} | | | "
                 f"{e(rows[0]['E_err'])} |")
        L.append(f"| [0/90]s coupon: F/u vs FE | {r['meta']['n']} layers/ply | {r['particles']} | {e(r['Fu_err_fe'])} | | | "
                 f"{e(rows[0]['Fu_err_fe'])} |")
    rows = _finest(results, "hole_m")
    if rows:
        r = rows[-1]
        L.append(f"| open hole: σx first row vs Lekhnitskii × Tan there | r = {r['meta']['m']} spacings | {r['particles']} | "
                 f"{e(r['k_err_particle'])} | | | {e(rows[0]['k_err_particle'])} |")
    L.append("")
    c4 = _finest(results, "cyl_S4_n")
    p4 = _finest(results, "platefull_0-90-0_S4_n")
    t = _finest(results, "tension_n")
    h = _finest(results, "hole_m")
    L.append("## Findings and weak points")
    L.append("")
    if c4 and p4:
        L.append(
            "* **Deflections converge to Pagano's exact values**, but slowly and not monotonically: the cylindrical-"
            f"bending errors stay near −1 % at S = 4 ({', '.join(e(r['w_err']) for r in c4)} % for "
            f"{', '.join(str(r['meta']['n']) for r in c4)} layers/ply) and the observed orders between successive "
            "resolutions are 0.1–1.4. The S = 4 strip data are fitted by e(n) ≈ −11 %/n + 29 %/n² (n = 4..12): first "
            "order asymptotically, with two competing terms of opposite sign. The signs across S point at their "
            "sources: the bending-dominated S = 20 strip is too soft (+0.4 … +0.8 %), the shear-dominated S = 4 strip "
            "too stiff (−0.7 … −1 %). Likely causes (not isolated here): the free top and bottom particle layers, "
            "which miss their outer bonds (softer in bending), and the bonds that cross a 0/90 interface, which take "
            "the arithmetic mean of the two plies' constants where a series (harmonic) mean would be softer in "
            "transverse shear, together with the support column taking the reaction on one layer. The plates are too "
            f"soft at coarse resolution and converge faster ([0/90/0] S = 4: {', '.join(e(r['w_err']) for r in p4)} %); "
            "the −0.05 % of the [0/90/0] S = 10 plate at 3 layers/ply is a sign change between +1.4 % and the "
            "asymptote, not super-convergence.")
    if c4:
        L.append(
            "* **Through-thickness stresses** (plots at the end) follow the exact profiles, including the σx jumps at "
            "the 0/90 interfaces. For the S = 4 strip the rms deviation over the thickness is "
            f"{', '.join('%.1f' % (100 * r['rms_sx']) for r in c4)} % of the peak σx and "
            f"{', '.join('%.1f' % (100 * r['rms_txz']) for r in c4)} % of the peak τxz "
            f"({', '.join(str(r['meta']['n']) for r in c4)} layers/ply); the largest deviations sit on the free "
            "top and bottom layers and on the 0° particles next to an interface (≈ 2 % of the peak at 12 layers/ply). "
            "σx on the top layer is within 1.6 % for every strip; for the S = 4 plate it converges from "
            f"{e(p4[0]['sx_top_err'], 1)} % to {e(p4[-1]['sx_top_err'], 1)} %. τxz next to the support is the slowest "
            f"quantity (strip S = 4: {e(c4[0]['txz_err'], 1)} → {e(c4[-1]['txz_err'], 1)} %; plate: "
            f"{e(p4[0]['txz_err'], 1)} → {e(p4[-1]['txz_err'], 1)} %, too large in magnitude).")
    if t:
        L.append(
            "* **Coupon modulus**: the lattice is softer than CLT by "
            f"{', '.join(e(r['E_err']) for r in t)} % ({', '.join(str(r['meta']['n']) for r in t)} layers/ply; order ≈ 0.8) "
            f"and than the CalculiX coupon (F/u) by {', '.join(e(r['Fu_err_fe']) for r in t)} %. The likely cause "
            "is the free surfaces: a surface particle misses the bonds on its outer side, and with 0.25 mm plies at "
            "2–4 layers per ply surface particles are a large share (the error falls like the surface fraction, "
            f"≈ R¹; the 90° plies, whose in-plane stiffness rests more on the diagonal bonds, are {e(100 * (t[-1]['sx90'] / 18.1068 - 1))} % low against the FE "
            f"mid-section stress at 4 layers/ply, the 0° plies {e(100 * (t[-1]['sx0'] / 344.209 - 1))} %). "
            "With one clamp layer at x' = 0 and 10 mm the F/u comparison with FE needs no correction for the grips; "
            "the gauge strain between the monitor layers at 2.5 and 7.5 mm gives the modulus without them.")
    if h:
        L.append(
            "* **Open hole: the weakest result.** Away from the hole the net-section stress follows Lekhnitskii × "
            "Tan within a few % and the lattice is in equilibrium (mean net-section σx = W/(W−D)·σ to 0.2 %), but the "
            "peak is not resolved: the first particle row (at r + R) carries "
            f"{', '.join(e(r['k_err_particle']) for r in h)} % less than the reference at that row for r = "
            f"{', '.join(str(r['meta']['m']) for r in h)} spacings, with no convergence yet. The [0/90]s concentration "
            f"(K_T∞ = {h[-1]['kt_inf']:.2f}) decays to half within ≈ 0.1 r of the edge, and the lattice hole is a "
            "staircase whose flat top spans ≈ 2√(r·2R) (0.8 r at r = 6, 0.6 r at r = 12 spacings: it shrinks only as "
            "(2R/r)^½), so the local concentration is that of a flattened hole. A resolved peak would need r ≳ 50 spacings (≈ 10⁶ particles) or local refinement, and "
            "a rigorous reference for the finite plate (a 2D FE model) instead of the FWC-scaled infinite plate.")
    L.append(
        "* **Symmetry planes** are not exact in the lattice (§3): quarter models are 4–8 % too stiff. Full models "
        "cost 4× the particles, which limits the plates at S = 10 to 3 (resp. 2) layers per ply here.")
    L.append(
        "* **Cost**: Newton-PCG iterations grow with the slenderness and with n (≈ 600 for the coarsest strip, "
        "≈ 3400 for the finest hole), so the finest plate ([0/90/0], S = 10, 3 layers/ply, 74 529 particles) took 6 "
        "minutes on this loaded machine; a convergence study to 1 % in τxz for the plates is out of reach without a "
        "faster solver (multigrid, or a direct solve of the linear problem).")
    sp = results.get("speed")
    if sp:
        pl = _speed_series(sp, "plate", include_spin=False)
        te = _speed_series(sp, "tension", include_spin=False)
        fq = "CalculiX C3D20R, quarter model"
        lp = pl.get("lpm-dr adr", []) + pl.get("lpm-dr newton-pcg", [])
        lt = te.get("lpm-dr adr", []) + te.get("lpm-dr newton-pcg", [])

        def ch(rows, q, lim):
            c = _cheapest(rows, q, lim)
            return "not reached" if c is None else f"{c['wall']:.1f} s / {c['rss_mb']:.0f} MB"
        if fq in pl and lp and fq in te and lt:
            L.append(
                "* **Against CalculiX (§6, same machine, same run)**: on these smooth elastic problems the quadratic "
                "bricks reach a given error far sooner. Plate w̄ within 0.5 %: ccx " + ch(pl[fq], "w_err", 0.5)
                + ", lpm-dr " + ch(lp, "w_err", 0.5) + "; τ̄xz within 5 %: ccx " + ch(pl[fq], "txz_err", 5.0)
                + ", lpm-dr " + ch(lp, "txz_err", 5.0) + "; coupon E_gauge within 0.5 % of CLT: ccx "
                + ch(te[fq], "E_err", 0.5) + ", lpm-dr " + ch(lt, "E_err", 0.5) + " (wall time / peak memory). "
                "lpm-dr is ahead in memory per unknown (≈ 0.2 kB against 12–19 kB per equation for the direct "
                "solver) and in wall time per unknown, and it models fracture, which the comparison does not cover.")
    L.append(
        "* **Not covered**: other ply angles (the engine supports only 0°/90°), plates with free edges, and the FE "
        "reference for the open hole.")
    return L


# --------------------------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------------------------


def plots(results, img: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    V = verify_module()
    img.mkdir(parents=True, exist_ok=True)
    written = []

    # 1. deflection error vs particles
    fig, ax = plt.subplots(figsize=(7, 4.6))
    fams = [("cyl_S4_n", "cylindrical S = 4", "o-"), ("cyl_S10_n", "cylindrical S = 10", "s-"),
            ("cyl_S20_n", "cylindrical S = 20", "^-"), ("platefull_0-90-0_S4_n", "plate [0/90/0] S = 4", "o--"),
            ("platefull_0-90-0_S10_n", "plate [0/90/0] S = 10", "s--"),
            ("platefull_0-90-90-0_S4_n", "plate [0/90/90/0] S = 4", "o:"),
            ("platefull_0-90-90-0_S10_n", "plate [0/90/90/0] S = 10", "s:")]
    for prefix, label, style in fams:
        rows = [v for k, v in family(results, prefix) if "_w" not in k]
        if not rows:
            continue
        ax.plot([r["particles"] for r in rows], [abs(r["w_err"]) for r in rows], style, label=label)
        for r in rows:
            if r["w_err"] < 0:
                ax.plot(r["particles"], abs(r["w_err"]), "kx", ms=5)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("particles")
    ax.set_ylabel("|error of w̄ (mid-plane, centre)|  [%]")
    ax.set_title("lpm-dr against Pagano's exact solution (× = lattice too stiff)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = img / "verify_deflection_error.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    written.append(p)

    # 2. through-thickness sigma_x and tau_xz at S = 4 (cylindrical and plate)
    for prefix, title, kind, fname in [("cyl_S4_n", "cylindrical bending [0/90/0], S = 4", "cyl", "verify_profiles_cyl_S4.png"),
                                       ("platefull_0-90-0_S4_n", "Pagano plate [0/90/0], S = 4", "plate", "verify_profiles_plate_S4.png")]:
        rows = [v for k, v in family(results, prefix) if "_w" not in k]
        if not rows:
            continue
        if kind == "cyl":
            sol = V.cyl_exact(4)
            zz = np.linspace(-0.5, 0.5, 601)
            plies = np.clip(((zz + 0.5) * 3).astype(int), 0, 2)
            sx_ex = np.array([sol.field(2.0, z, ply=int(k))["sx"][0] for z, k in zip(zz, plies)]) / 16
            tx_ex = np.array([sol.field(0.0, z, ply=int(k))["txz"][0] for z, k in zip(zz, plies)]) / 4
        else:
            sol = V.plate_exact((0, 90, 0), 4)
            zz = np.linspace(-0.5, 0.5, 601)
            plies = np.clip(((zz + 0.5) * 3).astype(int), 0, 2)
            sx_ex = np.array([sol.field(2.0, 2.0, z, ply=int(k))["sx"][0] for z, k in zip(zz, plies)]) / 16
            tx_ex = np.array([sol.field(0.0, 2.0, z, ply=int(k))["txz"][0] for z, k in zip(zz, plies)]) / 4
        fig, axs = plt.subplots(1, 2, figsize=(9, 5), sharey=True)
        axs[0].plot(sx_ex, zz, "k-", lw=1.2, label="exact (Pagano)")
        axs[1].plot(tx_ex, zz, "k-", lw=1.2, label="exact (Pagano)")
        marks = ["o", "s", "^", "d"]
        for r, mk in zip(rows, marks):
            pr = r["profile"]
            lab = f"lpm-dr, {r['meta']['n']} layers/ply"
            axs[0].plot(pr["sx_bar"], pr["z"], mk, ms=4, mfc="none", label=lab)
            axs[1].plot(pr["txz_bar"], pr["ze"], mk, ms=4, mfc="none", label=lab)
        for ax in axs:
            for zi in (-1 / 6, 1 / 6):
                ax.axhline(zi, color="0.8", lw=0.8)
            ax.grid(True, alpha=0.3)
        axs[0].set_xlabel("σx / (q0 S²) at the centre")
        axs[1].set_xlabel("τxz / (q0 S) at the support (x = 0)")
        axs[0].set_ylabel("z / h")
        axs[1].legend(fontsize=8, loc="lower left")
        fig.suptitle(title + " (lattice values mapped to the reference point by the load harmonic)", fontsize=9)
        fig.tight_layout()
        p = img / fname
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)

    # 3. hole edge
    rows = family(results, "hole_")
    if rows:
        fig, axs = plt.subplots(1, 2, figsize=(10, 4.4))
        r0 = rows[-1][1]
        axs[0].axhline(r0["kt_ref"], color="k", label=f"Lekhnitskii × Tan FWC = {r0['kt_ref']:.3f}")
        axs[0].axhline(r0["kt_inf"] * r0["fwc_heywood"], color="k", ls="--",
                       label=f"Lekhnitskii × Heywood FWC = {r0['kt_inf'] * r0['fwc_heywood']:.3f}")
        ms = [v["meta"]["m"] for _, v in rows]
        axs[0].plot(ms, [v["k_edge_particle"] for _, v in rows], "s-", label="lpm-dr, first particle row")
        axs[0].plot(ms, [v["k_ref_at_particle"] for _, v in rows], "s:", color="0.4", label="reference at that row")
        axs[0].plot(ms, [v["k_row2"] for _, v in rows], "o-", label="lpm-dr, second row")
        axs[0].plot(ms, [v["k_ref_row2"] for _, v in rows], "o:", color="0.6", label="reference at that row")
        axs[0].set_xlabel("hole radius / particle spacing")
        axs[0].set_ylabel("K_T = σx(hole edge, thickness mean) / σ gross")
        axs[0].legend(fontsize=7)
        axs[0].grid(True, alpha=0.3)
        for _, v in rows:
            pr = v["profile"]
            axs[1].plot(np.array(pr["y"]) / v["meta"]["r"], pr["k"], "o", ms=3, mfc="none",
                        label=f"lpm-dr, r = {v['meta']['m']} spacings")
        yy = np.linspace(1.0, 4.0, 300)
        eng = r0["eng"]
        sx = V.lekhnitskii.sigma_x_net_section(yy, 1.0, eng["Ex"], eng["Ey"], eng["Gxy"], eng["nuxy"])
        axs[1].plot(yy, sx * r0["fwc_tan"], "k-", label="Lekhnitskii (infinite) × Tan FWC")
        axs[1].plot(yy, sx, "k:", label="Lekhnitskii, infinite plate")
        axs[1].set_xlim(1.0, 4.0)
        axs[1].set_xlabel("y / r on the net section")
        axs[1].set_ylabel("σx / σ gross (thickness mean)")
        axs[1].legend(fontsize=7)
        axs[1].grid(True, alpha=0.3)
        fig.suptitle(f"open-hole [0/90]s IM7/8552, D/W = {r0['lam']:.2f}", fontsize=9)
        fig.tight_layout()
        p = img / "verify_hole.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)
    return written


# --------------------------------------------------------------------------------------------
# Speed against error (tools/verify --only speed)
# --------------------------------------------------------------------------------------------
SPEED_STYLE = {  # series -> (colour, marker, line style)
    "CalculiX C3D20R, quarter model": ("k", "s", "-"),
    "CalculiX C3D20R, full model": ("0.55", "D", "--"),
    "lpm-dr adr": ("tab:blue", "o", "-"),
    "lpm-dr newton-pcg": ("tab:orange", "^", "-"),
    "lpm-dr newton-pcg (spinning OpenMP wait)": ("tab:red", "x", ""),
}
SPEED_QTY = {"plate": [("w_err", "w̄ (centre deflection)"), ("sx_top_err", "σ̄x at the top"),
                       ("txz_err", "τ̄xz at the support, mid-plane")],
             "tension": [("E_err", "E_gauge against CLT")]}


def _speed_series(sp, problem, include_spin=True):
    out = {}
    for r in sp["rows"]:
        if r["problem"] != problem or r.get("rc", 0) != 0 or (r.get("spin") and not include_spin):
            continue
        out.setdefault(r["series"], []).append(r)
    for rows in out.values():
        rows.sort(key=lambda r: r["unknowns"])
    return out


def _fe_clt_range(sp):
    v = [100 * (r["E_gauge"] / sp["clt_E"] - 1) for r in sp["rows"]
         if r["problem"] == "tension" and r["code"] == "ccx" and r.get("E_gauge")]
    return f"{max(v):+.3f} … {min(v):+.3f}" if v else "?"


def _fe_3d_E(sp):
    """E_gauge of the finest quarter ccx coupon of this run (the 3D reference of the coupon)."""
    fe = [r for r in sp["rows"] if r["problem"] == "tension" and r["code"] == "ccx" and r.get("E_gauge")]
    return max(fe, key=lambda r: r["unknowns"])["E_gauge"] if fe else None


def speed_plots(sp, img: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    written = []
    panels = [("plate", k, lab) for k, lab in SPEED_QTY["plate"]] + [("tension", k, lab) for k, lab in SPEED_QTY["tension"]]
    e3d = _fe_3d_E(sp)
    floor = abs(100 * (e3d / sp["clt_E"] - 1)) if e3d else None
    for fname, rows_spec, title in (
            ("verify_speed_time.png", (("wall", "wall time of the process, s"), ("cpu", "CPU time (user + system), s")),
             "error against time"),
            ("verify_speed_memory.png", (("rss_mb", "peak resident memory (max RSS), MB"),), "error against memory")):
        nr = len(rows_spec)
        fig, axs = plt.subplots(nr, len(panels), figsize=(15, 4.2 * nr), squeeze=False)
        for i, (xkey, xlabel) in enumerate(rows_spec):
            for j, (problem, qkey, qlabel) in enumerate(panels):
                ax = axs[i][j]
                for series, rows in _speed_series(sp, problem).items():
                    rows = [r for r in rows if r.get(qkey) is not None]
                    if not rows:
                        continue
                    c, mk, ls = SPEED_STYLE.get(series, ("m", "*", "-"))
                    xs = [r[xkey] for r in rows]
                    ys = [max(abs(r[qkey]), 1e-4) for r in rows]
                    ax.plot(xs, ys, color=c, ls=ls or "none", lw=1, label=series)
                    for x, y, r in zip(xs, ys, rows):  # filled: error > 0, open: error < 0
                        ax.plot(x, y, mk, color=c, ms=6, mfc=c if r[qkey] > 0 else "white")
                if problem == "tension" and floor:
                    ax.axhline(floor, color="0.3", ls=":", lw=1)
                    ax.set_ylim(bottom=0.5 * floor)
                ax.set_xscale("log")
                ax.set_yscale("log")
                ax.grid(True, which="both", alpha=0.25)
                ax.set_xlabel(xlabel)
                if j == 0 or problem == "tension":
                    ax.set_ylabel("|error| %")
                pname = (f"plate [{'/'.join(map(str, sp['meta']['plate']['angles']))}] S = {sp['meta']['plate']['S']}"
                         if problem == "plate" else "[0/90]s coupon")
                ax.set_title(f"{pname}: {qlabel}", fontsize=9)
        from matplotlib.lines import Line2D
        handles = [Line2D([], [], color=c, marker=mk, ls=ls or "none", lw=1, label=name)
                   for name, (c, mk, ls) in SPEED_STYLE.items()]
        if floor:
            handles.append(Line2D([], [], color="0.3", ls=":", lw=1,
                                  label=f"coupon: 3D (ccx) vs CLT, {-floor:+.3f} % (free edges, not an FE error)"))
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7.5, frameon=False)
        m = sp["meta"]
        fig.suptitle(f"lpm-dr ({m['threads_lpm']} threads) and CalculiX {m['ccx_version']} ({m['threads_ccx']} threads), "
                     f"{title}, one run {m['start']} – {m['end'][11:]} on a shared {m['cores']}-core machine "
                     f"(load {_load_range(sp)}); filled marker: error > 0, open: error < 0", fontsize=9)
        fig.tight_layout(rect=(0, 0.06 if nr == 1 else 0.035, 1, 1))
        p = img / fname
        fig.savefig(p, dpi=100)
        plt.close(fig)
        written.append(p)
    # error against tolerance
    tol = _tolerance_rows(sp)
    if tol:
        fig, axs = plt.subplots(1, 3, figsize=(14, 4.3))
        for (problem, solver), rows in sorted(tol.items()):
            c = "tab:blue" if solver == "adr" else "tab:orange"
            qkey = "w_err" if problem == "plate" else "E_err"
            vkey = "w_bar" if problem == "plate" else "E_gauge"
            ax = axs[0] if problem == "plate" else axs[1]
            ok = [r for r in rows if r.get("rc", 0) == 0]
            ref = min(ok, key=lambda r: r["tolerance"])
            ax.plot([r["tolerance"] for r in ok], [max(abs(r[qkey]), 1e-6) for r in ok], "o-", color=c)
            ax.plot([r["tolerance"] for r in ok if r is not ref],
                    [max(abs(100 * (r[vkey] / ref[vkey] - 1)), 1e-7) for r in ok if r is not ref], "o:", color=c,
                    mfc="white")
            axs[2].plot([r["tolerance"] for r in ok], [r["iterations"] for r in ok], "o-" if problem == "plate" else "s--",
                        color=c, label=f"{'plate' if problem == 'plate' else 'coupon'}, {ok[0]['level']}, {solver}")
        for ax, t in ((axs[0], f"plate S = {sp['meta']['plate']['S']}: w̄"), (axs[1], "[0/90]s coupon: E_gauge vs CLT")):
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.invert_xaxis()
            ax.grid(True, which="both", alpha=0.25)
            ax.set_xlabel("solver.tolerance (relative residual)")
            ax.set_ylabel("|error| %")
            lv = [r for rs in tol.values() for r in rs if (r["problem"] == "plate") == t.startswith("plate")][0]["level"]
            ax.set_title(f"{t} at {lv}", fontsize=9)
        axs[2].set_xscale("log")
        axs[2].invert_xaxis()
        axs[2].grid(True, which="both", alpha=0.25)
        axs[2].set_xlabel("solver.tolerance")
        axs[2].set_ylabel("iterations")
        axs[2].set_title("iterations (newton-pcg: CG iterations, each ≈ 4 ADR steps' work); wall times: table", fontsize=8)
        axs[2].legend(fontsize=7)
        from matplotlib.lines import Line2D
        handles = []
        for solver, c in (("adr", "tab:blue"), ("newton-pcg", "tab:orange")):
            handles.append(Line2D([], [], color=c, marker="o", ls="-", label=f"{solver}: error against the exact value (plate) or CLT (coupon)"))
            handles.append(Line2D([], [], color=c, marker="o", mfc="white", ls=":",
                                  label=f"{solver}: change against the smallest tolerance reached (solver error)"))
        fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=7.5, frameon=False)
        fig.suptitle("lpm-dr: error against solver tolerance at a fixed resolution (a missing point: the tolerance was not "
                     "reached, see the table)", fontsize=9)
        fig.tight_layout(rect=(0, 0.1, 1, 1))
        p = img / "verify_speed_tolerance.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        written.append(p)
    return written


def _load_range(sp):
    loads = [v for r in sp["rows"] + sp["tolerance"] for v in (r["load"], r["load_after"])]
    return f"{min(loads):.1f}–{max(loads):.1f}" if loads else "?"


def _tolerance_rows(sp):
    """{(problem, solver): rows sorted by tolerance, the 1e-6 point taken from the speed rows}."""
    out = {}
    cases = {(p, n) for p, n in sp["meta"]["tol_cases"]}
    for r in sp["tolerance"] + [r for r in sp["rows"] if r["code"] == "lpm-dr" and not r.get("spin")]:
        if (r["problem"], r["n"]) in cases:
            out.setdefault((r["problem"], r["solver"]), []).append(r)
    for v in out.values():
        v.sort(key=lambda r: -r["tolerance"])
    return out


def _cheapest(rows, qkey, limit, key="wall"):
    ok = [r for r in rows if r.get(qkey) is not None and abs(r[qkey]) <= limit]
    return min(ok, key=lambda r: r[key]) if ok else None


def speed_section(sp):
    m = sp["meta"]
    L = []
    add = L.append
    add("## 6. Speed against error, side by side with CalculiX")
    add("")
    ang = "/".join(map(str, m["plate"]["angles"]))
    add(f"The Pagano plate [{ang}] S = {m['plate']['S']} and the [0/90]s coupon, solved by lpm-dr at several "
        "resolutions and by CalculiX (C3D20R, the models of docs/fe_reference.md) at several mesh densities, **in one "
        f"run of `tools/verify --only speed` on this machine** ({m['start']} – {m['end']}; {m['cores']} cores, {m['cpu']}, "
        "shared with other jobs)" + (f"; {m['cached_cases']} of the {m['cases']} cases were taken from the cache of an earlier "
        "run (rerun with --force for one run)" if 0 < m.get("cached_cases", 0) < m.get("cases", 0) else "") + ". The runs "
        "of the two codes were interleaved (smallest level of every series first) so "
        f"that the background load hit both alike. Load average (1 min) over the runs: {_load_range(sp)}; `uptime` at the "
        f"start: `{m['uptime_start']}`, at the end: `{m['uptime_end']}`. **Timings are measurements on a loaded machine, "
        "not pass/fail criteria**; repeated runs of the same case varied by up to the factor shown in the \"spread\" column "
        "(and by 2–3× between sessions, docs/fe_reference.md).")
    add("")
    shas = sorted({r["binary_sha256"][:12] for r in sp["rows"] + sp["tolerance"] if r.get("binary_sha256")})
    built = f", built {m['binary_mtime']}" if m.get("binary_mtime") else ""
    add(f"* **lpm-dr** (build/release/lpm-dr, sha256 {', '.join(shas)}…{built}"
        f"{'' if len(shas) == 1 else ' — more than one binary: rerun with --force'}): "
        f"`--threads {m['threads_lpm']}`, `OMP_WAIT_POLICY=passive` (see the spinning run below), both "
        "solvers (`adr`, the default, and `newton-pcg`), tolerance 10⁻⁶, full plates (a quarter model is not exact in the "
        "lattice, §3) and the full coupon. Runs with fewer than 8192 particles run on one thread whatever `--threads` says "
        "(the engine's parallel threshold): the plate at 2 layers/ply.")
    add(f"* **CalculiX** {m['ccx_version']} (Debian `calculix-ccx`), symmetric SPOOLES direct solver, "
        f"`OMP_NUM_THREADS = CCX_NPROC_EQUATION_SOLVER = CCX_NPROC_STIFFNESS = CCX_NPROC_RESULTS = {m['threads_ccx']}` "
        f"(the ccx log confirms \"Using up to {m['threads_ccx']} cpu(s) for spooles\"). Two models of each problem: the "
        "quarter model (exact by symmetry for the FE, what an analyst would run) and the full model (lpm-dr's domain, 4× "
        "the unknowns; same element size, the same answers to all printed digits). Multithreaded SPOOLES needs more "
        "memory than the serial one: in a side test before this run the quarter n12_z3 plate peaked at 224 MB with 2 "
        "threads and 141 MB with 1 (wall time about the same at that size).")
    add("* **Wall time**: `time.perf_counter` around the whole process (input, model set-up, solve, output), for both "
        "codes. **CPU time**: user + system of the process (`/usr/bin/time -v`); it is less sensitive to the load than "
        "the wall time. **Memory**: peak resident set size of the process (`/usr/bin/time -v`, \"Maximum resident set "
        f"size\"). Runs shorter than {m['repeat_below']:.0f} s were repeated (3 runs) and the fastest counts.")
    ex = sp["exact_plate"]
    add(f"* **Errors**: plate: w̄ at the centre mid-plane against Pagano ({ex['w_bar']:.5f}); σ̄x at the top (lpm-dr: top "
        "particle layer, against the exact value there; ccx: the recovered surface value `sx_bar_top_fit`, against "
        f"the exact {ex['sx_bar_top']:.4f}); τ̄xz at the mid-plane at the support (lpm-dr: the column next to it, "
        f"mapped; ccx: `txz_bar_mid_fit`; exact {ex['txz_bar_mid']:.4f}). Coupon: E_gauge (gross stress over the strain "
        "between the sections at 2.5 and 7.5 mm, in both codes) against CLT's Ex = "
        f"{sp['clt_E']:.0f} MPa; CLT ignores the free edges, and the 3D answer (ccx) lies {_fe_clt_range(sp)} % from it "
        "at every mesh, so on this problem an error against CLT of that size is not a discretisation error. The last "
        "columns compare with the ccx 3D value instead.")
    add("")
    # plate table
    add(f"### Plate [{ang}], S = {m['plate']['S']}")
    add("")
    add("| code, model / solver | level | unknowns | wall s | spread | CPU s | peak RSS MB | load | w̄ error % | σ̄x top error % | τ̄xz error % |")
    add("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for series, rows in _speed_series(sp, "plate").items():
        for r in rows:
            spread = max(r["walls"]) / min(r["walls"]) if len(r["walls"]) > 1 else None
            lvl = r["level"] + (f" ({r['particles']} particles, {r['iterations']} it.)" if r["code"] == "lpm-dr" else
                                f" ({r['elements']} el.)")
            add(f"| {series} | {lvl} | {r['unknowns']} | {r['wall']:.2f} | {'' if spread is None else f'{spread:.2f}×'} | "
                f"{r['cpu']:.2f} | {r['rss_mb']:.0f} | {r['load']:.1f} | {e(r['w_err'])} | {e(r['sx_top_err'])} | "
                f"{e(r['txz_err'])} |")
    add("")
    add("ccx levels: nN_zZ = N elements per side of the quarter plate (the full model: 2N per side of the plate), Z "
        "element layers per ply. Unknowns: free equations for ccx (as it reports them), 3 × particles for lpm-dr. "
        "\"it.\": lpm-dr iterations (ADR steps, or CG iterations summed over the Newton steps).")
    add("")
    # tension table
    e3d = _fe_3d_E(sp)
    add("### [0/90]s coupon in tension")
    add("")
    add("| code, model / solver | level | unknowns | wall s | spread | CPU s | peak RSS MB | load | E_gauge MPa | vs CLT % | vs ccx 3D % | F/u vs ccx finest % |")
    add("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for series, rows in _speed_series(sp, "tension").items():
        for r in rows:
            spread = max(r["walls"]) / min(r["walls"]) if len(r["walls"]) > 1 else None
            lvl = r["level"] + (f" ({r['particles']} particles, {r['iterations']} it.)" if r["code"] == "lpm-dr" else
                                f" ({r['elements']} el.)")
            add(f"| {series} | {lvl} | {r['unknowns']} | {r['wall']:.2f} | {'' if spread is None else f'{spread:.2f}×'} | "
                f"{r['cpu']:.2f} | {r['rss_mb']:.0f} | {r['load']:.1f} | {r['E_gauge']:.0f} | {e(r['E_err'])} | "
                f"{e(100 * (r['E_gauge'] / e3d - 1), 3)} | {e(r['Fu_err_fe'], 3)} |")
    add("")
    add("ccx levels: nxX_nyY_zZ = X × Y elements over the full specimen, Z element layers per ply; _q: the quarter "
        "model (X × Y/2 elements, half the plies). "
        f"ccx 3D reference: E_gauge of the finest quarter mesh of this run, {e3d:.0f} MPa; \"F/u vs ccx finest\": "
        "against the 100×24×4 quarter mesh of docs/fe_reference.md, F/u = 22644.7 N/mm.")
    add("")
    # equal accuracy
    add("### Cheapest run that reaches a given error")
    add("")
    add("Wall time (s) / peak RSS (MB) of the cheapest run of each series whose |error| is at most the limit (— : no "
        "run of this study reached it). lpm-dr's w̄ error changes sign between 4 and 5 layers per ply, so its small w̄ "
        "error at 5 layers/ply is partly a crossing; τ̄xz shows its real rate.")
    add("")
    limits = [("plate", "w_err", "w̄", (5.0, 1.0, 0.5, 0.1)), ("plate", "sx_top_err", "σ̄x top", (5.0, 1.0, 0.5)),
              ("plate", "txz_err", "τ̄xz", (10.0, 5.0, 1.0)), ("tension", "E_err", "E_gauge vs CLT", (1.0, 0.5))]
    series_all = list(dict.fromkeys(s for p in ("plate", "tension") for s in _speed_series(sp, p, include_spin=False)))
    add("| quantity | |error| ≤ | " + " | ".join(series_all) + " |")
    add("|---|---:|" + "---:|" * len(series_all))
    for problem, qkey, qlab, lims in limits:
        ser = _speed_series(sp, problem, include_spin=False)
        for lim in lims:
            cells = []
            for s in series_all:
                c = _cheapest(ser.get(s, []), qkey, lim)
                cells.append("—" if c is None else f"{c['wall']:.2f} s / {c['rss_mb']:.0f} MB")
            add(f"| {'plate ' if problem == 'plate' else 'coupon '}{qlab} | {lim:g} % | " + " | ".join(cells) + " |")
    add("")
    # spinning run
    spin = [r for r in sp["rows"] if r.get("spin") and r.get("rc", 0) == 0]
    if spin:
        s = spin[0]
        base = [r for r in sp["rows"] if r["code"] == "lpm-dr" and not r.get("spin") and r["problem"] == s["problem"]
                and r["n"] == s["n"] and r["solver"] == s["solver"]]
        if base:
            b = base[0]
            add(f"**OpenMP wait policy.** The same lpm-dr run (plate, {s['level']}, {s['solver']}) with libgomp's default "
                f"wait policy (threads spin at every barrier) took {s['wall']:.1f} s wall / {s['cpu']:.1f} s CPU (load "
                f"{s['load']:.1f}) against {b['wall']:.1f} s / {b['cpu']:.1f} s with `OMP_WAIT_POLICY=passive` (load "
                f"{b['load']:.1f}). On an oversubscribed machine the spinning thread burns the time slice the other one "
                "needs, and a relaxation step has several parallel regions, so the default policy can cost several times "
                "the wall time (5× in a test before this run: 30 s against 6 s at load 9). On an idle machine spinning is "
                "harmless. The engine does not set a policy itself.")
            add("")
    # tolerance
    tol = _tolerance_rows(sp)
    if tol:
        add("### lpm-dr: error against solver tolerance")
        add("")
        add("Same resolution, `solver.tolerance` from 10⁻² to 10⁻⁸ (the convergence test: ‖residual on the free DOFs‖ ≤ "
            "tolerance × max(‖applied‖, ‖reactions‖)). \"Solver error\": the change of the value against the run with "
            "the smallest tolerance; \"error\": against the exact value (plate) or CLT (coupon).")
        add("")
        add("| problem | solver | tolerance | iterations | wall s | CPU s | value | error % | solver error % |")
        add("|---|---|---:|---:|---:|---:|---:|---:|---:|")
        for (problem, solver), rows in sorted(tol.items()):
            vkey, qkey = ("w_bar", "w_err") if problem == "plate" else ("E_gauge", "E_err")
            ok = [r for r in rows if r.get("rc", 0) == 0]
            ref = min(ok, key=lambda r: r["tolerance"]) if ok else None
            for r in rows:
                pname = f"plate, {r['level']}" if problem == "plate" else f"coupon, {r['level']}"
                if r.get("rc", 0) != 0:
                    import re
                    msg = " ".join(r.get("error") or [])
                    mres = re.search(r"relative residual ([0-9.eE+-]+)", msg)
                    mit = re.search(r"did not converge in (\d+) iterations", msg)
                    why = (f"not reached: stalled at relative residual {float(mres.group(1)):.2g}" if mres else
                           f"failed (exit {r['rc']})")
                    its = ("> " + mit.group(1) if mit else "") if solver == "adr" else "stalled"
                    add(f"| {pname} | {solver} | {r['tolerance']:.0e} | {its} | "
                        f"{r['wall']:.2f} | {r['cpu']:.2f} | {why} | | |")
                    continue
                se = 100 * (r[vkey] / ref[vkey] - 1)
                add(f"| {pname} | {solver} | {r['tolerance']:.0e} | {r['iterations']} | {r['wall']:.2f} | {r['cpu']:.2f} | "
                    f"{r[vkey]:.6g} | {e(r[qkey], 3)} | {'(reference)' if r is ref else f'{se:+.2e}'} |")
        add("")
    L.extend(speed_findings(sp))
    return L


def speed_findings(sp):
    """The paragraph on where each code is ahead (numbers from this run)."""
    by = {r["name"]: r for r in sp["rows"] if r.get("rc", 0) == 0}
    plate = _speed_series(sp, "plate", include_spin=False)
    ten = _speed_series(sp, "tension", include_spin=False)
    fq, ff = "CalculiX C3D20R, quarter model", "CalculiX C3D20R, full model"
    la, ln = "lpm-dr adr", "lpm-dr newton-pcg"
    if not all(s in plate for s in (fq, ff, la, ln)) or not all(s in ten for s in (fq, la, ln)):
        return []
    L = ["### Where each code is ahead", ""]
    q0, qN = plate[fq][0], plate[fq][-1]
    lfin = min(plate[la][-1], plate[ln][-1], key=lambda r: r["wall"])
    l4 = [r for r in plate[ln] if r["n"] == 4][0]
    fastest_lpm = {r["n"]: min((x for x in plate[la] + plate[ln] if x["n"] == r["n"]), key=lambda x: x["wall"])
                   for r in plate[la]}

    def bytes_per_unknown(r, base):
        return 1e6 * (r["rss_mb"] - base) / r["unknowns"]
    base_l = min(r["rss_mb"] for r in plate[la] + plate[ln])
    base_f = min(r["rss_mb"] for r in plate[fq] + ten[fq])
    fN = plate[ff][-1]
    L.append(
        "* **Smooth elastic fields: CalculiX is far ahead in accuracy per second.** On the plate its coarsest quarter "
        f"mesh ({q0['level']}, {q0['wall']:.2f} s, {q0['rss_mb']:.0f} MB) has w̄ within {abs(q0['w_err']):.2f} % and "
        f"τ̄xz within {abs(q0['txz_err']):.2f} %; lpm-dr first gets w̄ below that at 4 layers/ply ({e(l4['w_err'])} %, "
        f"{fastest_lpm[4]['wall']:.0f} s) and its τ̄xz error is still {e(lfin['txz_err'])} % at {lfin['level']} "
        f"({lfin['particles']} particles, {lfin['wall']:.0f} s). ccx's finest quarter mesh ({qN['level']}, {qN['wall']:.0f} s) "
        f"is within {abs(qN['w_err']):.3f} % (w̄), {abs(qN['sx_top_err']):.2f} % (σ̄x) and {abs(qN['txz_err']):.2f} % (τ̄xz). "
        "The quadratic bricks converge at a high rate on this smooth field (w̄: "
        + ", ".join(f"{e(r['w_err'], 3)}" for r in plate[fq]) +
        " %), lpm-dr at about first to second order with a sign change of the w̄ error between 4 and 5 layers per ply ("
        + ", ".join(f"{e(r['w_err'])}" for r in plate[la]) +
        " % for " + ", ".join(str(r["n"]) for r in plate[la]) + " layers/ply: it heads for a small negative offset, "
        "as the cylindrical-bending strips of §1 do). Even on lpm-dr's domain (ccx full model, 4× the unknowns of the "
        f"quarter) ccx reaches w̄ {e(plate[ff][1]['w_err'], 3)} % in {plate[ff][1]['wall']:.1f} s.")
    t0, tN = ten[fq][0], ten[fq][-1]
    tl = min(ten[la][-1], ten[ln][-1], key=lambda r: r["wall"])
    e3d = _fe_3d_E(sp)
    L.append(
        "* **Coupon: CalculiX is converged at its coarsest mesh.** The 8×2×1 quarter mesh "
        f"({t0['wall']:.2f} s, {t0['rss_mb']:.0f} MB) gives E_gauge within {abs(100 * (t0['E_gauge'] / e3d - 1)):.3f} % of its "
        f"finest mesh; lpm-dr is {e(100 * (tl['E_gauge'] / e3d - 1))} % off the 3D value at {tl['level']} "
        f"({tl['particles']} particles, {tl['wall']:.0f} s), converging at about first order (the free-surface layers, "
        "Findings above). No lpm-dr resolution within reach here matches the FE on this problem.")
    lpm_all = plate[la] + plate[ln] + ten[la] + ten[ln]
    bl = [bytes_per_unknown(r, base_l) for r in lpm_all if r["unknowns"] > 1e5]
    fe_all = plate[fq] + plate[ff] + ten[fq] + ten.get(ff, [])
    bf = [bytes_per_unknown(r, base_f) for r in fe_all if r["unknowns"] > 2e4]
    big_l = max(lpm_all, key=lambda r: r["unknowns"])
    big_f = max(fe_all, key=lambda r: r["rss_mb"])
    L.append(
        "* **Memory: lpm-dr is far ahead per unknown.** It is matrix-free: above the ≈ "
        f"{base_l:.0f} MB of an empty process it needs {min(bl):.0f}–{max(bl):.0f} bytes per unknown, growing linearly "
        f"({big_l['unknowns']} unknowns in {big_l['rss_mb']:.0f} MB). The direct solver's factor grows faster than "
        f"linearly: {min(bf) / 1000:.0f}–{max(bf) / 1000:.0f} kB per equation here ({big_f['unknowns']} equations, "
        f"{big_f['series'].split(', ')[1]}, {big_f['level']}: {big_f['rss_mb']:.0f} MB), 2 threads adding to it. At equal "
        "accuracy the picture is mixed, because ccx needs far fewer unknowns: for w̄ within 0.5 % lpm-dr (4 layers/ply, "
        f"{l4['rss_mb']:.0f} MB) used less memory than the cheapest ccx model that reached it ({_cheapest(plate[fq], 'w_err', 0.5, 'rss_mb')['rss_mb']:.0f} MB), "
        f"for σ̄x at the top within 1 % ({_cheapest(plate[la] + plate[ln], 'sx_top_err', 1.0, 'rss_mb')['rss_mb']:.0f} against "
        f"{_cheapest(plate[fq], 'sx_top_err', 1.0, 'rss_mb')['rss_mb']:.0f} MB) too, but for τ̄xz and for the coupon ccx "
        "is ahead in memory as well. The memory advantage decides where a direct FE solve no longer fits: the full "
        f"ccx plate at {fN['level']} already took {fN['rss_mb'] / 1000:.1f} GB for {fN['unknowns']} equations.")
    L.append(
        "* **Time per unknown: lpm-dr is cheaper** (wall "
        + f"{1e3 * lfin['wall'] / lfin['unknowns']:.2f} ms per unknown at {lfin['level']} on the plate, ccx "
        + f"{1e3 * fN['wall'] / fN['unknowns']:.2f} ms at its full {fN['level']} mesh, {1e3 * qN['wall'] / qN['unknowns']:.2f} ms "
        f"at the quarter {qN['level']}), and its cost grows as N × iterations with the iterations ∝ the resolution "
        "(N^4/3), the direct solver's faster. But on these smooth problems equal unknowns is far from equal accuracy: "
        "the quadratic bricks need one to two orders of magnitude fewer unknowns for the same error, which more than "
        "makes up for it at every size reached here.")
    ratio_p = [min(x["wall"] for x in plate[la] if x["n"] == r["n"]) / r["wall"] for r in plate[ln]]
    ratio_t = [r["wall"] / min(x["wall"] for x in ten[la] if x["n"] == r["n"]) for r in ten[ln]]
    L.append(
        f"* **lpm-dr's two solvers**: newton-pcg was {min(ratio_p):.1f}–{max(ratio_p):.1f}× faster than adr on the plate "
        f"(bending, where ADR needs many steps), adr {min(ratio_t):.1f}–{max(ratio_t):.1f}× faster than newton-pcg on the "
        "coupon (in-plane tension); the answers agree to the tolerance.")
    tol = _tolerance_rows(sp)
    if tol:
        parts, ratios, savings, at6, stalled, reached = [], [], [], [], [], []
        for (problem, solver), rows in sorted(tol.items()):
            ok = [r for r in rows if r.get("rc", 0) == 0]
            if len(ok) < 2:
                continue
            pn = "plate" if problem == "plate" else "coupon"
            vkey = "w_bar" if problem == "plate" else "E_gauge"
            ref = min(ok, key=lambda r: r["tolerance"])
            disc = abs(ref["w_err" if problem == "plate" else "E_err"])
            serr = {r["tolerance"]: abs(100 * (r[vkey] / ref[vkey] - 1)) for r in ok}
            good = [r for r in ok if serr[r["tolerance"]] <= 0.1 * disc]
            loose = max(good, key=lambda r: r["tolerance"]) if good else ref
            r6 = [r for r in ok if r["tolerance"] == 1e-6]
            r4 = [r for r in ok if r["tolerance"] == 1e-4]
            if r6:
                parts.append(f"{pn} {solver}: {loose['tolerance']:.0e} ({loose['iterations']} iterations, {loose['wall']:.1f} s, "
                             f"against {r6[0]['iterations']}, {r6[0]['wall']:.1f} s at 10⁻⁶)")
                at6.append(f"{pn} {solver} {serr[1e-6]:.1e} %")
            if solver == "adr":
                rs = [serr[t] / 100 / t for t in (1e-3, 1e-4, 1e-5) if t in serr]
                if rs:
                    ratios.append(f"{min(rs):.1f}–{max(rs):.1f} times the tolerance on the {pn}")
                if r4 and r6:
                    savings.append(100 * (1 - r4[0]["iterations"] / r6[0]["iterations"]))
            for r in rows:
                if r.get("rc", 0) != 0:
                    import re
                    m_ = re.search(r"relative residual ([0-9.eE+-]+)", " ".join(r.get("error") or []))
                    stalled.append((pn, solver, r["tolerance"], f" at {float(m_.group(1)):.2g}" if m_ else ""))
                else:
                    reached.append((pn, solver, r["tolerance"], ""))
        smallest = min(t for _, _, t, _ in stalled + reached)
        st = sorted({f"{pn} {solver} (stopped{why})" for pn, solver, t, why in stalled})
        rc = sorted({f"{pn} {solver}" for pn, solver, t, _ in reached if t == smallest})
        L.append(
            "* **Solver tolerance** (table above). The largest tolerance whose solver error is below a tenth of the "
            "discretisation error at that resolution: " + "; ".join(parts) + ". The same tolerance does not mean the "
            "same solver error for the two solvers: ADR's relative solver error is " + " and ".join(ratios) + ", "
            "decade by decade; Newton-PCG's is far smaller (its last Newton step overshoots the tolerance). ADR's "
            "iterations grow by a roughly constant number per decade, so 10⁻⁴ instead of 10⁻⁶ saves "
            + (f"{min(savings):.0f}–{max(savings):.0f} %" if savings else "?") + " of the iterations (the wall times of "
            "these few-second runs are within the load noise). Solver error at the "
            "default 10⁻⁶: " + ", ".join(at6) + f". {smallest:.0e} was "
            + (f"not reached by {', '.join(st)}: the residual stops decreasing just above it (the ADR run then ends "
               "at solver.max_iterations, the Newton-PCG one as soon as its iterations stall, yet with the same "
               "message \"did not converge in <max_iterations> iterations\")"
               if st else "reached by every run")
            + (f", but was by {', '.join(rc)}" if st and rc else "") + ".")
    L.append(
        "* **Not compared here**: what lpm-dr is for — damage, cracks and delamination growing by bond breaking without "
        "remeshing, which this linear C3D20R model cannot do at all. The comparison covers only the elastic problems "
        "with exact answers; it says nothing about the cost of a progressive-failure FE analysis.")
    L.append("")
    return L


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


def table_bending(rows, plate=False):
    out = ["| layers/ply | particles | iterations | wall s | w̄ lpm-dr | w̄ exact | error % | σ̄x top layer lpm-dr | exact | error % "
           "| τ̄xz mid lpm-dr | exact | error % |",
           "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for _, r in rows:
        out.append(f"| {r['meta']['n']} | {r['particles']} | {r['iterations']} | {r['wall_seconds']:.1f} | "
                   f"{f(r['w_bar'], 5)} | {f(r['w_bar_exact'], 5)} | {e(r['w_err'])} | {f(r['sx_top'])} | "
                   f"{f(r['sx_top_exact'])} | {e(r['sx_top_err'])} | {f(r['txz_mid'])} | {f(r['txz_mid_exact'])} | "
                   f"{e(r['txz_err'])} |")
    ns = [r["meta"]["n"] for _, r in rows]
    out.append("")
    out.append("Observed order of the w̄ error between successive resolutions (error ∝ R^p): "
               + ", ".join(f"{a}→{b}: {p}" for a, b, p in zip(ns, ns[1:], orders(ns, [r["w_err"] for _, r in rows])))
               + "; of the σ̄x(top) error: "
               + ", ".join(f"{a}→{b}: {p}" for a, b, p in zip(ns, ns[1:], orders(ns, [r["sx_top_err"] for _, r in rows])))
               + ".")
    return out


def write(results: dict, md_path: Path, img: Path):
    written = plots(results, img)
    L = []
    add = L.append
    add("# Verification against exact elasticity, CLT, Lekhnitskii and the FE reference")
    add("")
    add(f"Generated by `tools/verify` ({datetime.date.today().isoformat()}, commit {_git('rev-parse', '--short', 'HEAD')}"
        f"{' + local changes' if _git('status', '--porcelain', '--untracked-files=no') else ''}); "
        "the raw numbers of every run are in `build/verify/results.json`, the scenes in `build/verify/<case>/config.json`. "
        "Wall times are those of this 2-core machine shared with other jobs (load average 6–8), 2 threads; "
        "they vary by 2× between repeated runs.")
    add("")
    add("What is verified is the plain lattice of docs/theory.md: every scene sets `lattice.surface_correction` to "
        "`\"off\"`. The default free-face rule (`\"mirror\"`) on the bending scenes is measured in "
        "docs/validation/free_edge.md §5 and docs/surface_correction.md (`tools/validation/face_rules_lpm.py`): "
        "within 0.15 point of these numbers in cylindrical bending, slightly closer to Pagano in the square plates.")
    add("")
    add("Rerun: `tools/verify` (≈ 30–40 min here for the accuracy cases, plus ≈ 25 min for the speed study; cached runs "
        "are skipped, `--force` reruns; `--only cyl,plate,...`). The speed study against CalculiX alone (§6): "
        "`tools/verify --only speed [--force]` (needs `ccx` and `/usr/bin/time`; its timings are only comparable "
        "within one run, so rerun it with `--force` after rebuilding). The cheapest cases are regular tests: "
        "`tests/app/test_verification.cpp`.")
    add("")
    L.extend(findings(results))
    add("")
    add(METHOD.rstrip())
    add("")

    # ---------------------------------------------------------------- cylindrical
    add("## 1. Cylindrical bending (Pagano 1969), [0/90/0], plane strain")
    add("")
    add("w̄ = 100 E2 |w(L/2, 0)|/(q0 h S⁴); σ̄x = σx/(q0 S²) at the centre (top particle layer, z = h/2 − R); "
        "τ̄xz = τxz/(q0 S) at the mid-plane, at the column next to the support, mapped to x = 0 by cos(πx/L). "
        "The exact values are evaluated at the lattice's own sample points; for w̄ these are the centre values "
        "2.8872 (Pagano 1969: 2.887), 0.9316 and 0.6173 for S = 4, 10, 20 (tools/lpm_ref), for the stresses they lie "
        "R inside the surface and next to the support.")
    add("")
    for S in (4, 10, 20):
        rows = [(k, v) for k, v in family(results, f"cyl_S{S}_n") if "_w" not in k]
        if not rows:
            continue
        add(f"### S = {S}")
        add("")
        L.extend(table_bending(rows))
        add("")
    wrows = [(k, v) for k, v in results.items() if k.startswith("cyl_S4_n4")]
    if len(wrows) > 1:
        add("**Strip width** (u_y = 0 on every particle; S = 4, 4 layers per ply): "
            + ", ".join(f"{v['meta']['ny']} particles wide: w̄ = {v['w_bar']:.5f}" for _, v in sorted(wrows, key=lambda kv: kv[1]["meta"]["ny"]))
            + ". The strip width does not matter (the default of the tool is 2).")
        add("")
    # ---------------------------------------------------------------- plates
    add("## 2. Pagano square plates (Pagano 1970), full plates")
    add("")
    add("Same quantities; σ̄x is read one column off the centre and τ̄xz next to the x = 0 support, "
        "both mapped to Pagano's points (a/2, b/2) and (0, b/2) by the load harmonic. Pagano's published "
        "w̄: [0/90/0] 2.0059 (S = 4), 0.7530 (S = 10); [0/90/90/0] 1.9367, 0.7370 (tools/lpm_ref).")
    add("")
    for ang in ("0-90-0", "0-90-90-0"):
        for S in (4, 10):
            rows = family(results, f"platefull_{ang}_S{S}_n")
            if not rows:
                continue
            add(f"### [{ang.replace('-', '/')}], S = {S}")
            add("")
            L.extend(table_bending(rows, plate=True))
            add("")
    # ---------------------------------------------------------------- symmetry
    sym = [(k, v) for k, v in results.items() if k.startswith("plate_")]
    if sym:
        add("## 3. Quarter models: symmetry planes in the lattice")
        add("")
        add("The quarter plate [0, a/2]² with the normal displacement fixed on the particle layers lying in the "
            "symmetry planes (and half/quarter load on them), against the full plate at the same resolution:")
        add("")
        add("| case | layers/ply | particles quarter / full | w̄ quarter | w̄ full | quarter − full % | σ̄x top quarter | full |")
        add("|---|---:|---:|---:|---:|---:|---:|---:|")
        for k, v in sorted(sym, key=lambda kv: (kv[0].split("_S")[0], kv[1]["meta"]["S"], kv[1]["meta"]["n"])):
            full = results.get(k.replace("plate_", "platefull_"))
            if not full:
                continue
            add(f"| [{'/'.join(map(str, v['meta']['angles']))}] S = {v['meta']['S']} | {v['meta']['n']} | "
                f"{v['particles']} / {full['particles']} | {f(v['w_bar'], 5)} | {f(full['w_bar'], 5)} | "
                f"{e(100 * (v['w_bar'] - full['w_bar']) / full['w_bar'])} | {f(v['sx_top'])} | {f(full['sx_top'])} |")
        add("")
        add(SYMMETRY.rstrip())
        add("")
    # ---------------------------------------------------------------- tension
    rows = family(results, "tension_")
    if rows:
        add("## 4. [0/90]s IM7/8552 coupon in tension: modulus")
        add("")
        add("10 × 2.5 × 1 mm, plies 0.25 mm; one clamp layer at each end at x' = 0 and x' = 10 mm (the lattice is "
            "10 mm + 2R long), as in the FE model; u_x = 0.02 mm. E_gauge = (F/(W h)) / ε with ε from the mean u_x of "
            "the particle layers at x' = 2.5 and 7.5 mm (away from the grips). CLT: Ex of the free laminate. FE: "
            "CalculiX C3D20R, finest mesh (docs/fe_reference.md): F/u = 22644.7 N/mm, mid-section σx = 344.21 MPa "
            "(0°) and 18.107 MPa (90°).")
        add("")
        add("| layers/ply | particles | iterations | wall s | E_gauge MPa | E CLT | error % | F/u N/mm | FE | error % | σx 0° MPa | σx 90° MPa |")
        add("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for _, r in rows:
            add(f"| {r['meta']['n']} | {r['particles']} | {r['iterations']} | {r['wall_seconds']:.1f} | {r['E_gauge']:.0f} | "
                f"{r['E_clt']:.0f} | {e(r['E_err'])} | {r['F_over_u']:.1f} | 22644.7 | {e(r['Fu_err_fe'])} | "
                f"{r['sx0']:.2f} | {r['sx90']:.3f} |")
        ns = [r["meta"]["n"] for _, r in rows]
        add("")
        add("Observed order of the E_gauge error: "
            + ", ".join(f"{a}→{b}: {p}" for a, b, p in zip(ns, ns[1:], orders(ns, [r["E_err"] for _, r in rows])))
            + "; of the F/u error against FE: "
            + ", ".join(f"{a}→{b}: {p}" for a, b, p in zip(ns, ns[1:], orders(ns, [r["Fu_err_fe"] for _, r in rows])))
            + ".")
        add("")
    # ---------------------------------------------------------------- hole
    rows = family(results, "hole_")
    if rows:
        r0 = rows[-1][1]
        eng = r0["eng"]
        add("## 5. Open-hole [0/90]s: stress concentration")
        add("")
        add(f"Plate W × 2W, W = 8r (D/W = {r0['lam']:.2f}), hole radius r = m spacings; one particle layer per ply "
            "(h = 4·2R: Lekhnitskii's plane-stress solution is the thin limit); roller ends (u_x = 0 and u_x = 0.1 % of "
            "the length, y pinned on one column) so the far field is uniform, and u_z = 0 on the bottom layer (a "
            "frictionless table against the plate's soft out-of-plane modes; it cut the iterations by 2.5×). K_T = thickness-mean σx on the net "
            "section / gross stress F/(W h). Reference: Lekhnitskii K_T∞ for the CLT-homogenised laminate "
            f"(Ex = {eng['Ex']:.0f}, Ey = {eng['Ey']:.0f}, Gxy = {eng['Gxy']:.0f} MPa, νxy = {eng['nuxy']:.4f}): "
            f"K_T∞ = {r0['kt_inf']:.4f}, times Tan's finite-width correction {r0['fwc_tan']:.4f} "
            f"(Heywood's: {r0['fwc_heywood']:.4f}).")
        add("")
        add("| r / spacing | particles | iterations | wall s | y/r first row | K first row lpm-dr | reference there | error % "
            "| K second row lpm-dr | reference there | error % | mean σx net section / σ gross (exact W/(W−D)) | reference profile |")
        add("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for _, r in rows:
            add(f"| {r['meta']['m']} | {r['particles']} | {r['iterations']} | {r['wall_seconds']:.1f} | "
                f"{r['y_edge_particle'] / r['meta']['r']:.4f} | {r['k_edge_particle']:.3f} | {r['k_ref_at_particle']:.3f} | "
                f"{e(r['k_err_particle'])} | {r['k_row2']:.3f} | {r['k_ref_row2']:.3f} | {e(r['k_err_row2'])} | "
                f"{r['net_mean']:.4f} ({r['net_mean_exact']:.4f}) | {r['net_mean_ref']:.4f} |")
        add("")
        add(f"The reference peak, at the hole edge itself, is K_T = {r0['kt_ref']:.3f}; the lattice has no particle "
            "there (the first row is at r + R). The 'reference' at a row is the infinite-plate Lekhnitskii field at that "
            "point times Tan's factor — Tan's own assumption (the whole profile scaled); it integrates to "
            f"{r0['net_mean_ref']:.3f} instead of W/(W−D) = {r0['net_mean_exact']:.3f}, i.e. it is not in equilibrium "
            "and is only a guide away from the edge.")
        add("")
    # ---------------------------------------------------------------- speed against error
    sp = results.get("speed")
    if sp:
        L.extend(speed_section(sp))
        add("")
        for p in speed_plots(sp, img):
            add(f"![{p.stem}](img/{p.name})")
            add("")
    # ---------------------------------------------------------------- plots + weak points
    add("## Plots")
    add("")
    for p in written:
        add(f"![{p.stem}](img/{p.name})")
        add("")
    md_path.write_text("\n".join(L) + "\n")


if __name__ == "__main__":
    res = json.loads((ROOT / "build" / "verify" / "results.json").read_text())
    write(res, ROOT / "docs" / "verification.md", ROOT / "docs" / "img")
    print("docs/verification.md written")
