#!/usr/bin/python3
"""Free-face rules of the lattice, prototyped outside the engine (issue 15 item 4, docs/validation/free_edge.md §5).

A small, independent, *linearised* implementation of the lattice energy of docs/theory.md §2-§3 (tensor
closure, 0/90 plies, simple-cubic lattice with the 6 + 12 neighbour shells, each bond end with its own
ply's constants) on a box of sites, solved directly (scipy sparse LU).  A free face enters through
"ghost" bond ends: a bond end whose neighbour site is off the box may be given a ghost elongation made
from the particle's present bonds, which enters the local term (its family's k) and the shell sums S, W
like a real bond end (docs/theory.md §5 with weights).  Rules:

* ``plain``   -- no ghosts (docs/theory.md exactly; lpm-dr's default);
* ``twin``    -- the ghost of a missing bond d is the elongation of its collinear opposite bond -d
                 (this is lpm-dr's lattice.surface_correction, docs/surface_correction.md: weight 2 on -d);
* ``mirror``  -- the ghost is the mean of the opposite bond -d and of the mirror image of d across the
                 face(s) it leaves through (d with those components negated).  Under any homogeneous strain
                 this is the elongation of d under the same strain with the shears through the face
                 (eps_nt) set to zero -- which a traction-free face of a 0/90 ply imposes (sigma_nt =
                 G_nt gamma_nt = 0) -- so a face particle keeps the bulk energy of every admissible
                 homogeneous state (as ``twin`` does) without the spurious shear energy of the outer
                 half-cell that ``twin`` adds in bending.  Where only one of the two exists (edge and
                 corner particles) that one is used.

As in lpm-dr, a bond end of a particle whose displacement is prescribed along an axis the bond has a
component on gets no ghost.  Periodicity along x with an imposed strain eps_x (one layer of sites) gives
the x-invariant strip of the free-edge problem directly, without the end layers of a finite strip.

Checked against lpm-dr (``--check``, a ctest: tools/face-rules-check): particle displacements of the
same finite strip agree to solver tolerance for ``plain``, ``twin`` and ``mirror`` (lpm-dr with
lattice.surface_correction = "off", "twin", "mirror").  Nothing here is used by the engine; it is an
independent model of the rules (tools/validation/face_rules_lpm.py measures the engine itself).

    tools/validation/face_rules.py --check [--binary B]    # against build/release/lpm-dr (~10 s)
    tools/validation/face_rules.py --report [--json F]      # free-edge strip + cylindrical bending, all rules
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lpm_ref import clt  # noqa: E402

SHELL1 = [d for d in itertools.product((-1, 0, 1), repeat=3) if sum(map(abs, d)) == 1]
SHELL2 = [d for d in itertools.product((-1, 0, 1), repeat=3) if sum(map(abs, d)) == 2]


def constants(mat: dict, R: float):
    """k and T per family (a1, a2, a3, d12, d13, d23) in the ply's material frame, tensor closure."""
    m = clt.OrthotropicMaterial(E1=mat["E1"], E2=mat["E2"], G12=mat["G12"], nu12=mat["nu12"], E3=mat["E3"],
                                G13=mat["G13"], G23=mat["G23"], nu13=mat["nu13"], nu23=mat["nu23"])
    C = clt.stiffness_3d(m)
    C11, C22, C33, C12, C13, C23 = C[0, 0], C[1, 1], C[2, 2], C[0, 1], C[0, 2], C[1, 2]
    C44, C55, C66 = C[3, 3], C[4, 4], C[5, 5]
    k = {"a1": 4 * R * (C11 - C12 - C13 + C23 - C44), "a2": 4 * R * (C22 - C12 - C23 + C13 - C55),
         "a3": 4 * R * (C33 - C13 - C23 + C12 - C66), "d12": 4 * R * C66, "d13": 4 * R * C55, "d23": 4 * R * C44}
    a, b, c = C12 - C66, C13 - C55, C23 - C44
    al = [2 * R * (7 * a + 7 * b - 11 * c) / 27, 2 * R * (7 * a - 11 * b + 7 * c) / 27,
          2 * R * (-11 * a + 7 * b + 7 * c) / 27]
    T = {"a1": al[0], "a2": al[1], "a3": al[2], "d12": 0.5 * (al[0] + al[1]), "d13": 0.5 * (al[0] + al[2]),
         "d23": 0.5 * (al[1] + al[2])}
    return k, T


