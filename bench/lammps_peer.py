#!/usr/bin/python3
"""LAMMPS peer for bench_lpm (issue "Performance", part 2).

For the isotropic Cauchy material (nu = 0.25, every nonlocal T = 0) lpm-dr is a plain harmonic
spring network with bond energy (k/4)·ΔL² (docs/theory.md §3), i.e. LAMMPS `bond_style harmonic`
with K = k/4 in LAMMPS's E = K (r − r0)² convention. This script

  * regenerates the identical simple-cubic lattice as a LAMMPS data file (atom_style bond):
    same particle order as lpm::lattice::fill_specimen (the shortest axis varies fastest), every
    nearest (type 1, r0 = 2R) and second-nearest (type 2, r0 = 2√2 R) pair bonded, K = k/4 of
    each shell's spring constant; the order is checked against the site indices bench_lpm wrote;
  * checks k three ways: docs/theory.md §3 (k1 = k7 = 4RG), the value bench_lpm read from the library,
    and `lpm-dr --validate` on the same scene;
  * applies the same boundary conditions: x- face layer fixed, x+ face layer displaced along x
    (y, z held), both excluded from the minimisation with `fix setforce 0 0 0`;
  * (a) times force evaluations (`run N` without an integrator, the "Bond" line of LAMMPS's
    timing breakdown; newton on; 1 process, and 2 MPI ranks when mpirun works — this Debian
    LAMMPS has no OPENMP package, so there is no OpenMP-threaded bond style);
  * (b) minimises with `min_style cg` and `min_style fire` to the same absolute residual as
    lpm-dr (ftol = tolerance × lpm-dr's reference force norm; etol = 0), reporting iterations,
    force evaluations, loop time and the final force norm LAMMPS reached;
  * (c) compares the equilibrium displacement fields particle by particle:
    max_i |u_lammps,i − u_lpm,i| / max_i |u_lpm,i| (Euclidean norms per particle).

Writes a JSON file (--json) and prints a table. Timings are measurements, never pass/fail.
"""
import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

# The 9 bond directions with a positive first non-zero component (half of lpm's 18) and shell.
HALF_DIRECTIONS = [
    ((1, 0, 0), 0), ((0, 1, 0), 0), ((0, 0, 1), 0),
    ((1, 1, 0), 1), ((1, -1, 0), 1), ((1, 0, 1), 1), ((1, 0, -1), 1), ((0, 1, 1), 1), ((0, 1, -1), 1),
]
ALL_DIRECTIONS = [d for d, _ in HALF_DIRECTIONS] + [tuple(-c for c in d) for d, _ in HALF_DIRECTIONS]
SHELL_OF = {d: s for d, s in HALF_DIRECTIONS} | {tuple(-c for c in d): s for d, s in HALF_DIRECTIONS}

FIELD_DTYPE = np.dtype([("site", "<i4", (3,)), ("u", "<f8", (3,))])  # bench_lpm write_field, 36 B


def log(msg):
    print(msg, flush=True)


# ------------------------------------------------------------------------------------------------
# Lattice, identical to lpm::lattice::fill_specimen (no cut-outs).

def lpm_sites(nx, ny, nz):
    n = [nx, ny, nz]
    order = sorted(range(3), key=lambda a: -n[a])  # stable: ties keep x, y, z order (std::stable_sort)
    idx = np.indices((n[order[0]], n[order[1]], n[order[2]])).reshape(3, -1)  # last index fastest
    sites = np.empty((idx.shape[1], 3), dtype=np.int32)
    for k in range(3):
        sites[:, order[k]] = idx[k]
    return sites


def lattice_bonds(sites, nx, ny, nz):
    """(atom_a, atom_b, type) arrays, 0-based atom indices, every pair once."""
    index = np.full((nx, ny, nz), -1, dtype=np.int64)
    index[sites[:, 0], sites[:, 1], sites[:, 2]] = np.arange(len(sites))
    a_list, b_list, t_list = [], [], []
    for (dx, dy, dz), shell in HALF_DIRECTIONS:
        j = sites + np.array([dx, dy, dz], dtype=np.int32)
        ok = (j[:, 0] >= 0) & (j[:, 0] < nx) & (j[:, 1] >= 0) & (j[:, 1] < ny) & (j[:, 2] >= 0) & (j[:, 2] < nz)
        a = np.nonzero(ok)[0]
        b = index[j[ok, 0], j[ok, 1], j[ok, 2]]
        a_list.append(a)
        b_list.append(b)
        t_list.append(np.full(len(a), shell + 1, dtype=np.int64))
    return np.concatenate(a_list), np.concatenate(b_list), np.concatenate(t_list)


