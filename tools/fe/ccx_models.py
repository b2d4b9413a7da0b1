#!/usr/bin/python3
"""CalculiX (ccx) finite-element reference models for the verification of lpm-dr.

Every model is a structured mesh of C3D20R bricks (20-node serendipity
hexahedra, 2x2x2 reduced integration) of a cross-ply laminate.  Each ply is
its own element set with its own *SOLID SECTION and *ORIENTATION (0 deg:
fibre along x, 90 deg: fibre along y) and the ply material is given by
*ELASTIC, TYPE=ENGINEERING CONSTANTS.  The deck is written by this module,
ccx is run in a work directory, and the results are read back from the .dat
file (*NODE PRINT U / RF, *EL PRINT S).  No .frd is written.

Problems (see docs/fe_reference.md for the exact definitions):

* :func:`pagano_plate`        -- Pagano (1970) simply supported square plate,
                                 bi-sinusoidal load, quarter model;
* :func:`cylindrical_bending` -- Pagano (1969) cylindrical bending, plane
                                 strain strip one element wide, half model;
* :func:`tension_coupon`      -- [0/90]s IM7/8552 coupon, clamped ends,
                                 prescribed end displacement.

:func:`run_family` runs a mesh family (list of levels) for one problem.

Conventions: z is measured from the laminate mid-plane (-h/2 .. h/2), plies
are listed bottom (z = -h/2) to top.  Loads push down (-z).  Deflections are
reported as ``w_bar`` = 100 E2 (-w) / (q0 h S^4), i.e. positive in the load
direction; stresses keep their sign in these axes (so sigma_x at the top of
a plate under the downward load is negative; Pagano's tables list the
magnitudes / the opposite sign).

Stresses come from the 8 integration-point values that *EL PRINT (GLOBAL=YES:
ccx prints the local material system by default when an *ORIENTATION
applies) writes for each element, with no averaging across elements (the
sigma_x jumps at ply interfaces are kept).  Two recoveries are returned:
keys without suffix extrapolate the 2x2x2 Gauss values trilinearly inside
the element that contains the point (O(dz^2)); keys ending in ``_fit`` use
a per-ply cubic through the 4 nearest Gauss levels of the element column
(see :func:`ply_fit`, O(dz^4)).

Only numpy and the standard library are used.  Run with /usr/bin/python3.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

__all__ = [
    "Material", "pagano_material", "IM7_8552", "parse_stack",
    "BrickMesh", "run_ccx", "parse_dat", "gauss_extrapolate",
    "pagano_plate", "cylindrical_bending", "tension_coupon",
    "default_levels", "run_family", "ccx_available", "exact_reference",
]

REPO = Path(__file__).resolve().parents[2]
CCX = os.environ.get("CCX", "ccx")
GNU_TIME = "/usr/bin/time"


# --------------------------------------------------------------------------
# Materials and stacking
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Material:
    """Orthotropic ply in material axes (1 = fibre, 2 = in-plane transverse,
    3 = thickness).  nu_ij is the major Poisson ratio (strain j / strain i
    under stress i)."""
    E1: float
    E2: float
    E3: float
    nu12: float
    nu13: float
    nu23: float
    G12: float
    G13: float
    G23: float
    name: str = "PLY"


def pagano_material(E2: float = 1.0e6) -> Material:
    """Pagano's ply: E1/E2 = 25, E3 = E2, G12 = G13 = 0.5 E2, G23 = 0.2 E2,
    nu12 = nu13 = nu23 = 0.25."""
    return Material(E1=25.0 * E2, E2=E2, E3=E2, nu12=0.25, nu13=0.25, nu23=0.25,
                    G12=0.5 * E2, G13=0.5 * E2, G23=0.2 * E2, name="PAGANO")


#: IM7/8552 (MPa)
IM7_8552 = Material(E1=171420.0, E2=9080.0, E3=9080.0, nu12=0.32, nu13=0.32, nu23=0.30,
                    G12=5290.0, G13=5290.0, G23=3500.0, name="IM7_8552")


def parse_stack(stack) -> List[int]:
    """'0/90/0' or [0, 90, 0] -> [0, 90, 0] (bottom to top).  Only 0 and 90."""
    if isinstance(stack, str):
        s = stack.strip().strip("[]").replace(",", "/")
        sym = s.endswith("s") or s.endswith("S")
        if sym:
            s = s[:-1].strip("[]")
        ang = [int(float(t)) for t in s.split("/") if t.strip()]
        if sym:
            ang = ang + ang[::-1]
    else:
        ang = [int(a) for a in stack]
    for a in ang:
        if a % 180 not in (0, 90):
            raise ValueError(f"only 0/90 plies are supported, got {a}")
    return ang


def stack_name(angles: Sequence[int]) -> str:
    return "/".join(str(a) for a in angles)


# --------------------------------------------------------------------------
# Structured C3D20R mesh
# --------------------------------------------------------------------------
# Natural coordinates of the 20 nodes (CalculiX / Abaqus C3D20 numbering)
NODE_XI = np.array([
    [-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
    [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1],
    [0, -1, -1], [1, 0, -1], [0, 1, -1], [-1, 0, -1],
    [0, -1, 1], [1, 0, 1], [0, 1, 1], [-1, 0, 1],
    [-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=int)

# Integration points of C3D20R (2x2x2 Gauss) in CalculiX's order
# (gauss3d2 in gauss.f: xi runs fastest, then eta, then zeta).  Checked by
# check_fe.py (imposed quadratic displacement field).
_G = 1.0 / math.sqrt(3.0)
GAUSS_XI = np.array([[i, j, k] for k in (-1, 1) for j in (-1, 1) for i in (-1, 1)], float) * _G


def gauss_extrapolate(values: np.ndarray, xi: float, eta: float, zeta: float) -> np.ndarray:
    """Trilinear extrapolation of integration-point values (8, ncomp) of one
    C3D20R element to the natural point (xi, eta, zeta) in [-1, 1]^3."""
    r = np.array([xi, eta, zeta], float) / _G          # coordinates in the Gauss-point brick
    s = np.sign(GAUSS_XI)                                 # (8, 3) of +-1
    N = np.prod(0.5 * (1.0 + s * r[None, :]), axis=1) * 1.0  # 1/8 prod(1 + s r)
    return N @ values


class BrickMesh:
    """Structured 20-node brick mesh of the box [x0, x0+lx] x [y0, y0+ly] x [z_bottom, z_top].

    ``z_ply``: ply interface z (bottom to top, len = nply + 1); ``nz_per_ply``
    element layers per ply.  Node lattice (i, j, k) with i = 0..2nx etc.; a
    lattice point is a node when at most one of i, j, k is odd.
    """

    def __init__(self, lx: float, ly: float, nx: int, ny: int, z_ply: Sequence[float],
                 nz_per_ply: int, x0: float = 0.0, y0: float = 0.0):
        self.nx, self.ny = int(nx), int(ny)
        self.nply = len(z_ply) - 1
        self.npz = int(nz_per_ply)
        self.nz = self.nply * self.npz
        self.lx, self.ly = lx, ly
        xs = x0 + np.linspace(0.0, lx, 2 * self.nx + 1)
        ys = y0 + np.linspace(0.0, ly, 2 * self.ny + 1)
        zs = [z_ply[0]]
        for p in range(self.nply):
            zz = np.linspace(z_ply[p], z_ply[p + 1], 2 * self.npz + 1)
            zs.extend(zz[1:])
        self.xs, self.ys, self.zs = xs, ys, np.array(zs)
        I, J, K = len(xs), len(ys), len(self.zs)
        ii, jj, kk = np.meshgrid(np.arange(I), np.arange(J), np.arange(K), indexing="ij")
        odd = (ii % 2) + (jj % 2) + (kk % 2)
        exists = odd <= 1
        self.nid = np.zeros((I, J, K), dtype=np.int64)
        # node numbering: k fastest? use i slowest for readability: order (i, j, k)
        self.nid[exists] = np.arange(1, int(exists.sum()) + 1)
        self.nnodes = int(exists.sum())
        idx = np.argwhere(exists)
        self.node_ijk = idx
        self.coords = np.column_stack([xs[idx[:, 0]], ys[idx[:, 1]], self.zs[idx[:, 2]]])
        # elements
        ex, ey, ez = np.meshgrid(np.arange(self.nx), np.arange(self.ny), np.arange(self.nz), indexing="ij")
        ex, ey, ez = ex.ravel(), ey.ravel(), ez.ravel()
        self.nelem = ex.size
        self.elem_ijk = np.column_stack([ex, ey, ez])
        off = NODE_XI + 1  # 0..2
        self.conn = self.nid[2 * ex[:, None] + off[None, :, 0],
                             2 * ey[:, None] + off[None, :, 1],
                             2 * ez[:, None] + off[None, :, 2]]
        assert np.all(self.conn > 0)
        self.eid = np.zeros((self.nx, self.ny, self.nz), dtype=np.int64)
        self.eid[ex, ey, ez] = np.arange(1, self.nelem + 1)
        self.elem_ply = ez // self.npz
        self.z_ply = np.asarray(z_ply, float)

    # ---- selections -------------------------------------------------------
    def nodes_where(self, i=None, j=None, k=None) -> np.ndarray:
        """Node ids on lattice planes; each of i, j, k is None (all), an int
        (negative counts from the end) or a slice."""
        sel = []
        for v in (i, j, k):
            sel.append(slice(None) if v is None else (v if isinstance(v, slice) else [v]))
        ids = self.nid[np.ix_(*[np.arange(self.nid.shape[d])[s] for d, s in enumerate(sel)])]
        ids = ids.ravel()
        return np.unique(ids[ids > 0])

    def element_column(self, ex: int, ey: int) -> np.ndarray:
        return self.eid[ex, ey, :]

    def elem_z(self, e: int) -> Tuple[float, float]:
        ez = self.elem_ijk[e - 1, 2]
        return self.zs[2 * ez], self.zs[2 * ez + 2]

    @property
    def dofs(self) -> int:
        return 3 * self.nnodes


# --------------------------------------------------------------------------
# Deck writing
# --------------------------------------------------------------------------
def _fmt_ids(ids: Sequence[int], per_line: int = 16) -> str:
    ids = [int(v) for v in ids]
    return "\n".join(", ".join(str(v) for v in ids[i:i + per_line]) for i in range(0, len(ids), per_line))


def _orientation_lines(angle: int) -> str:
    if angle % 180 == 0:
        return "1., 0., 0., 0., 1., 0."
    return "0., 1., 0., -1., 0., 0."


class Deck:
    def __init__(self, title: str):
        self.parts: List[str] = [f"** {title}\n** written by tools/fe/ccx_models.py\n"]

    def add(self, s: str):
        self.parts.append(s if s.endswith("\n") else s + "\n")

    def nset(self, name: str, ids):
        self.add(f"*NSET, NSET={name}\n{_fmt_ids(ids)}")

    def elset(self, name: str, ids):
        self.add(f"*ELSET, ELSET={name}\n{_fmt_ids(ids)}")

    def text(self) -> str:
        return "".join(self.parts)


def write_mesh_and_sections(deck: Deck, mesh: BrickMesh, mat: Material, angles: Sequence[int],
                            element: str = "C3D20R"):
    lines = ["*NODE, NSET=NALL"]
    for n, (x, y, z) in enumerate(mesh.coords, start=1):
        lines.append(f"{n}, {x:.14g}, {y:.14g}, {z:.14g}")
    deck.add("\n".join(lines))
    # C3D20R connectivity: 20 nodes over two lines (15 + 5)
    lines = [f"*ELEMENT, TYPE={element}, ELSET=EALL"]
    for e in range(mesh.nelem):
        c = mesh.conn[e]
        lines.append(f"{e + 1}, " + ", ".join(str(v) for v in c[:15]) + ",")
        lines.append(", ".join(str(v) for v in c[15:]))
    deck.add("\n".join(lines))
    m = mat
    deck.add(f"*MATERIAL, NAME={m.name}\n*ELASTIC, TYPE=ENGINEERING CONSTANTS\n"
             f"{m.E1:.10g}, {m.E2:.10g}, {m.E3:.10g}, {m.nu12:.10g}, {m.nu13:.10g}, {m.nu23:.10g}, "
             f"{m.G12:.10g}, {m.G13:.10g}\n{m.G23:.10g}, 0.")
    for a in sorted(set(int(a) % 180 for a in angles)):
        deck.add(f"*ORIENTATION, NAME=OR{a}, SYSTEM=RECTANGULAR\n{_orientation_lines(a)}")
    for p, a in enumerate(angles):
        ids = np.nonzero(mesh.elem_ply == p)[0] + 1
        deck.elset(f"PLY{p + 1}", ids)
        deck.add(f"*SOLID SECTION, ELSET=PLY{p + 1}, MATERIAL={m.name}, ORIENTATION=OR{int(a) % 180}")


def boundary_lines(nset: str, dofs: Sequence[int], value: float = 0.0) -> str:
    out = []
    for d in dofs:
        if value == 0.0:
            out.append(f"{nset}, {d}, {d}")
        else:
            out.append(f"{nset}, {d}, {d}, {value:.14g}")
    return "\n".join(out)


# --------------------------------------------------------------------------
# Consistent nodal loads of a pressure on the top face
# --------------------------------------------------------------------------
# 8-node serendipity quadrilateral: top face of the brick = nodes 5,6,7,8,13,14,15,16
TOP_FACE_LOCAL = [4, 5, 6, 7, 12, 13, 14, 15]
_QUAD8_XI = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0, -1], [1, 0], [0, 1], [-1, 0]], float)


def quad8_shape(xi: float, eta: float) -> np.ndarray:
    N = np.empty(8)
    for a, (xa, ya) in enumerate(_QUAD8_XI):
        if xa != 0 and ya != 0:
            N[a] = 0.25 * (1 + xi * xa) * (1 + eta * ya) * (xi * xa + eta * ya - 1)
        elif xa == 0:
            N[a] = 0.5 * (1 - xi * xi) * (1 + eta * ya)
        else:
            N[a] = 0.5 * (1 + xi * xa) * (1 - eta * eta)
    return N


def consistent_top_load(mesh: BrickMesh, q: Callable[[np.ndarray, np.ndarray], np.ndarray],
                        ngauss: int = 6) -> Dict[int, float]:
    """Nodal z-forces  F_a = -int_face N_a q(x, y) dA  on the top face
    (pressure q pushing down), Gauss-Legendre ngauss x ngauss per face."""
    g, w = np.polynomial.legendre.leggauss(ngauss)
    Ns = np.array([[quad8_shape(xi, eta) for eta in g] for xi in g])  # (ng, ng, 8)
    W = np.outer(w, w)
    F: Dict[int, float] = {}
    ez = mesh.nz - 1
    for ex in range(mesh.nx):
        x0, x1 = mesh.xs[2 * ex], mesh.xs[2 * ex + 2]
        for ey in range(mesh.ny):
            y0, y1 = mesh.ys[2 * ey], mesh.ys[2 * ey + 2]
            X = 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * g[:, None] * np.ones((1, ngauss))
            Y = 0.5 * (y0 + y1) + 0.5 * (y1 - y0) * g[None, :] * np.ones((ngauss, 1))
            jac = 0.25 * (x1 - x0) * (y1 - y0)
            qv = q(X, Y) * W * jac  # (ng, ng)
            fe = -np.einsum("ij,ija->a", qv, Ns)
            e = mesh.eid[ex, ey, ez]
            nodes = mesh.conn[e - 1, TOP_FACE_LOCAL]
            for n, f in zip(nodes, fe):
                F[int(n)] = F.get(int(n), 0.0) + float(f)
    return F


def cload_lines(F: Dict[int, float], dof: int = 3, skip=()) -> str:
    """*CLOAD data lines; nodes in ``skip`` (dof fixed there: the force would
    only go into the reaction, and ccx rejects loads on fixed dofs) are left out."""
    skip = set(int(v) for v in skip)
    return "\n".join(f"{n}, {dof}, {f:.12e}" for n, f in sorted(F.items()) if f != 0.0 and n not in skip)


# --------------------------------------------------------------------------
# Running ccx
# --------------------------------------------------------------------------
def ccx_available() -> bool:
    return shutil.which(CCX) is not None


def run_ccx(workdir: Path, jobname: str, threads: int = 1, timeout: float = 600.0) -> dict:
    """Run ``ccx -i jobname`` in workdir.  Returns wall seconds
    (time.perf_counter around the run), the peak RSS of the ccx process in MB
    ("Maximum resident set size" of ``/usr/bin/time -v`` when installed,
    else the os.wait4 rusage of the child), the solver named in the ccx log
    and the number of equations (free dofs)."""
    exe = shutil.which(CCX)
    if exe is None:
        raise RuntimeError("ccx not found: apt-get install -y calculix-ccx")
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(threads)
    env["CCX_NPROC_EQUATION_SOLVER"] = str(threads)
    env["CCX_NPROC_STIFFNESS"] = str(threads)
    env["CCX_NPROC_RESULTS"] = str(threads)
    log_path = workdir / f"{jobname}.log"
    time_path = workdir / f"{jobname}.time"
    cmd = [exe, "-i", jobname]
    use_time = os.path.exists(GNU_TIME)
    if use_time:
        if time_path.exists():
            time_path.unlink()
        cmd = [GNU_TIME, "-v", "-o", str(time_path)] + cmd
    with open(log_path, "w") as log:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, cwd=str(workdir), stdout=log,
                             stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env)
        deadline = t0 + timeout
        while True:
            pid, status, ru = os.wait4(p.pid, os.WNOHANG)
            if pid != 0:
                break
            if time.perf_counter() > deadline:
                p.kill()
                pid, status, ru = os.wait4(p.pid, 0)
                p.returncode = -9
                raise RuntimeError(f"ccx timed out after {timeout} s in {workdir}")
            time.sleep(0.02)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
    text = log_path.read_text(errors="replace")
    if p.returncode != 0 or "*ERROR" in text:
        err = [l for l in text.splitlines() if "ERROR" in l]
        raise RuntimeError(f"ccx failed (rc={p.returncode}) in {workdir}: {err[:5]}")
    solver = "unknown"
    m = re.search(r"Factoring the system of equations using the (.+?) solver", text)
    if m:
        solver = m.group(1).strip()
    neq = None
    m = re.search(r"number of equations\s*\n\s*(\d+)", text)
    if m:
        neq = int(m.group(1))
    warnings = sorted(set(l.strip() for l in text.splitlines() if "WARNING" in l))
    rss_kb, rss_src = None, None
    if use_time and time_path.exists():
        m = re.search(r"Maximum resident set size \(kbytes\):\s*(\d+)", time_path.read_text())
        if m:
            rss_kb, rss_src = int(m.group(1)), "/usr/bin/time -v"
    if rss_kb is None:
        # rusage of this child; includes the pre-exec (vfork) high-water mark of
        # this Python process, so small runs read too high
        rss_kb, rss_src = ru.ru_maxrss, "wait4 rusage"
    # CPU time (user + system) of the child and its children (ccx under /usr/bin/time)
    cpu = ru.ru_utime + ru.ru_stime
    cpus = [int(v) for v in re.findall(r"Using up to (\d+) cpu\(s\) for spooles", text)]
    return {"wall_seconds": wall, "peak_rss_mb": rss_kb / 1024.0, "rss_source": rss_src,
            "cpu_seconds": cpu, "cpus_spooles": max(cpus) if cpus else None,
            "solver": solver, "equations": neq, "warnings": warnings}


_NUM = r"[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?"


def parse_dat(path: Path) -> dict:
    """Parse a CalculiX .dat file.  Returns a dict

    * ``disp[set] = {node: (ux, uy, uz)}``
    * ``stress[set] = {(elem, ip): (sxx, syy, szz, sxy, sxz, syz)}``
    * ``force[set] = {node: (fx, fy, fz)}``, ``force_total[set] = (fx, fy, fz)``
    (last time increment wins)."""
    out = {"disp": {}, "stress": {}, "force": {}, "force_total": {}}
    cur = None
    for line in Path(path).read_text().splitlines():
        s = line.strip()
        if not s:
            continue
        low = s.lower()
        m = re.match(r"(displacements|stresses|forces|total force)\b.*for set (\S+) and time", low)
        if m:
            kind, name = m.group(1), m.group(2).upper()
            key = {"displacements": "disp", "stresses": "stress", "forces": "force",
                   "total force": "force_total"}[kind]
            if key == "force_total":
                cur = (key, name)
            else:
                out[key][name] = {}
                cur = (key, name)
            continue
        if cur is None:
            continue
        toks = s.split()
        vals = []
        for t in toks:  # trailing non-numeric tokens (orientation names) are ignored
            try:
                vals.append(float(t))
            except ValueError:
                break
        if not vals:
            cur = None
            continue
        key, name = cur
        if key == "disp" or key == "force":
            out[key][name][int(vals[0])] = tuple(vals[1:4])
        elif key == "stress":
            out[key][name][(int(vals[0]), int(vals[1]))] = tuple(vals[2:8])
        elif key == "force_total":
            out[key][name] = tuple(vals[0:3])
    return out


def element_ip_stress(stress_block: dict, e: int) -> np.ndarray:
    """(8, 6) integration-point stresses of element e, component order
    sxx, syy, szz, sxy, sxz, syz."""
    return np.array([stress_block[(e, ip)] for ip in range(1, 9)])


SCOMP = {"sx": 0, "sy": 1, "sz": 2, "txy": 3, "txz": 4, "tyz": 5}


def column_profile(mesh: BrickMesh, block: dict, ex: int, ey: int, xi: float, eta: float,
                   zetas=(-1.0, 0.0, 1.0)) -> List[dict]:
    """Stress profile along the element column (ex, ey) at natural in-plane
    point (xi, eta): for every element and every zeta in ``zetas`` one record
    {z, ply, elem, sx, sy, sz, txy, txz, tyz} (interface points appear once
    per adjacent element)."""
    recs = []
    for e in mesh.element_column(ex, ey):
        e = int(e)
        vals = element_ip_stress(block, e)
        z0, z1 = mesh.elem_z(e)
        for zt in zetas:
            s = gauss_extrapolate(vals, xi, eta, zt)
            r = {"z": 0.5 * (z0 + z1) + 0.5 * (z1 - z0) * zt, "ply": int(mesh.elem_ply[e - 1]),
                 "elem": e}
            r.update({k: float(s[i]) for k, i in SCOMP.items()})
            recs.append(r)
    return recs


def profile_value_at(recs: List[dict], comp: str, z: float, ply: Optional[int] = None,
                     tol: float = 1e-9) -> float:
    """Value of comp at z from a column profile: mean of the records at that
    z (restricted to ``ply`` if given); if z is not a record point, linear
    interpolation inside the element record triple containing z."""
    hits = [r[comp] for r in recs if abs(r["z"] - z) < tol and (ply is None or r["ply"] == ply)]
    if hits:
        return float(np.mean(hits))
    # interpolate within element
    by_e: Dict[int, List[dict]] = {}
    for r in recs:
        by_e.setdefault(r["elem"], []).append(r)
    for e, rs in by_e.items():
        zs = [r["z"] for r in rs]
        if min(zs) - tol <= z <= max(zs) + tol and (ply is None or rs[0]["ply"] == ply):
            rs = sorted(rs, key=lambda r: r["z"])
            return float(np.interp(z, [r["z"] for r in rs], [r[comp] for r in rs]))
    raise ValueError(f"z = {z} not in profile")


def ply_fit(mesh: BrickMesh, block: dict, ex: int, ey: int, xi: float, eta: float,
            comp: str, npoly: int = 4) -> Dict[int, tuple]:
    """Through-thickness stress recovery from the Gauss levels of one ply.

    In every element of the column (ex, ey) the two Gauss levels
    zeta = -+1/sqrt(3) are extrapolated in-plane (bilinearly, i.e. the
    trilinear Gauss-point field at zeta = -+1/sqrt(3)) to (xi, eta).  A value
    at z in ply p is then the polynomial through the ``npoly`` Gauss levels of
    ply p nearest to z (degree npoly - 1, fewer points if the ply has fewer:
    with one element per ply this is the plain linear element
    extrapolation).  Local interpolation keeps the recovery convergent
    (O(dz^npoly)) as the mesh is refined; no value crosses a ply interface.
    Returns {ply: (z array, value array, npoly)} for ply_fit_value."""
    ci = SCOMP[comp]
    pts: Dict[int, List[Tuple[float, float]]] = {}
    for e in mesh.element_column(ex, ey):
        e = int(e)
        vals = element_ip_stress(block, e)
        z0, z1 = mesh.elem_z(e)
        for zt in (-_G, _G):
            v = gauss_extrapolate(vals, xi, eta, zt)[ci]
            pts.setdefault(int(mesh.elem_ply[e - 1]), []).append((0.5 * (z0 + z1) + 0.5 * (z1 - z0) * zt, v))
    out = {}
    for p, pv in pts.items():
        pv = sorted(pv)
        out[p] = (np.array([a for a, _ in pv]), np.array([b for _, b in pv]), npoly)
    return out


def _fit_eval(rec: tuple, z: float) -> float:
    zs, vs, npoly = rec
    k = min(npoly, len(zs))
    idx = np.sort(np.argsort(np.abs(zs - z), kind="stable")[:k])
    zz, vv = zs[idx], vs[idx]
    zc = zz.mean()
    scale = max(zz.max() - zz.min(), 1e-300)
    c = np.polyfit((zz - zc) / scale, vv, k - 1)
    return float(np.polyval(c, (z - zc) / scale))


def ply_fit_profile(fit: Dict[int, tuple], mesh: BrickMesh, scale: float, key: str,
                    npts: int = 5) -> List[dict]:
    recs = []
    for p in sorted(fit):
        for z in np.linspace(mesh.z_ply[p], mesh.z_ply[p + 1], npts):
            recs.append({"z": float(z), "ply": p, key: _fit_eval(fit[p], z) / scale})
    return recs


def ply_fit_value(fit: Dict[int, tuple], mesh: BrickMesh, z: float, tol: float = 1e-9) -> float:
    """Recovered value at z; at a ply interface the mean of the adjacent plies."""
    vals = []
    for p, rec in fit.items():
        if mesh.z_ply[p] - tol <= z <= mesh.z_ply[p + 1] + tol:
            vals.append(_fit_eval(rec, z))
    if not vals:
        raise ValueError(z)
    return float(np.mean(vals))


# --------------------------------------------------------------------------
# Problem 1: Pagano plate
# --------------------------------------------------------------------------
def _ply_bounds(angles, h):
    n = len(angles)
    return [-0.5 * h + h * p / n for p in range(n + 1)]


def _workdir(base: Optional[Path], case: str, mesh_name: str) -> Path:
    base = Path(base) if base is not None else REPO / "build" / "fe" / case
    d = base / mesh_name
    d.mkdir(parents=True, exist_ok=True)
    return d


def pagano_plate(stack="0/90/0", S: float = 4.0, n: int = 8, nz_per_ply: int = 2,
                 workdir: Optional[Path] = None, E2: float = 1.0e6, q0: float = 1.0,
                 h: float = 1.0, threads: int = 1, keep: bool = True, full: bool = False) -> dict:
    """Pagano (1970) square plate a = b = S h, quarter model [0, a/2] x [0, b/2],
    n x n elements in the quarter, ``nz_per_ply`` layers per ply.

    ``full=True`` meshes the whole plate [0, a] x [0, b] with 2n x 2n elements
    (the same element size as the quarter model with n): hard simple support
    on all four edges, no symmetry conditions (the domain lpm-dr solves, for
    the speed comparison of tools/verify; 4x the unknowns of the quarter).

    BCs: x = 0 face: u_y = u_z = 0; y = 0 face: u_x = u_z = 0 (Pagano's hard
    simple support, applied at all nodes of the face, i.e. through the whole
    thickness); x = a/2: u_x = 0; y = b/2: u_y = 0 (symmetry).
    Load: q0 sin(pi x/a) sin(pi y/b) downward on z = +h/2 as consistent
    nodal forces (6x6 Gauss per face, 8-node face shape functions).
    """
    angles = parse_stack(stack)
    a = b = S * h
    mat = pagano_material(E2)
    ne = 2 * n if full else n  # elements per side of the meshed domain
    mesh = BrickMesh(a if full else a / 2, b if full else b / 2, ne, ne, _ply_bounds(angles, h), nz_per_ply)
    case = f"pagano_{stack_name(angles).replace('/', '-')}_S{S:g}"
    mname = f"n{n}_z{nz_per_ply}" + ("_full" if full else "")
    wd = _workdir(workdir, case, mname)
    I, J, K = mesh.nid.shape
    deck = Deck(f"Pagano plate [{stack_name(angles)}] S={S:g} {'full' if full else 'quarter'} model, {mname}")
    write_mesh_and_sections(deck, mesh, mat, angles)
    deck.nset("NX0", mesh.nodes_where(i=0))
    deck.nset("NY0", mesh.nodes_where(j=0))
    deck.nset("NXS", mesh.nodes_where(i=I - 1))
    deck.nset("NYS", mesh.nodes_where(j=J - 1))
    ic, jc = (I - 1) // 2 if full else I - 1, (J - 1) // 2 if full else J - 1  # node lattice index of the centre
    deck.nset("NCEN", mesh.nodes_where(i=ic, j=jc))
    ecen = mesh.element_column(n - 1, n - 1)  # its corner (xi = eta = 1) is the centre in both models
    eedge = mesh.element_column(0, n - 1)
    deck.elset("ECEN", ecen)
    deck.elset("EEDGE", eedge)
    if full:  # hard simple support on all four edges
        bc = [boundary_lines("NX0", [2, 3]), boundary_lines("NXS", [2, 3]), boundary_lines("NY0", [1, 3]),
              boundary_lines("NYS", [1, 3])]
    else:
        bc = [boundary_lines("NX0", [2, 3]), boundary_lines("NY0", [1, 3]), boundary_lines("NXS", [1]),
              boundary_lines("NYS", [2])]
    deck.add("*BOUNDARY\n" + "\n".join(bc))
    F = consistent_top_load(mesh, lambda X, Y: q0 * np.sin(math.pi * X / a) * np.sin(math.pi * Y / b))
    wfixed = np.union1d(mesh.nodes_where(i=0), mesh.nodes_where(j=0))
    if full:
        wfixed = np.union1d(wfixed, np.union1d(mesh.nodes_where(i=I - 1), mesh.nodes_where(j=J - 1)))
    deck.add("*STEP\n*STATIC\n*CLOAD\n" + cload_lines(F, skip=wfixed))
    deck.add("*NODE PRINT, NSET=NCEN\nU\n*EL PRINT, ELSET=ECEN, GLOBAL=YES\nS\n*EL PRINT, ELSET=EEDGE, GLOBAL=YES\nS\n*END STEP")
    job = "plate"
    (wd / f"{job}.inp").write_text(deck.text())
    run = run_ccx(wd, job, threads=threads)
    res = parse_dat(wd / f"{job}.dat")
    # deflection column at the centre
    disp = res["disp"]["NCEN"]
    wcol = sorted(((mesh.coords[nid - 1, 2], u[2]) for nid, u in disp.items()))
    zc = np.array([z for z, _ in wcol])
    wc = np.array([w for _, w in wcol])
    wnorm = 100.0 * E2 / (q0 * h * S ** 4)
    w_mid = float(np.interp(0.0, zc, wc))
    cen = (n - 1, n - 1, 1.0, 1.0)
    edge = (0, n - 1, -1.0, 1.0)
    stress_cen = column_profile(mesh, res["stress"]["ECEN"], *cen)
    stress_edge = column_profile(mesh, res["stress"]["EEDGE"], *edge)
    sx_prof = [{"z": r["z"], "ply": r["ply"], "sx_bar": r["sx"] / (q0 * S ** 2),
                "sy_bar": r["sy"] / (q0 * S ** 2), "sz_bar": r["sz"] / q0} for r in stress_cen]
    txz_prof = [{"z": r["z"], "ply": r["ply"], "txz_bar": r["txz"] / (q0 * S)} for r in stress_edge]
    top, bot = 0.5 * h, -0.5 * h
    fit_sx = ply_fit(mesh, res["stress"]["ECEN"], *cen, "sx")
    fit_txz = ply_fit(mesh, res["stress"]["EEDGE"], *edge, "txz")
    out = {
        "problem": "pagano", "stack": stack_name(angles), "S": S, "mesh": mname, "full": full,
        "n_inplane_quarter": n, "nz_per_ply": nz_per_ply, "elements": mesh.nelem,
        "nodes": mesh.nnodes, "dofs": mesh.dofs, "equations": run["equations"],
        "wall_seconds": run["wall_seconds"], "peak_rss_mb": run["peak_rss_mb"], "rss_source": run["rss_source"],
        "cpu_seconds": run["cpu_seconds"], "cpus_spooles": run["cpus_spooles"],
        "solver": run["solver"], "warnings": run["warnings"],
        "load_total": float(sum(F.values())), "load_total_exact": -q0 * a * b / math.pi ** 2 * (4.0 if full else 1.0),
        "w_bar": -w_mid * wnorm,
        "w_bar_top": -float(wc[-1]) * wnorm, "w_bar_bottom": -float(wc[0]) * wnorm,
        "sx_bar_top": profile_value_at(stress_cen, "sx", top) / (q0 * S ** 2),
        "sx_bar_bottom": profile_value_at(stress_cen, "sx", bot) / (q0 * S ** 2),
        "txz_bar_mid": profile_value_at(stress_edge, "txz", 0.0) / (q0 * S),
        "sx_bar_top_fit": ply_fit_value(fit_sx, mesh, top) / (q0 * S ** 2),
        "sx_bar_bottom_fit": ply_fit_value(fit_sx, mesh, bot) / (q0 * S ** 2),
        "txz_bar_mid_fit": ply_fit_value(fit_txz, mesh, 0.0) / (q0 * S),
        "profiles": {
            "sx_bar_center_fit": ply_fit_profile(fit_sx, mesh, q0 * S ** 2, "sx_bar"),
            "txz_bar_edge_fit": ply_fit_profile(fit_txz, mesh, q0 * S, "txz_bar"),
            "w_bar": [{"z": float(z), "w_bar": -float(w) * wnorm} for z, w in zip(zc, wc)],
            "sx_bar_center": sx_prof,
            "txz_bar_edge": txz_prof,
        },
        "workdir": str(wd),
    }
    if not keep:
        shutil.rmtree(wd, ignore_errors=True)
    return out


# --------------------------------------------------------------------------
# Problem 2: cylindrical bending (plane strain)
# --------------------------------------------------------------------------
def cylindrical_bending(stack="0/90/0", S: float = 4.0, nx: int = 16, nz_per_ply: int = 2,
                        workdir: Optional[Path] = None, E2: float = 1.0e6, q0: float = 1.0,
                        h: float = 1.0, width: Optional[float] = None, threads: int = 1,
                        keep: bool = True) -> dict:
    """Pagano (1969) cylindrical bending, plane strain.  Half span
    [0, L/2] (L = S h) with ``nx`` elements, a strip one element wide in y
    (width = element length unless given) with u_y = 0 at every node
    (plane strain; this contains u_y = 0 on both y faces).  x = 0: u_z = 0 at
    every node of the face (simple support, sigma_x free); x = L/2: u_x = 0
    (symmetry).  Load q0 sin(pi x/L) downward on the top face, consistent
    nodal forces."""
    angles = parse_stack(stack)
    L = S * h
    mat = pagano_material(E2)
    wy = width if width is not None else (L / 2) / nx
    mesh = BrickMesh(L / 2, wy, nx, 1, _ply_bounds(angles, h), nz_per_ply)
    case = f"cylindrical_{stack_name(angles).replace('/', '-')}_S{S:g}"
    mname = f"nx{nx}_z{nz_per_ply}"
    wd = _workdir(workdir, case, mname)
    I, J, K = mesh.nid.shape
    deck = Deck(f"Cylindrical bending [{stack_name(angles)}] S={S:g} half model, {mname}")
    write_mesh_and_sections(deck, mesh, mat, angles)
    deck.nset("NX0", mesh.nodes_where(i=0))
    deck.nset("NXS", mesh.nodes_where(i=I - 1))
    deck.nset("NCEN", mesh.nodes_where(i=I - 1, j=0))
    ecen = mesh.element_column(nx - 1, 0)
    eedge = mesh.element_column(0, 0)
    deck.elset("ECEN", ecen)
    deck.elset("EEDGE", eedge)
    deck.add("*BOUNDARY\n" + "\n".join([boundary_lines("NALL", [2]), boundary_lines("NX0", [3]),
                                        boundary_lines("NXS", [1])]))
    F = consistent_top_load(mesh, lambda X, Y: q0 * np.sin(math.pi * X / L) + 0.0 * Y)
    deck.add("*STEP\n*STATIC\n*CLOAD\n" + cload_lines(F, skip=mesh.nodes_where(i=0)))
    deck.add("*NODE PRINT, NSET=NCEN\nU\n*EL PRINT, ELSET=ECEN, GLOBAL=YES\nS\n*EL PRINT, ELSET=EEDGE, GLOBAL=YES\nS\n*END STEP")
    job = "strip"
    (wd / f"{job}.inp").write_text(deck.text())
    run = run_ccx(wd, job, threads=threads)
    res = parse_dat(wd / f"{job}.dat")
    disp = res["disp"]["NCEN"]
    wcol = sorted(((mesh.coords[nid - 1, 2], u[2]) for nid, u in disp.items()))
    zc = np.array([z for z, _ in wcol])
    wc = np.array([w for _, w in wcol])
    wnorm = 100.0 * E2 / (q0 * h * S ** 4)
    w_mid = float(np.interp(0.0, zc, wc))
    # in-plane point: middle of the strip (eta = 0)
    cen = (nx - 1, 0, 1.0, 0.0)
    edge = (0, 0, -1.0, 0.0)
    stress_cen = column_profile(mesh, res["stress"]["ECEN"], *cen)
    stress_edge = column_profile(mesh, res["stress"]["EEDGE"], *edge)
    sx_prof = [{"z": r["z"], "ply": r["ply"], "sx_bar": r["sx"] / (q0 * S ** 2),
                "sy_bar": r["sy"] / (q0 * S ** 2), "sz_bar": r["sz"] / q0} for r in stress_cen]
    txz_prof = [{"z": r["z"], "ply": r["ply"], "txz_bar": r["txz"] / (q0 * S)} for r in stress_edge]
    top, bot = 0.5 * h, -0.5 * h
    fit_sx = ply_fit(mesh, res["stress"]["ECEN"], *cen, "sx")
    fit_txz = ply_fit(mesh, res["stress"]["EEDGE"], *edge, "txz")
    out = {
        "problem": "cylindrical", "stack": stack_name(angles), "S": S, "mesh": mname,
        "nx_half": nx, "nz_per_ply": nz_per_ply, "elements": mesh.nelem,
        "nodes": mesh.nnodes, "dofs": mesh.dofs, "equations": run["equations"],
        "wall_seconds": run["wall_seconds"], "peak_rss_mb": run["peak_rss_mb"], "rss_source": run["rss_source"],
        "cpu_seconds": run["cpu_seconds"], "cpus_spooles": run["cpus_spooles"],
        "solver": run["solver"], "warnings": run["warnings"],
        "load_total": float(sum(F.values())), "load_total_exact": -q0 * L / math.pi * wy,
        "w_bar": -w_mid * wnorm,
        "w_bar_top": -float(wc[-1]) * wnorm, "w_bar_bottom": -float(wc[0]) * wnorm,
        "sx_bar_top": profile_value_at(stress_cen, "sx", top) / (q0 * S ** 2),
        "sx_bar_bottom": profile_value_at(stress_cen, "sx", bot) / (q0 * S ** 2),
        "txz_bar_mid": profile_value_at(stress_edge, "txz", 0.0) / (q0 * S),
        "sx_bar_top_fit": ply_fit_value(fit_sx, mesh, top) / (q0 * S ** 2),
        "sx_bar_bottom_fit": ply_fit_value(fit_sx, mesh, bot) / (q0 * S ** 2),
        "txz_bar_mid_fit": ply_fit_value(fit_txz, mesh, 0.0) / (q0 * S),
        "profiles": {
            "sx_bar_center_fit": ply_fit_profile(fit_sx, mesh, q0 * S ** 2, "sx_bar"),
            "txz_bar_edge_fit": ply_fit_profile(fit_txz, mesh, q0 * S, "txz_bar"),
            "w_bar": [{"z": float(z), "w_bar": -float(w) * wnorm} for z, w in zip(zc, wc)],
            "sx_bar_center": sx_prof,
            "txz_bar_edge": txz_prof,
        },
        "workdir": str(wd),
    }
    if not keep:
        shutil.rmtree(wd, ignore_errors=True)
    return out


def section_mean(mesh: BrickMesh, i: int, disp: dict, comp: int) -> float:
    """Area mean of displacement component ``comp`` over the node-lattice plane x = xs[i] (i even,
    i.e. element faces): the exact integral of the quadratic field, with the 8-node face weights
    int N_a dA = -A/12 at the corners and A/3 at the mid-side nodes."""
    if i % 2:
        raise ValueError("section must lie on element faces")
    tot, area = 0.0, 0.0
    for ey in range(mesh.ny):
        for ez in range(mesh.nz):
            A = (mesh.ys[2 * ey + 2] - mesh.ys[2 * ey]) * (mesh.zs[2 * ez + 2] - mesh.zs[2 * ez])
            for dj in (0, 1, 2):
                for dk in (0, 1, 2):
                    if dj == 1 and dk == 1:
                        continue
                    w = A / 3.0 if (dj == 1 or dk == 1) else -A / 12.0
                    tot += w * disp[int(mesh.nid[i, 2 * ey + dj, 2 * ez + dk])][comp]
            area += A
    return tot / area


# --------------------------------------------------------------------------
# Problem 3: [0/90]s tension coupon
# --------------------------------------------------------------------------
def tension_coupon(nx: int = 40, ny: int = 10, nz_per_ply: int = 1, quarter: bool = False,
                   workdir: Optional[Path] = None, length: float = 10.0, width: float = 2.5,
                   t_ply: float = 0.25, stack="0/90/90/0", u_end: float = 0.02,
                   mat: Material = IM7_8552, threads: int = 1, keep: bool = True) -> dict:
    """[0/90]s IM7/8552 coupon length x width, plies t_ply, z in [-h/2, h/2].
    x = 0: u = v = w = 0; x = length: u_x = u_end, v = w = 0.

    ``nx``, ``ny`` are the element counts of the *full* specimen.  With
    ``quarter=True`` only y in [0, width/2], z in [0, h/2] is meshed (ny/2
    elements, half the plies) with symmetry u_y = 0 on y = width/2 and
    u_z = 0 on z = 0; the reaction is multiplied by 4.  Exact for this
    cross-ply laminate (geometry, BCs and materials are mirror symmetric).
    Outputs the total reaction F_x on the right face, F/u, and the mean
    sigma_x of every ply over the mid-section x = length/2 (area average of
    the extrapolated integration-point field on the faces of the elements on
    both sides of the section, 2x2 Gauss on each face)."""
    angles = parse_stack(stack)
    nply = len(angles)
    h = nply * t_ply
    if nx % 2:
        raise ValueError("nx must be even (mid-section on element faces)")
    if quarter:
        if ny % 2 or nply % 2:
            raise ValueError("quarter model needs even ny and an even ply count")
        angles_m = angles[nply // 2:]
        zb = [t_ply * p for p in range(nply // 2 + 1)]
        mesh = BrickMesh(length, width / 2, nx, ny // 2, zb, nz_per_ply)
        mult = 4.0
        ply_offset = nply // 2
    else:
        angles_m = angles
        zb = [-0.5 * h + t_ply * p for p in range(nply + 1)]
        mesh = BrickMesh(length, width, nx, ny, zb, nz_per_ply)
        mult = 1.0
        ply_offset = 0
    case = "tension_" + stack_name(angles).replace("/", "-")
    mname = f"nx{nx}_ny{ny}_z{nz_per_ply}" + ("_q" if quarter else "")
    wd = _workdir(workdir, case, mname)
    I, J, K = mesh.nid.shape
    deck = Deck(f"Tension coupon [{stack_name(angles)}] {'quarter' if quarter else 'full'} model, {mname}")
    write_mesh_and_sections(deck, mesh, mat, angles_m)
    deck.nset("NLEFT", mesh.nodes_where(i=0))
    deck.nset("NRIGHT", mesh.nodes_where(i=I - 1))
    bcs = [boundary_lines("NLEFT", [1, 2, 3]), boundary_lines("NRIGHT", [2, 3]),
           boundary_lines("NRIGHT", [1], u_end)]
    if quarter:
        deck.nset("NYSYM", mesh.nodes_where(j=J - 1))
        deck.nset("NZSYM", mesh.nodes_where(k=0))
        bcs += [boundary_lines("NYSYM", [2]), boundary_lines("NZSYM", [3])]
    exm = nx // 2
    emid = np.concatenate([mesh.eid[exm - 1, :, :].ravel(), mesh.eid[exm, :, :].ravel()])
    deck.elset("EMID", emid)
    deck.add("*BOUNDARY\n" + "\n".join(bcs))
    # gauge sections at x = length/4 and 3 length/4 (element faces when nx % 4 == 0): their mean u_x
    # gives the gauge strain away from the clamps, as the monitor layers of lpm-dr's coupon
    gauge_i = [nx // 2, 3 * nx // 2] if nx % 4 == 0 else []
    gauge_print = ""
    for g_, gi in enumerate(gauge_i):
        deck.nset(f"NG{g_ + 1}", mesh.nodes_where(i=gi))
        gauge_print += f"*NODE PRINT, NSET=NG{g_ + 1}\nU\n"
    deck.add("*STEP\n*STATIC\n*NODE PRINT, NSET=NRIGHT, TOTALS=ONLY\nRF\n"
             "*NODE PRINT, NSET=NLEFT, TOTALS=ONLY\nRF\n" + gauge_print +
             "*EL PRINT, ELSET=EMID, GLOBAL=YES\nS\n*END STEP")
    job = "coupon"
    (wd / f"{job}.inp").write_text(deck.text())
    run = run_ccx(wd, job, threads=threads)
    res = parse_dat(wd / f"{job}.dat")
    F_right = mult * res["force_total"]["NRIGHT"][0]
    F_left = mult * res["force_total"]["NLEFT"][0]
    block = res["stress"]["EMID"]
    g = np.array([-_G, _G])
    ply_sum = np.zeros(len(angles))
    ply_area = np.zeros(len(angles))
    for ex, xi in ((exm - 1, 1.0), (exm, -1.0)):
        for ey in range(mesh.ny):
            dy = mesh.ys[2 * ey + 2] - mesh.ys[2 * ey]
            for ez in range(mesh.nz):
                e = int(mesh.eid[ex, ey, ez])
                z0, z1 = mesh.elem_z(e)
                vals = element_ip_stress(block, e)
                s = np.mean([gauss_extrapolate(vals, xi, a_, b_)[0] for a_ in g for b_ in g])
                A = dy * (z1 - z0)
                p = int(mesh.elem_ply[e - 1]) + ply_offset
                ply_sum[p] += s * A
                ply_area[p] += A
    if quarter:  # mirror plies
        for p in range(nply // 2):
            ply_sum[p] = ply_sum[nply - 1 - p]
            ply_area[p] = ply_area[nply - 1 - p]
    ply_mean = ply_sum / ply_area
    gauge = {}
    if gauge_i:
        ux = [section_mean(mesh, gi, res["disp"][f"NG{g_ + 1}"], 0) for g_, gi in enumerate(gauge_i)]
        x1, x2 = mesh.xs[gauge_i[0]], mesh.xs[gauge_i[1]]
        eps = (ux[1] - ux[0]) / (x2 - x1)
        gauge = {"gauge_x": [float(x1), float(x2)], "gauge_ux": [float(v) for v in ux], "gauge_strain": float(eps),
                 "E_gauge": float(F_right / (width * h) / eps)}
    mean0 = float(np.mean([ply_mean[p] for p in range(nply) if angles[p] % 180 == 0]))
    mean90 = float(np.mean([ply_mean[p] for p in range(nply) if angles[p] % 180 == 90]))
    out = {
        "problem": "tension", "stack": stack_name(angles), "mesh": mname, "quarter": quarter,
        "nx": nx, "ny": ny, "nz_per_ply": nz_per_ply, "elements": mesh.nelem,
        "nodes": mesh.nnodes, "dofs": mesh.dofs, "equations": run["equations"],
        "wall_seconds": run["wall_seconds"], "peak_rss_mb": run["peak_rss_mb"], "rss_source": run["rss_source"],
        "cpu_seconds": run["cpu_seconds"], "cpus_spooles": run["cpus_spooles"],
        "solver": run["solver"], "warnings": run["warnings"],
        "u_end": u_end, "reaction_right": F_right, "reaction_left": F_left,
        "stiffness": F_right / u_end,
        "sx_mean_0": mean0, "sx_mean_90": mean90,
        "sx_mean_per_ply": [float(v) for v in ply_mean], **gauge,
        "workdir": str(wd),
    }
    if not keep:
        shutil.rmtree(wd, ignore_errors=True)
    return out


# --------------------------------------------------------------------------
# Mesh families
# --------------------------------------------------------------------------
def default_levels(problem: str, stack=None, S: float = 4.0, quarter: bool = True) -> List[dict]:
    """The standard mesh family of a problem (each level < ~1 min, < 1.5 GB here).

    * pagano: (n per quarter side, layers per ply); S <= 5: 4x1, 8x2, 12x3,
      16x4; S > 5: 8x1, 12x2, 16x3, 24x4 (24x3 for 4 or more plies).
    * cylindrical: nx = S, 2S, 4S, 6S, 8S elements on the half span with
      1, 2, 4, 6, 8 layers per ply.
    * tension (full-specimen counts nx x ny, layers per ply): 20x6x1,
      40x10x2, 80x20x3, 100x24x4 (quarter model).
    """
    if problem == "pagano":
        nply = len(parse_stack(stack or "0/90/0"))
        if S <= 5:
            lv = [(4, 1), (8, 2), (12, 3), (16, 4)]
        else:
            lv = [(8, 1), (12, 2), (16, 3), (24, 4 if nply <= 3 else 3)]
        return [dict(n=n, nz_per_ply=z) for n, z in lv]
    if problem == "cylindrical":
        b = max(2, int(round(S)))
        return [dict(nx=k * b, nz_per_ply=z) for k, z in ((1, 1), (2, 2), (4, 4), (6, 6), (8, 8))]
    if problem == "tension":
        return [dict(nx=nx, ny=ny, nz_per_ply=z, quarter=quarter)
                for nx, ny, z in ((20, 6, 1), (40, 10, 2), (80, 20, 3), (100, 24, 4))]
    raise ValueError(problem)


SUMMARY_KEYS = ("w_bar", "sx_bar_top_fit", "sx_bar_bottom_fit", "txz_bar_mid_fit",
                "stiffness", "sx_mean_0", "sx_mean_90")


def run_family(problem: str, stack: Optional[str] = None, S: float = 4.0,
               levels: Optional[List[dict]] = None, workdir: Optional[Path] = None,
               threads: int = 1, keep: bool = True, log=print) -> List[dict]:
    """Run a mesh family, one ccx run at a time; returns the list of result dicts."""
    if levels is None:
        levels = default_levels(problem, stack, S)
    out = []
    for lev in levels:
        if problem == "pagano":
            r = pagano_plate(stack or "0/90/0", S, workdir=workdir, threads=threads, keep=keep, **lev)
        elif problem == "cylindrical":
            r = cylindrical_bending(stack or "0/90/0", S, workdir=workdir, threads=threads, keep=keep, **lev)
        elif problem == "tension":
            r = tension_coupon(stack=stack or "0/90/90/0", workdir=workdir, threads=threads, keep=keep, **lev)
        else:
            raise ValueError(problem)
        if log:
            keys = [k for k in SUMMARY_KEYS if k in r]
            log(f"  {r['mesh']:>20s}  dofs={r['dofs']:8d}  wall={r['wall_seconds']:7.2f}s  "
                f"rss={r['peak_rss_mb']:8.1f}MB  " + "  ".join(f"{k}={r[k]:.6g}" for k in keys))
        out.append(r)
    return out


# --------------------------------------------------------------------------
# Analytical references (tools/lpm_ref, optional)
# --------------------------------------------------------------------------
def _lpm_ref():
    import sys
    p = str(REPO / "tools")
    if p not in sys.path:
        sys.path.insert(0, p)
    try:
        import lpm_ref  # noqa: F401
        from lpm_ref import pagano, clt
        return pagano, clt
    except Exception:  # pragma: no cover - reference package missing / broken
        return None


def exact_reference(problem: str, stack=None, S: float = 4.0) -> Optional[dict]:
    """Exact / analytical values for the same quantities as the FE output,
    in the FE's sign convention, from tools/lpm_ref (None if unavailable):

    * pagano / cylindrical: Pagano's 3D elasticity solution (w_bar at the
      mid-plane, top and bottom; sx_bar at +-h/2; txz_bar at z = 0;
      profiles of sx_bar and txz_bar, 11 points per ply);
    * tension: CLT of the free laminate (N_y = 0), i.e. no end clamping or
      free-edge effect: stiffness E_x h width / length, ply sigma_x."""
    ref = _lpm_ref()
    if ref is None:
        return None
    pagano, clt = ref
    if problem in ("pagano", "cylindrical"):
        angles = parse_stack(stack or "0/90/0")
        nply = len(angles)
        mat = pagano.pagano_material(1.0)
        t = [1.0 / nply] * nply
        if problem == "pagano":
            sol = pagano.rectangular_plate(mat, angles, t, S, S)
            def w_at(z):
                return -100.0 * sol.field(S / 2, S / 2, z)["w"][0] / S ** 4
            nb = lambda z, ply=None: sol.normalized_stresses(z, ply=ply, convention="ours")
            prof_c = sol.profile(S / 2, S / 2)
            prof_e = sol.profile(0.0, S / 2)
        else:
            sol = pagano.cylindrical_bending(mat, angles, t, float(S))
            def w_at(z):
                return -100.0 * sol.field(S / 2, z)["w"][0] / S ** 4
            nb = lambda z, ply=None: sol.normalized_stresses(z, ply=ply, convention="ours")
            prof_c = sol.profile(S / 2)
            prof_e = sol.profile(0.0)
        return {
            "w_bar": float(sol.normalized_center_deflection(1.0)),
            "w_bar_top": float(w_at(0.5)), "w_bar_bottom": float(w_at(-0.5)),
            "sx_bar_top": float(nb([0.5], nply - 1)["sx_bar"][0]),
            "sx_bar_bottom": float(nb([-0.5], 0)["sx_bar"][0]),
            "txz_bar_mid": float(nb([0.0])["txz_bar"][0]),
            "profiles": {
                "sx_bar_center": [{"z": float(z), "ply": int(p), "sx_bar": float(v) / S ** 2}
                                  for z, p, v in zip(prof_c["z"], prof_c["ply"], prof_c["sx"])],
                "txz_bar_edge": [{"z": float(z), "ply": int(p), "txz_bar": float(v) / S}
                                 for z, p, v in zip(prof_e["z"], prof_e["ply"], prof_e["txz"])],
            },
            "source": "tools/lpm_ref/pagano.py (Pagano 1969/1970 exact 3D elasticity)",
        }
    if problem == "tension":
        angles = parse_stack(stack or "0/90/90/0")
        m = IM7_8552
        mat = clt.OrthotropicMaterial(E1=m.E1, E2=m.E2, G12=m.G12, nu12=m.nu12, E3=m.E3,
                                      G13=m.G13, G23=m.G23, nu13=m.nu13, nu23=m.nu23)
        t = [0.25] * len(angles)
        eps = 0.02 / 10.0
        r = clt.uniaxial_laminate_response(mat, angles, t, eps)
        sg = np.asarray(r["stress_global"])[:, 0]
        return {
            "stiffness": float(r["Nx"] * 2.5 / 0.02),
            "sx_mean_0": float(np.mean([sg[p] for p, a in enumerate(angles) if a % 180 == 0])),
            "sx_mean_90": float(np.mean([sg[p] for p, a in enumerate(angles) if a % 180 == 90])),
            "source": "tools/lpm_ref/clt.py (CLT, free laminate, no clamp / free-edge effects)",
        }
    raise ValueError(problem)