def family(d, angle: int) -> str:
    ax = tuple(int(abs(v)) for v in d)
    if angle % 180 == 90:  # global x is material 2, global y material 1
        ax = (ax[1], ax[0], ax[2])
    return {(1, 0, 0): "a1", (0, 1, 0): "a2", (0, 0, 1): "a3", (1, 1, 0): "d12", (1, 0, 1): "d13",
            (0, 1, 1): "d23"}[ax]


class Box:
    """Sites (i, j, k), 0 <= i < nx etc.; plies along z (angles, layers per ply); periodic in x with
    an imposed strain eps_x if ``periodic_x``."""

    def __init__(self, nx, ny, nz, R, mat, angles, layers_per_ply, periodic_x=False, eps_x=0.0):
        self.nx, self.ny, self.nz, self.R = nx, ny, nz, R
        self.angles, self.npl = list(angles), layers_per_ply
        self.kT = constants(mat, R)
        self.periodic_x, self.eps_x = periodic_x, eps_x
        self.N = nx * ny * nz
        self.fixed = {}  # dof -> value
        self.pins = set()  # fixed dofs that only remove rigid-body modes: no effect on the ghosts

    def idx(self, i, j, k):
        return (i * self.ny + j) * self.nz + k

    def pos(self, i, j, k):
        return np.array([(i + 0.5), (j + 0.5), (k + 0.5)]) * 2 * self.R

    def inside(self, i, j, k):
        return (self.periodic_x or 0 <= i < self.nx) and 0 <= j < self.ny and 0 <= k < self.nz

    def neighbour(self, i, j, k, d):
        """(index, affine shift of u_x) of site (i,j,k)+d, or None if off the box."""
        a, b, c = i + d[0], j + d[1], k + d[2]
        if not self.inside(a, b, c):
            return None
        shift = 0.0
        if self.periodic_x:
            wrap = a // self.nx
            a -= wrap * self.nx
            shift = self.eps_x * wrap * self.nx * 2 * self.R
        return self.idx(a, b, c), shift

    def fix(self, sites, comps, value=0.0, pin=False):
        for s in sites:
            for cpt in comps:
                self.fixed[3 * s + "xyz".index(cpt)] = value
                if pin:
                    self.pins.add(3 * s + "xyz".index(cpt))

    def assemble(self, rule: str):
        """K (3N x 3N) and the right-hand side of the affine (periodic) part."""
        rows, cols, vals = [], [], []
        rhs = np.zeros(3 * self.N)
        kf, Tf = self.kT
        presc = {}
        for dof in set(self.fixed) - self.pins:
            presc.setdefault(dof // 3, set()).add(dof % 3)
        for i, j, k in itertools.product(range(self.nx), range(self.ny), range(self.nz)):
            p = self.idx(i, j, k)
            ang = self.angles[k // self.npl]
            for shell in (SHELL1, SHELL2):
                present = {}
                for d in shell:
                    nb = self.neighbour(i, j, k, d)
                    if nb is None:
                        continue
                    q, shift = nb
                    e = np.array(d, float) / np.linalg.norm(d)
                    # delta l = 1/2 e.(u_q - u_p) + 1/2 e_x shift
                    row = {}
                    for c in range(3):
                        row[3 * q + c] = row.get(3 * q + c, 0.0) + 0.5 * e[c]
                        row[3 * p + c] = row.get(3 * p + c, 0.0) - 0.5 * e[c]
                    present[d] = (row, 0.5 * e[0] * shift)
                ents = [(family(d, ang), row, c0) for d, (row, c0) in present.items()]
                if rule != "plain":
                    for d in shell:
                        if d in present:
                            continue
                        if any(d[c] != 0 and c in presc.get(p, ()) for c in range(3)):
                            continue
                        twin = tuple(-v for v in d)
                        a, b, c = i + d[0], j + d[1], k + d[2]
                        off = [not (self.periodic_x or 0 <= a < self.nx), not (0 <= b < self.ny), not (0 <= c < self.nz)]
                        mirror = tuple(-d[ax] if off[ax] else d[ax] for ax in range(3))
                        cands = [twin] if rule == "twin" else list(dict.fromkeys([twin, mirror]))
                        cands = [cd for cd in cands if cd in present]
                        if not cands:
                            continue
                        row, c0 = {}, 0.0
                        for cd in cands:
                            r_, c_ = present[cd]
                            for key, v in r_.items():
                                row[key] = row.get(key, 0.0) + v / len(cands)
                            c0 += c_ / len(cands)
                        ents.append((family(d, ang), row, c0))
                n = len(ents)
                kv = np.array([kf[f] for f, _, _ in ents])
                Tv = np.array([Tf[f] for f, _, _ in ents])
                M = np.diag(kv) + 0.5 * (np.outer(Tv, np.ones(n)) + np.outer(np.ones(n), Tv))
                keys = sorted(set(key for _, r, _ in ents for key in r))
                kix = {key: a_ for a_, key in enumerate(keys)}
                B = np.zeros((n, len(keys)))
                c = np.zeros(n)
                for r_i, (_, r, c0) in enumerate(ents):
                    for key, v in r.items():
                        B[r_i, kix[key]] += v
                    c[r_i] = c0
                Kl = B.T @ M @ B
                fl = -B.T @ (M @ c)
                ks = np.array(keys)
                rows.append(np.repeat(ks, len(ks)))
                cols.append(np.tile(ks, len(ks)))
                vals.append(Kl.ravel())
                rhs[ks] += fl
        K = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(3 * self.N, 3 * self.N))
        return K, rhs

    def solve(self, rule: str, f_ext=None):
        K, rhs = self.assemble(rule)
        if f_ext is not None:
            rhs = rhs + f_ext
        u = np.zeros(3 * self.N)
        fd = np.array(sorted(self.fixed), dtype=int)
        u[fd] = [self.fixed[d] for d in fd]
        free = np.setdiff1d(np.arange(3 * self.N), fd)
        Kff = K[free][:, free].tocsc()
        b = rhs[free] - K[free][:, fd] @ u[fd]
        u[free] = spla.spsolve(Kff, b)
        return u.reshape(-1, 3)


IM7 = {"E1": 171420, "E2": 9080, "E3": 9080, "G12": 5290, "G13": 5290, "G23": 3500,
       "nu12": 0.32, "nu13": 0.32, "nu23": 0.30}
T_PLY = 0.125


def strip(angles, n, WH, nx=1, periodic=True, eps=1e-3, ends_fixed=False):
    """The free-edge strip of tools/validation/free_edge.py: periodic (x-invariant) or finite with the
    lpm-dr scene's boundary groups (x- fixed in x, x+ displaced, pins at the x- end)."""
    R = T_PLY / (2 * n)
    J = int(round(WH * 4 * T_PLY / (2 * R)))
    b = Box(nx, J, 4 * n, R, IM7, angles, n, periodic_x=periodic, eps_x=eps)
    if not periodic:
        b.fix([b.idx(0, j, k) for j in range(J) for k in range(4 * n)], "x")
        b.fix([b.idx(nx - 1, j, k) for j in range(J) for k in range(4 * n)], "x", eps * (nx - 1) * 2 * R)
    else:
        b.fix([b.idx(0, 0, 0)], "x", pin=True)
    # the rigid-body pins; in the periodic strip they are at every x, so they must not switch off
    # the ghosts of the two corner columns (in the finite strip they sit in the end layer, whose x is
    # prescribed anyway, as in lpm-dr)
    b.fix([b.idx(0, 0, 0)], "yz", pin=periodic)
    b.fix([b.idx(0, J - 1, 0)], "z", pin=periodic)
    return b


def strip_measures(b: Box, u: np.ndarray, i_mid: int):
    J, K = b.ny, b.nz
    dW = np.mean([u[b.idx(i_mid, J - 1, k), 1] - u[b.idx(i_mid, 0, k), 1] for k in range(K)])
    dH = u[b.idx(i_mid, J - 1, K - 1), 2] - u[b.idx(i_mid, J - 1, 0), 2]
    return dW, dH


def check(binary: Path) -> bool:
    """The finite strip against lpm-dr under each rule (lattice.surface_correction = "off", "twin",
    "mirror"): particle displacements."""
    sys.path.insert(0, str(ROOT / "tools" / "validation"))
    import free_edge as V
    ok = True
    for corr, rule in (("off", "plain"), ("twin", "twin"), ("mirror", "mirror")):
        sc = V.scene("0-90s", 1.5, 2, 9)
        sc["lattice"]["surface_correction"] = corr
        # lpm-dr is geometrically exact, this model linear: compare at eps_x = 1e-6 (the nonlinear terms
        # are then 1e-6 of the displacements)
        sc["boundary"][1]["displacement"]["x"] *= 1e-3
        with tempfile.TemporaryDirectory() as td:
            sc["output"]["profiles"] = [{"name": "all%d" % i, "plane": {"normal": "x", "at": (i + 0.5) * 0.0625}}
                                        for i in range(9)]
            cfg = Path(td) / "s.json"
            cfg.write_text(json.dumps(sc))
            subprocess.run([str(binary), "--config", str(cfg), "--threads", "1", "--quiet", "--output", td],
                           check=True, capture_output=True, env=dict(os.environ, OMP_WAIT_POLICY="passive"))
            b = strip([0, 90, 90, 0], 2, 1.5, nx=9, periodic=False, eps=1e-6)
            u = b.solve(rule)
            err, scale = 0.0, np.abs(u).max()
            for i in range(9):
                a = np.genfromtxt(Path(td) / "profiles" / f"all{i}.csv", delimiter=",", names=True)
                for r in a:
                    j, k = int(r["y"] / 0.0625), int(r["z"] / 0.0625)
                    err = max(err, np.abs(np.array([r["ux"], r["uy"], r["uz"]]) - u[b.idx(i, j, k)]).max())
        good = err < 1e-5 * scale
        ok &= good
        print(f"check {rule:6s} vs lpm-dr (surface_correction={corr}): max |du| = {err:.2e} "
              f"(max |u| {scale:.2e}) {'ok' if good else 'FAILED'}")
    return ok


def cylindrical(S: int, n: int, rule: str):
    """Pagano's cylindrical bending [0/90/0] as tools/verify builds it (full span, support layers a span
    apart, u_y = 0 everywhere, strip 2 particles wide, u_x = 0 on the mid-span layer, sinusoidal load on
    the top layer).  Returns w_bar at the centre (mid-plane, mean of the two particles around it)."""
    E2 = 1.0e6
    mat = {"E1": 25 * E2, "E2": E2, "E3": E2, "G12": 0.5 * E2, "G13": 0.5 * E2, "G23": 0.2 * E2,
           "nu12": 0.25, "nu13": 0.25, "nu23": 0.25}
    h, L = 1.0, float(S)
    d = h / (3 * n)
    R = d / 2
    I = round(L / d)
    nxs, nys, nzs = I + 1, 2, 3 * n
    b = Box(nxs, nys, nzs, R, mat, [0, 90, 0], n)
    every = [b.idx(i, j, k) for i in range(nxs) for j in range(nys) for k in range(nzs)]
    b.fix(every, "y")
    b.fix([b.idx(0, j, k) for j in range(nys) for k in range(nzs)], "z")
    b.fix([b.idx(nxs - 1, j, k) for j in range(nys) for k in range(nzs)], "z")
    b.fix([b.idx(I // 2, j, k) for j in range(nys) for k in range(nzs)], "x")
    f = np.zeros(3 * b.N)
    for i in range(1, nxs - 1):
        x = (i + 0.5) * d - 0.5 * d
        for j in range(nys):
            f[3 * b.idx(i, j, nzs - 1) + 2] = -1.0 * math.sin(math.pi * x / L) * d * d
    u = b.solve(rule, f)
    kc = nzs // 2
    w = np.mean([u[b.idx(I // 2, 0, kc - 1), 2], u[b.idx(I // 2, 0, kc), 2]]) if nzs % 2 == 0 \
        else u[b.idx(I // 2, 0, kc), 2]
    return -100.0 * E2 * w / (1.0 * h * S ** 4)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--report", action="store_true")
    ap.add_argument("--binary", type=Path, default=ROOT / "build" / "release" / "lpm-dr")
    ap.add_argument("--json", type=Path, default=ROOT / "docs" / "validation" / "face_rules.json")
    a = ap.parse_args()
    if a.check:
        sys.exit(0 if check(a.binary) else 1)
    if a.report:
        sys.path.insert(0, str(ROOT / "tools" / "fe"))
        import free_edge as FE
        out = {"strip": [], "cylindrical": []}
        fe_cache = {}
        for stack, angles in (("0/90/90/0", [0, 90, 90, 0]), ("90/0/0/90", [90, 0, 0, 90])):
            for WH, ns in ((1.5, (2, 4, 8)), (10.0, (2, 4))):
                key = (stack, WH)
                for n in ns:
                    R = T_PLY / (2 * n)
                    b = strip(angles, n, WH)
                    W = b.ny * 2 * R
                    if key not in fe_cache:
                        fe_cache[key] = FE.solve(stack, WH, t=T_PLY, W=W, ny=64, nz=32, h_edge=T_PLY / 160)
                    fe = fe_cache[key]
                    zs = np.arange(R, 4 * T_PLY, 2 * R)
                    dW_fe = np.mean([fe.displacement(W - R, z)[0] - fe.displacement(R, z)[0] for z in zs])
                    dH_fe = fe.displacement(W - R, 4 * T_PLY - R)[1] - fe.displacement(W - R, R)[1]
                    rec = {"stack": stack, "WH": WH, "n": n, "particles_per_layer": b.N,
                           "fe_dW": dW_fe, "fe_dH_edge": dH_fe}
                    for rule in ("plain", "twin", "mirror"):
                        dW, dH = strip_measures(b, b.solve(rule), 0)
                        rec[rule] = {"dW": dW, "dW_err_pct": 100 * (dW / dW_fe - 1),
                                     "dH_edge": dH, "dH_edge_err_pct": 100 * (dH / dH_fe - 1)}
                    out["strip"].append(rec)
                    print(f"strip [{stack}] W/H={WH:g} n={n}: dW err plain {rec['plain']['dW_err_pct']:+.2f} % "
                          f"twin {rec['twin']['dW_err_pct']:+.2f} % mirror {rec['mirror']['dW_err_pct']:+.2f} %; "
                          f"dH err {rec['plain']['dH_edge_err_pct']:+.2f} / {rec['twin']['dH_edge_err_pct']:+.2f} / "
                          f"{rec['mirror']['dH_edge_err_pct']:+.2f} %", flush=True)
        sys.path.insert(0, str(ROOT / "tools"))
        from lpm_ref import pagano
        for S, ns in ((4, (2, 4, 8)), (20, (2, 4))):
            mat = pagano.pagano_material(1.0)
            exact = float(pagano.cylindrical_bending(mat, [0, 90, 0], [1 / 3] * 3, float(S))
                          .normalized_center_deflection(1.0))
            for n in ns:
                rec = {"S": S, "n": n, "exact": exact}
                for rule in ("plain", "twin", "mirror"):
                    w = cylindrical(S, n, rule)
                    rec[rule] = {"w_bar": w, "err_pct": 100 * (w / exact - 1)}
                out["cylindrical"].append(rec)
                print(f"cylindrical S={S} n={n}: w_bar err plain {rec['plain']['err_pct']:+.2f} % "
                      f"twin {rec['twin']['err_pct']:+.2f} % mirror {rec['mirror']['err_pct']:+.2f} %", flush=True)
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(out, indent=1))
        print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