def lambda_max(K1, K2):
    """Largest eigenvalue of the harmonic lattice's dynamical matrix (unit mass), by a q scan.

    LAMMPS harmonic: F = 2K ΔL, so the spring stiffness is s = 2K."""
    qs = np.linspace(0.0, math.pi, 13)
    best = 0.0
    dirs = [np.array(d, float) for d in ALL_DIRECTIONS]
    stiff = [2.0 * (K1 if SHELL_OF[d] == 0 else K2) for d in ALL_DIRECTIONS]
    for qx in qs:
        for qy in qs:
            for qz in qs:
                q = np.array([qx, qy, qz])
                D = np.zeros((3, 3))
                for r, s in zip(dirs, stiff):
                    n = r / np.linalg.norm(r)
                    D += s * (1.0 - math.cos(q @ r)) * np.outer(n, n)
                best = max(best, np.linalg.eigvalsh(D)[-1])
    return best


def write_data(path, sites, bonds, radius, K, r0, nx):
    h = 2.0 * radius
    pos = (sites.astype(np.float64) + 0.5) * h
    n = len(sites)
    a, b, t = bonds
    atype = np.ones(n, dtype=np.int64)
    atype[sites[:, 0] == 0] = 2          # left face layer (x-, 1 layer): fixed
    atype[sites[:, 0] == nx - 1] = 3     # right face layer (x+, 1 layer): pulled along x
    lo, hi = pos.min(axis=0) - h, pos.max(axis=0) + h
    with open(path, "w") as f:
        f.write("lpm-dr bench lattice (bench/lammps_peer.py); atom id = lpm-dr particle index + 1\n\n")
        f.write(f"{n} atoms\n{len(a)} bonds\n3 atom types\n2 bond types\n\n")
        for k, ax in enumerate("xyz"):
            f.write(f"{lo[k]:.17g} {hi[k]:.17g} {ax}lo {ax}hi\n")
        f.write("\nMasses\n\n1 1.0\n2 1.0\n3 1.0\n\n")
        f.write(f"Bond Coeffs # harmonic\n\n1 {K[0]:.17g} {r0[0]:.17g}\n2 {K[1]:.17g} {r0[1]:.17g}\n\n")
        f.write("Atoms # bond\n\n")
        # Python floats print the shortest round-trip representation: exact coordinates.
        f.write("".join(f"{i + 1} 1 {t_} {x!r} {y!r} {z!r}\n"
                        for i, (t_, (x, y, z)) in enumerate(zip(atype.tolist(), pos.tolist()))))
        f.write("\nBonds\n\n")
        chunk = 2_000_000
        for s in range(0, len(a), chunk):
            e = min(len(a), s + chunk)
            block = np.column_stack([np.arange(s + 1, e + 1), t[s:e], a[s:e] + 1, b[s:e] + 1])
            np.savetxt(f, block, fmt="%d")
    return pos, atype


# ------------------------------------------------------------------------------------------------
# Running LAMMPS.

HEADER = """units lj
atom_style bond
atom_modify map array
boundary s s s
newton on
comm_modify cutoff 2.5
special_bonds lj/coul 0.0 1.0 1.0
bond_style harmonic
read_data {data}
group left type 2
group right type 3
"""


def cpu_snapshot():
    with open("/proc/stat") as f:
        v = [float(x) for x in f.readline().split()[1:9]]
    busy = (v[0] + v[1] + v[2] + v[5] + v[6] + v[7]) / os.sysconf("SC_CLK_TCK")
    t = os.times()
    return busy, t.user + t.system + t.children_user + t.children_system, time.perf_counter()


def foreign_load(a, b):
    """Cores used by other processes between two snapshots (this process and its children excluded)."""
    wall = b[2] - a[2]
    return max(0.0, ((b[0] - a[0]) - (b[1] - a[1])) / wall) if wall > 0 else 0.0


def wait_until_quiet(max_seconds, threshold=0.25):
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < max_seconds:
        a = cpu_snapshot()
        time.sleep(0.5)
        if foreign_load(a, cpu_snapshot()) < threshold:
            break
    return time.perf_counter() - t0


def lammps_cmd(lmp, nproc):
    if nproc <= 1:
        return [lmp]
    return ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nproc), lmp]


def run_lammps(lmp, nproc, script, workdir, tag):
    inp = os.path.join(workdir, f"in.{tag}")
    logf = os.path.join(workdir, f"log.{tag}")
    with open(inp, "w") as f:
        f.write(script)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    c0 = cpu_snapshot()
    t0 = time.perf_counter()
    p = subprocess.run(lammps_cmd(lmp, nproc) + ["-in", inp, "-log", logf, "-screen", "none", "-nocite"],
                       cwd=workdir, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    run_lammps.last_foreign_load = foreign_load(c0, cpu_snapshot())
    text = open(logf).read() if os.path.exists(logf) else ""
    if p.returncode != 0 or "ERROR" in text:
        err = [l for l in (text + p.stdout + p.stderr).splitlines() if "ERROR" in l]
        raise RuntimeError(f"LAMMPS failed ({tag}): {err[:3] or p.stderr[-500:]}")
    return text, wall


def parse_timing_blocks(text):
    """[(loop_seconds, steps, {section: avg_seconds})] for each run/minimize in a log."""
    blocks = []
    for m in re.finditer(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps", text):
        rest = text[m.end():]
        sections = {}
        tb = rest.find("Section |")
        end = rest.find("Loop time of")
        if tb >= 0 and (end < 0 or tb < end):
            for line in rest[tb:].splitlines()[2:12]:
                parts = [x.strip() for x in line.split("|")]
                if len(parts) >= 3 and parts[0] and parts[0][0].isalpha():
                    try:
                        sections[parts[0]] = float(parts[2])
                    except ValueError:
                        pass
                if line.startswith("Nlocal"):
                    break
        cpu = re.search(r"([0-9.]+)% CPU use with", rest[:end] if end >= 0 else rest)
        sections["cpu_fraction"] = float(cpu.group(1)) / 100.0 if cpu else float("nan")
        blocks.append((float(m.group(1)), int(m.group(3)), sections))
    return blocks


def force_timing(lmp, nproc, data, workdir, nbonds, steps, repeats, wait_quiet):
    waited = wait_until_quiet(wait_quiet) if nproc > 1 and wait_quiet > 0 else 0.0
    script = HEADER.format(data=data) + "thermo 0\nrun 0\n" + "".join(f"run {steps}\n" for _ in range(repeats))
    text, _ = run_lammps(lmp, nproc, script, workdir, f"force_np{nproc}")
    blocks = [b for b in parse_timing_blocks(text) if b[1] == steps]
    bond = [b[2].get("Bond", float("nan")) / steps for b in blocks]
    loop = [b[0] / steps for b in blocks]
    # CPU time of the rank: wall × the "% CPU use" LAMMPS reports for the loop (removes the time
    # the process was descheduled on a busy machine; meaningful for 1 rank).
    bond_cpu = [b[2].get("Bond", float("nan")) * b[2]["cpu_fraction"] / steps for b in blocks]
    med_bond, med_loop = float(np.median(bond)), float(np.median(loop))
    return {"nproc": nproc, "steps": steps, "repeats": len(blocks),
            "bond_seconds_per_eval": med_bond, "loop_seconds_per_eval": med_loop,
            "ns_per_bond": 1e9 * med_bond / nbonds, "ns_per_bond_loop": 1e9 * med_loop / nbonds,
            "bond_seconds_all": bond, "loop_seconds_all": loop,
            "ns_per_bond_cpu": 1e9 * float(np.median(bond_cpu)) / nbonds,
            "foreign_load_cores": run_lammps.last_foreign_load, "waited_for_quiet_seconds": waited}


def minimize(lmp, data, workdir, style, ftol, pull, dt, tag, dump, maxiter=100000000):
    mod = "min_modify line quadratic\n" if style == "cg" else f"timestep {dt:.17g}\n"
    script = HEADER.format(data=data) + f"""displace_atoms right move {pull:.17g} 0.0 0.0 units box
fix hold_left left setforce 0.0 0.0 0.0
fix hold_right right setforce 0.0 0.0 0.0
variable rx equal f_hold_right[1]
thermo_style custom step pe fnorm
thermo 0
min_style {style}
{mod}minimize 0.0 {ftol:.17g} {maxiter} {10 * maxiter}
print "REACTION_X ${{rx}}"
print "FINAL_PE $(pe:%.17g)"
write_dump all custom {dump} id x y z modify sort id format float %.17g
"""
    text, wall = run_lammps(lmp, 1, script, workdir, tag)
    r = {"style": style, "ftol": ftol, "timestep": dt if style != "cg" else None}
    m = re.search(r"Stopping criterion = (.*)", text)
    r["stopping_criterion"] = m.group(1).strip() if m else "?"
    m = re.search(r"Iterations, force evaluations = (\d+) (\d+)", text)
    r["iterations"], r["force_evaluations"] = (int(m.group(1)), int(m.group(2))) if m else (0, 0)
    m = re.search(r"Force two-norm initial, final = ([0-9.eE+-]+) ([0-9.eE+-]+)", text)
    r["fnorm_initial"], r["fnorm_final"] = (float(m.group(1)), float(m.group(2))) if m else (0.0, 0.0)
    blocks = parse_timing_blocks(text)
    r["seconds"] = blocks[-1][0] if blocks else float("nan")
    r["bond_seconds"] = blocks[-1][2].get("Bond", float("nan")) if blocks else float("nan")
    r["cpu_seconds"] = r["seconds"] * blocks[-1][2]["cpu_fraction"] if blocks else float("nan")
    m = re.search(r"REACTION_X ([0-9.eE+-]+)", text)
    r["reaction_x"] = -float(m.group(1)) if m else float("nan")  # force the support exerts, like lpm-dr
    m = re.search(r"FINAL_PE ([0-9.eE+-]+)", text)
    r["pe"] = float(m.group(1)) if m else float("nan")
    r["converged"] = r["fnorm_final"] <= ftol * (1 + 1e-12)
    r["process_wall_seconds"] = wall
    r["foreign_load_cores"] = run_lammps.last_foreign_load
    return r


def read_dump_positions(path, n):
    with open(path) as f:
        for line in f:
            if line.startswith("ITEM: ATOMS"):
                break
        arr = np.loadtxt(f, dtype=np.float64)
    order = np.argsort(arr[:, 0])
    arr = arr[order]
    assert arr.shape[0] == n and np.all(arr[:, 0].astype(np.int64) == np.arange(1, n + 1))
    return arr[:, 1:4]


def field_difference(u_a, u_b):
    """max_i |u_a,i − u_b,i| / max_i |u_b,i| with per-particle Euclidean norms."""
    return float(np.max(np.linalg.norm(u_a - u_b, axis=1)) / np.max(np.linalg.norm(u_b, axis=1)))


# ------------------------------------------------------------------------------------------------

def validate_k(lpm_dr, scene_text, workdir):
    """k1 and k7 printed by `lpm-dr --validate` for the scene bench_lpm built."""
    if not lpm_dr or not os.path.exists(lpm_dr):
        return None
    cfg = os.path.join(workdir, "scene_validate.json")
    with open(cfg, "w") as f:
        f.write(scene_text)
    p = subprocess.run([lpm_dr, "--config", cfg, "--validate", "--output", os.path.join(workdir, "validate_out")],
                       capture_output=True, text=True)
    m1 = re.search(r"\bk1 = ([0-9.eE+-]+)", p.stdout)
    m7 = re.search(r"\bk7 = ([0-9.eE+-]+)", p.stdout)
    if p.returncode != 0 or not m1 or not m7:
        raise RuntimeError(f"lpm-dr --validate failed: {p.stdout[-400:]} {p.stderr[-400:]}")
    return float(m1.group(1)), float(m7.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lpm-json", required=True, help="bench_lpm --json output")
    ap.add_argument("--json", required=True, help="write LAMMPS results here")
    ap.add_argument("--workdir", default=None, help="scratch directory (data files, logs, dumps)")
    ap.add_argument("--lmp", default=shutil.which("lmp") or "lmp")
    ap.add_argument("--lpm-dr", default=None, help="lpm-dr binary for the --validate cross-check of k")
    ap.add_argument("--max-force-particles", type=float, default=1.1e5,
                    help="largest Cauchy scene for the force timing")
    ap.add_argument("--force-seconds", type=float, default=1.0, help="target seconds per timed `run N`")
    ap.add_argument("--repeats", type=int, default=3, help="timed `run N` blocks (median reported)")
    ap.add_argument("--np2", action="store_true", help="also time force evaluations on 2 MPI ranks")
    ap.add_argument("--bench", default=None,
                    help="bench_lpm binary: re-time lpm-dr's kernel right after each LAMMPS timing (paired rounds)")
    ap.add_argument("--paired-rounds", type=int, default=3,
                    help="alternating LAMMPS / lpm-dr force timings per scene; the median of the paired ratios is "
                         "robust against the background load changing between measurements")
    ap.add_argument("--paired-max-particles", type=float, default=3.1e5, help="largest scene with paired rounds")
    ap.add_argument("--max-iteration-factor", type=int, default=5,
                    help="LAMMPS minimize maxiter = this × lpm-dr's force evaluations (at least 1000)")
    ap.add_argument("--styles", default="cg,fire")
    ap.add_argument("--wait-quiet", type=float, default=0.0,
                    help="before the 2-rank timing wait up to this many seconds for other processes to go quiet")
    ap.add_argument("--fire-fractions", default="0.3,0.5,0.7,0.9",
                    help="FIRE: candidate maximum steps (tmax·dt) as fractions of the critical step 2/ω_max; "
                         "the one needing the fewest force evaluations on the smallest scene is used")
    ap.add_argument("--keep", action="store_true", help="keep data files and dumps")
    args = ap.parse_args()

    lpm = json.load(open(args.lpm_json))
    workdir = os.path.abspath(args.workdir or tempfile.mkdtemp(prefix="lammps_peer_"))
    os.makedirs(workdir, exist_ok=True)
    styles = [s for s in args.styles.split(",") if s]
    out = {"tool": "lammps_peer", "lmp": args.lmp, "scenes": [], "notes": []}
    ver = subprocess.run([args.lmp, "-h"], capture_output=True, text=True).stdout
    m = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.*)", ver)
    out["lammps_version"] = m.group(1).strip() if m else "?"
    m = re.search(r"Installed packages:\s*\n\s*\n(.*?)\n\s*\n", ver, re.S)
    out["lammps_packages"] = " ".join(m.group(1).split()) if m else "?"
    out["openmp_package"] = "OPENMP" in out["lammps_packages"].split()
    if not out["openmp_package"]:
        out["notes"].append("this LAMMPS build has no OPENMP package: the 2-core peer uses 2 MPI ranks instead")
    np2 = args.np2 and shutil.which("mpirun") is not None

    fire_dt_fraction = None
    cauchy = [s for s in lpm["scenes"] if s["material"] == "cauchy"]
    for sc in cauchy:
        nx, ny, nz = sc["grid"]
        n = sc["particles"]
        has_relax = any(r["tag"] in ("tol", "tight") for r in sc.get("relax", []))
        if n > args.max_force_particles and not has_relax:
            continue
        R = sc["radius"]
        log(f"[lammps] {sc['name']}: {n} particles")
        entry = {"name": sc["name"], "particles": n, "grid": sc["grid"]}

        # Spring constants: docs/theory.md §3, the library (via bench_lpm), lpm-dr --validate.
        E, nu = 1000.0, 0.25  # bench_lpm's Cauchy material
        k_theory = 4.0 * R * E / (2.0 * (1.0 + nu))
        k_lib = (sc["ply_springs"][0]["k"][0], sc["ply_springs"][0]["k"][3])
        k_val = validate_k(args.lpm_dr, sc["scene"], workdir)
        entry["k_theory"] = k_theory
        entry["k_library"] = list(k_lib)
        entry["k_validate"] = list(k_val) if k_val else None
        for k in list(k_lib) + (list(k_val) if k_val else []):
            if abs(k - k_theory) > 1e-9 * k_theory:
                raise SystemExit(f"spring constant mismatch: {k} vs THEORY {k_theory}")
        K = (k_lib[0] / 4.0, k_lib[1] / 4.0)
        r0 = tuple(sc["rest_length"])
        entry["bond_K"] = list(K)
        entry["bond_r0"] = list(r0)

        sites = lpm_sites(nx, ny, nz)
        assert len(sites) == n, (len(sites), n)
        bonds = lattice_bonds(sites, nx, ny, nz)
        nbonds = len(bonds[0])
        entry["bonds"] = nbonds
        if nbonds != sc["bonds"]:
            raise SystemExit(f"{sc['name']}: {nbonds} LAMMPS bonds but lpm-dr has {sc['bonds']}")
        data = os.path.join(workdir, f"{sc['name']}.data")
        t0 = time.perf_counter()
        pos0, _ = write_data(data, sites, bonds, R, K, r0, nx)
        entry["data_write_seconds"] = time.perf_counter() - t0

        # (a) force evaluation
        lpm_force = {f["threads"]: f for f in sc["force"]}
        if n <= args.max_force_particles:
            est = max(lpm_force.get(1, {"seconds_median": 1e-3})["seconds_median"], 1e-5)
            steps = int(min(5000, max(5, args.force_seconds / est)))
            ft = [force_timing(args.lmp, 1, data, workdir, nbonds, steps, args.repeats, 0.0)]
            if np2:
                try:
                    ft.append(force_timing(args.lmp, 2, data, workdir, nbonds, steps, args.repeats,
                                           args.wait_quiet))
                except RuntimeError as e:
                    out["notes"].append(f"2-rank run failed: {e}")
            entry["force"] = ft
            if args.bench and args.paired_rounds > 0 and n <= args.paired_max_particles:
                target = str(sc["target_particles"])
                pairs = []
                for _ in range(args.paired_rounds):
                    lt = force_timing(args.lmp, 1, data, workdir, nbonds, steps, 1, 0.0)
                    tmp = os.path.join(workdir, "paired.json")
                    subprocess.run([args.bench, "--sizes", target, "--relax-sizes", "0", "--field-sizes", "0",
                                    "--materials", "cauchy", "--threads", "1", "--stream-mib", "1", "--stream-reps", "1",
                                    "--seconds", str(args.force_seconds), "--json", tmp],
                                   check=True, capture_output=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
                    lt_lpm = json.load(open(tmp))["scenes"][0]["force"][0]
                    pairs.append({"lammps_ns_per_bond": lt["ns_per_bond"], "lpm_ns_per_bond": lt_lpm["ns_per_bond"],
                                  "ratio": lt_lpm["ns_per_bond"] / lt["ns_per_bond"],
                                  "foreign_load_cores": [lt["foreign_load_cores"], lt_lpm["foreign_load_cores"]]})
                ft[0]["paired"] = pairs
                ft[0]["paired_ratio_median"] = float(np.median([p_["ratio"] for p_ in pairs]))
                ft[0]["paired_lammps_ns_per_bond_median"] = float(np.median([p_["lammps_ns_per_bond"] for p_ in pairs]))
                ft[0]["paired_lpm_ns_per_bond_median"] = float(np.median([p_["lpm_ns_per_bond"] for p_ in pairs]))
                ratios = ", ".join(f"{p_['ratio']:.2f}" for p_ in pairs)
                log(f"  paired rounds: lpm/LAMMPS per bond = {ratios} (median {ft[0]['paired_ratio_median']:.2f})")
            for f in ft:
                lp = lpm_force.get(f["nproc"])
                if lp:
                    f["lpm_ns_per_bond"] = lp["ns_per_bond"]
                    f["lpm_over_lammps"] = lp["ns_per_bond"] / f["ns_per_bond"]
                    if "ns_per_bond_cpu" in lp and f["nproc"] == 1:
                        f["lpm_ns_per_bond_cpu"] = lp["ns_per_bond_cpu"]
                        f["lpm_over_lammps_cpu"] = lp["ns_per_bond_cpu"] / f["ns_per_bond_cpu"]
                log(f"  force np{f['nproc']}: LAMMPS {f['ns_per_bond']:.2f} ns/bond (loop {f['ns_per_bond_loop']:.2f}, "
                    f"background {f['foreign_load_cores']:.2f} cores)"
                    + (f", lpm-dr {lp['ns_per_bond']:.2f} ns/bond ({lp['ns_per_bond_end']:.2f} ns/bond end),"
                       f" ratio lpm/LAMMPS {f['lpm_over_lammps']:.2f}" if lp else "")
                    + (f"; CPU time: LAMMPS {f['ns_per_bond_cpu']:.2f}, lpm-dr {f['lpm_ns_per_bond_cpu']:.2f} ns/bond,"
                       f" ratio {f['lpm_over_lammps_cpu']:.2f}" if "lpm_over_lammps_cpu" in f else ""))

        # (b) minimisation, (c) field comparison
        adr = [r for r in sc.get("relax", []) if r.get("method", "adr") == "adr"]
        relax = {r["tag"]: r for r in adr if r["threads"] == min(x["threads"] for x in adr)} if adr else {}
        if relax:
            lam = lambda_max(*K)
            dt_crit = 2.0 / math.sqrt(lam)
            entry["lambda_max"] = lam
            entry["dt_critical"] = dt_crit
            fields = {}
            for tag, rl in relax.items():
                if "field_file" in rl and os.path.exists(rl["field_file"]):
                    rec = np.fromfile(rl["field_file"], dtype=FIELD_DTYPE)
                    if not np.array_equal(rec["site"], sites):
                        raise SystemExit(f"{sc['name']}: particle order differs from lpm-dr's field file")
                    fields[tag] = rec["u"]
            entry["order_checked_against_lpm"] = bool(fields)
            if "tol" in fields and "tight" in fields:
                entry["lpm_tol_vs_tight"] = field_difference(fields["tol"], fields["tight"])
            mins = []
            for tag, rl in relax.items():
                ftol = rl["tolerance"] * rl["reference"]
                for style in styles:
                    if style == "fire" and tag == "tight":
                        continue  # FIRE only at the production tolerance
                    dt = None
                    if style == "fire":
                        if fire_dt_fraction is None:  # calibrate once, on the first (smallest) scene
                            scan = []
                            for frac in [float(x) for x in args.fire_fractions.split(",")]:
                                r = minimize(args.lmp, data, workdir, "fire", ftol, sc["pull"], frac * dt_crit / 10.0,
                                             f"fire_scan_{frac}", os.path.join(workdir, "scan.dump"))
                                scan.append({"fraction": frac, "force_evaluations": r["force_evaluations"],
                                             "converged": r["converged"], "seconds": r["seconds"]})
                                log(f"  fire scan dtmax = {frac} dt_crit: {r['force_evaluations']} evaluations"
                                    f"{'' if r['converged'] else ' (not converged)'}")
                            ok = [s for s in scan if s["converged"]] or scan
                            fire_dt_fraction = min(ok, key=lambda s: s["force_evaluations"])["fraction"]
                            out["fire_scan"] = {"scene": sc["name"], "scan": scan, "chosen_fraction": fire_dt_fraction}
                        dt = fire_dt_fraction * dt_crit / 10.0  # LAMMPS FIRE: dtmax = tmax (10) × timestep
                    dump = os.path.join(workdir, f"{sc['name']}_{style}_{tag}.dump")
                    # Cap the iterations: near 1e-11 relative CG's line search can stall without stopping.
                    maxiter = max(1000, args.max_iteration_factor * rl["force_evaluations"])
                    try:
                        r = minimize(args.lmp, data, workdir, style, ftol, sc["pull"], dt, f"{style}_{tag}", dump,
                                     maxiter)
                    except RuntimeError as e:
                        out["notes"].append(f"{sc['name']} {style} {tag}: {e}")
                        log(f"  {style} [{tag}] failed: {e}")
                        continue
                    r["maxiter"] = maxiter
                    r["tag"] = tag
                    r["lpm_tolerance"] = rl["tolerance"]
                    r["lpm_reference"] = rl["reference"]
                    r["relative_residual_final"] = r["fnorm_final"] / rl["reference"]
                    r["lpm_seconds"] = rl["seconds"]
                    r["lpm_cpu_seconds"] = rl.get("cpu_seconds")
                    r["lpm_force_evaluations"] = rl["force_evaluations"]
                    r["lpm_reaction_x"] = rl["reaction_x"]
                    u = read_dump_positions(dump, n) - pos0
                    if tag in fields:
                        r["field_rel_diff_vs_lpm_same_tag"] = field_difference(u, fields[tag])
                    if "tight" in fields:
                        r["field_rel_diff_vs_lpm_tight"] = field_difference(u, fields["tight"])
                    if not args.keep:
                        os.remove(dump)
                    mins.append(r)
                    log(f"  {style:4s} [{tag}] {r['iterations']} iterations, {r['force_evaluations']} force evaluations, "
                        f"{r['seconds']:.3f} s (lpm-dr {rl['force_evaluations']} evaluations, {rl['seconds']:.3f} s); "
                        f"final |f| = {r['fnorm_final']:.3e} (ftol {ftol:.3e}, {r['stopping_criterion']}); "
                        f"field diff vs lpm-dr {r.get('field_rel_diff_vs_lpm_same_tag', float('nan')):.2e}")
            entry["minimize"] = mins
        if not args.keep:
            os.remove(data)
        out["scenes"].append(entry)
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    with open(args.json, "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
