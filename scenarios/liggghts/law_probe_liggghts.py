#!/usr/bin/python3
"""Drive LIGGGHTS's Luding law through a two-sphere overlap path (cross-check of our kernel).

Purpose
    Reference data for tests/python/test_contact_liggghts.py: LIGGGHTS 3.8.0 (Debian package
    ``liggghts``) with ``pair_style gran model luding tangential tan_luding``; sphere 1 held at
    the origin, sphere 2 moved along e_z so that the overlap follows ``--path`` with the convention
    of scenarios/contact_loop.py (overlaps in units of the radius, speed <= --speed, every vertex
    hit exactly; contact_loop.segments). ``--shear-path`` then moves sphere 2 along e_x at the
    last overlap of --path (displacements in units of the radius, same speed rule): the
    tangential spring, stick and Coulomb slip. Both spheres are driven by ``fix move linear``
    (one LIGGGHTS ``run`` per segment), so neither is integrated and the masses only enter the
    damping coefficient (below). ``--radius2`` makes sphere 2 another size; ``--wall`` replaces
    sphere 1 by the plane z = 0 (``fix wall/gran ... primitive type 1 zplane 0``).

Parameters are ours (docs/PHYSICS.md §0.2) and are mapped onto LIGGGHTS's properties
(scenarios/liggghts/README.md gives the table and its formulae):
    LoadingStiffness = k1, UnloadingStiffness = kp/k1, coefficientAdhesionStiffness = kc/k1,
    coefficientPlasticityDepth = phi_f, pullOffForce = 0, coefficientFriction = mu,
    FluidViscosity = 1 (mu_d = mu_s), coeffFrictionStiffness = kt/k1,
    coefficientRestitution = exp(-pi gamma_n/sqrt(4 m12 k1 - gamma_n^2)) (LIGGGHTS computes its
    normal viscosity from it, with k1 and the reduced mass m12), FrictionViscosity =
    gamma_t/gamma_n (its tangential viscosity is that factor times the normal one; gamma_t = 0 is
    the model setting ``tangential_damping off``). ``limitForce off`` (our law: with kc = 0 the
    viscous term may make f_n < 0) unless ``--limit-force on`` (LIGGGHTS's default).

Rows
    Row k is LIGGGHTS's timestep k (time k dt): the overlap and force at the positions of step k,
    as in contact_loop.py's CSV. The velocities are those LIGGGHTS used at step k, i.e. of the
    segment that ENDS there (contact_loop.py uses the one that starts there; they differ only at
    the vertices, and only the viscous terms see them).

Run (a second or two for the example; LIGGGHTS's input and log go beside --out)::

    /usr/bin/python3 scenarios/liggghts/law_probe_liggghts.py --kp 500 --k1 100 --kc 200 \\
        --phi-f 0.05 --gamma-n 0 --radius 1e-3 --path 0,0.06,0.02,0,0.10,0.03,-0.01 \\
        --speed 0.01 --dt 1e-6 --out liggghts_loop.csv

Outputs
    ``--out``: CSV with columns t,overlap,fn,ft (as contact_loop.py: s, m, N, N; fn > 0
    repulsive, ft = |f_t|) then approach_rate,x,y,z,vx,vy,vz,fx,fy,fz (m/s, m, m/s, N: position,
    velocity of and force on sphere 2; sphere 1 is at the origin at rest); the LIGGGHTS input (.in)
    and log (.log) beside it.
    ``--np N`` runs LIGGGHTS under ``mpirun --oversubscribe -np N`` (``--allow-run-as-root``
    added for root).
"""
import argparse
import math
import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # scenarios/: the shared path convention
import contact_loop  # noqa: E402

PROG = "law_probe_liggghts.py"
COLUMNS = ("t", "overlap", "fn", "ft", "approach_rate", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz")


class ProbeError(Exception):
    """A one-line, user-facing error (missing program, failed LIGGGHTS run)."""


def parse(argv):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    # "-0.05,0.05" is a value, not an option (argparse only knows plain negative numbers)
    p._negative_number_matcher = re.compile(r"^-\.?\d")
    p.add_argument("--kp", type=float, default=500.0, help="largest un/reloading stiffness [N/m]")
    p.add_argument("--k1", type=float, default=100.0, help="loading stiffness [N/m]")
    p.add_argument("--kc", type=float, default=0.0, help="adhesion stiffness [N/m]")
    p.add_argument("--phi-f", dest="phi_f", type=float, default=0.05, help="plasticity depth [1]")
    p.add_argument(
        "--gamma-n",
        dest="gamma_n",
        type=float,
        default=0.0,
        help="normal viscosity [kg/s] (mapped onto a coefficient of restitution)",
    )
    p.add_argument(
        "--gamma-t",
        dest="gamma_t",
        type=float,
        default=0.0,
        help="tangential viscosity [kg/s] (needs --gamma-n > 0 unless 0)",
    )
    p.add_argument("--kt", type=float, default=20.0, help="tangential stiffness [N/m]")
    p.add_argument("--mu", type=float, default=0.01, help="friction coefficient [1]")
    p.add_argument("--density", type=float, default=2000.0, help="[kg/m^3]")
    p.add_argument(
        "--radius",
        type=float,
        default=1e-3,
        help="radius of sphere 1 (and of sphere 2 unless --radius2) [m]; the unit of " "--path and --shear-path",
    )
    p.add_argument("--radius2", type=float, default=0.0, help="radius of the moved sphere 2 [m]; 0: --radius")
    p.add_argument(
        "--wall",
        action="store_true",
        help="one sphere (--radius) against the plane z = 0 (fix wall/gran) instead of " "sphere 1",
    )
    p.add_argument(
        "--path",
        type=str,
        default="0,0.06,0.02,0,0.10,0.03,-0.01",
        help="overlaps in units of the radius (contact_loop.py convention)",
    )
    p.add_argument(
        "--shear-path",
        dest="shear_path",
        type=str,
        default="",
        help="then x displacements of sphere 2 in units of the radius, from 0, at the "
        "last overlap of --path (e.g. 0,0.05,-0.05)",
    )
    p.add_argument("--speed", type=float, default=0.01, help="largest speed [m/s]")
    p.add_argument("--dt", type=float, default=1e-6, help="time step [s]")
    p.add_argument(
        "--limit-force",
        dest="limit_force",
        choices=("off", "on"),
        default="off",
        help="LIGGGHTS's limitForce setting: on floors the total normal force at 0 "
        "when kc = 0 (LIGGGHTS's default); off is docs/PHYSICS.md §2.2",
    )
    p.add_argument("--np", dest="np", type=int, default=1, help="MPI ranks (mpirun -np N)")
    p.add_argument("--out", type=str, default="liggghts_loop.csv", help="CSV file")
    args = p.parse_args(argv)
    try:
        args.path_values = contact_loop.parse_path(args.path)
        args.shear_values = [float(v) for v in args.shear_path.split(",")] if args.shear_path else []
    except (contact_loop.InputError, ValueError) as e:
        p.error(str(e))
    sv = args.shear_values
    if sv and (len(sv) < 2 or sv[0] != 0 or not all(math.isfinite(v) and abs(v) <= 1 for v in sv)):
        p.error("--shear-path must be at least 2 displacements in units of the radius, the first " "0, each in [-1, 1]")
    for name in ("radius", "speed", "dt", "k1", "density"):
        if not getattr(args, name) > 0:
            p.error(f"--{name} must be > 0")
    if not args.radius2 >= 0:
        p.error("--radius2 must be >= 0")
    args.radius2 = args.radius2 or args.radius
    if not args.kp > args.k1:
        p.error("--kp must be > --k1 (LIGGGHTS divides by kp - k1)")
    if not 0 < args.phi_f <= 1 or args.kc < 0 or args.kt <= 0 or args.mu <= 0:
        p.error("need 0 < --phi-f <= 1, --kc >= 0, --kt > 0, --mu > 0")
    if args.gamma_t > 0 and args.gamma_n <= 0:
        p.error("--gamma-t > 0 needs --gamma-n > 0 (LIGGGHTS scales the normal viscosity)")
    if args.np < 1:
        p.error("--np must be >= 1")
    return args


def reduced_mass(args):
    """m12 = m1 m2/(m1 + m2) of the two spheres, m = (4/3) pi a^3 rho (docs/PHYSICS.md §0.1);
    against a wall the sphere's own mass."""
    m1, m2 = (4.0 / 3.0 * math.pi * r**3 * args.density for r in (args.radius, getattr(args, "radius2", args.radius)))
    return m1 if getattr(args, "wall", False) else m1 * m2 / (m1 + m2)


def restitution(gamma_n, k1, m12):
    """LIGGGHTS's coefficientRestitution e that gives the normal viscosity gamma_n.

    LIGGGHTS's luding model uses gamma = sqrt(4 m12 k1/(1 + (pi/ln e)^2)); solved for e:
    ln e = -pi gamma/sqrt(4 m12 k1 - gamma^2). LIGGGHTS accepts 0.05 < e <= 1.
    """
    if gamma_n == 0:
        return 1.0
    if gamma_n**2 >= 4 * m12 * k1:
        raise ProbeError(
            f"--gamma-n = {gamma_n:g} kg/s is at or above critical damping "
            f"2 sqrt(m12 k1) = {2 * math.sqrt(m12 * k1):g} kg/s"
        )
    e = math.exp(-math.pi * gamma_n / math.sqrt(4 * m12 * k1 - gamma_n**2))
    if e <= 0.05:
        raise ProbeError(f"--gamma-n = {gamma_n:g} kg/s maps onto e = {e:g}; LIGGGHTS needs > 0.05")
    return e


def mapping(args):
    """Our parameters -> LIGGGHTS's per-type-pair properties (one atom type)."""
    return {
        "LoadingStiffness": args.k1,
        "UnloadingStiffness": args.kp / args.k1,
        "coefficientAdhesionStiffness": args.kc / args.k1,
        "coefficientPlasticityDepth": args.phi_f,
        "pullOffForce": 0.0,
        "coefficientRestitution": restitution(args.gamma_n, args.k1, reduced_mass(args)),
        "coefficientFriction": args.mu,
        "FluidViscosity": 1.0,
        # LIGGGHTS needs FrictionViscosity > 0; gamma_t = 0 is "tangential_damping off" instead
        "FrictionViscosity": args.gamma_t / args.gamma_n if args.gamma_t > 0 else 1.0,
        "coeffFrictionStiffness": args.kt / args.k1,
    }


def moves(args):
    """(vx, vz, steps) of every segment: the normal path, then the shear path."""
    a, out = args.radius, []
    for d0, d1, n in contact_loop.segments(args.path_values, a, args.speed, args.dt):
        out.append((0.0, -(d1 - d0) / (n * args.dt), n))  # approach: the gap closes
    if args.shear_values:
        for x0, x1, n in contact_loop.segments(args.shear_values, a, args.speed, args.dt):
            out.append(((x1 - x0) / (n * args.dt), 0.0, n))
    return out


def liggghts_input(args, dump):
    a, a2 = args.radius, args.radius2
    box = 10 * max(a, a2)
    z0 = (0 if args.wall else a2) + a - args.path_values[0] * a
    settings = ("" if args.gamma_t > 0 else " tangential_damping off") + f" limitForce {args.limit_force}"
    lines = [
        "# written by scenarios/liggghts/law_probe_liggghts.py",
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        f"region box block {-box!r} {box!r} {-box!r} {box!r} {-box!r} {box!r} units box",
        "create_box 1 box",
        f"neighbor {0.2 * a!r} bin",
        "neigh_modify delay 0",
    ]
    for i, (name, value) in enumerate(mapping(args).items()):
        lines.append(f"fix m{i} all property/global {name} peratomtypepair 1 {value!r}")
    lines += [
        "pair_style gran model luding tangential tan_luding" + settings,
        "pair_coeff * *",
        f"timestep {args.dt!r}",
    ]
    if args.wall:  # the sphere is atom 1; the plane z = 0 takes sphere 1's place
        lines += [
            f"create_atoms 1 single 0 0 {z0!r} units box",
            f"set atom 1 diameter {2 * a!r} density {args.density!r}",
            "group mover id 1",
            "fix wall all wall/gran model luding tangential tan_luding primitive type 1 zplane 0" + settings,
        ]
    else:
        lines += [
            "create_atoms 1 single 0 0 0 units box",
            f"create_atoms 1 single 0 0 {z0!r} units box",
            f"set atom 1 diameter {2 * a!r} density {args.density!r}",
            f"set atom 2 diameter {2 * a2!r} density {args.density!r}",
            "group rest id 1",
            "group mover id 2",
            "fix hold rest move linear 0 0 0",
        ]
    lines += [
        f"dump d all custom 1 {dump} id x y z vx vy vz fx fy fz",
        'dump_modify d sort id format "%d' + " %.17g" * 9 + '"',
        "thermo 100000",
    ]
    for k, (vx, vz, n) in enumerate(moves(args)):
        if k:
            lines.append(f"unfix s{k - 1}")
        lines += [f"fix s{k} mover move linear {vx!r} 0 {vz!r}", f"run {n}"]
    return "\n".join(lines) + "\n"


def command(args, infile):
    """The LIGGGHTS command line (under mpirun for --np > 1); ProbeError if a program is missing."""
    if shutil.which("liggghts") is None:
        raise ProbeError(
            "the `liggghts` command is not on PATH: install the Debian package "
            "liggghts (scripts/bootstrap.sh --tests does)"
        )
    cmd = ["liggghts", "-in", infile]
    if args.np > 1:
        if shutil.which("mpirun") is None:
            raise ProbeError(
                "the `mpirun` command is not on PATH: install the Debian package "
                "openmpi-bin (scripts/bootstrap.sh --tests does)"
            )
        # Open MPI counts slots by cores (not hardware threads) and refuses root without the flag
        flags = (["--allow-run-as-root"] if os.geteuid() == 0 else []) + ["--oversubscribe"]
        cmd = ["mpirun"] + flags + ["-np", str(args.np)] + cmd
    return cmd


def read_dump(path):
    """{timestep: {atom id: [x, y, z, vx, vy, vz, fx, fy, fz]}} from a LIGGGHTS custom dump."""
    steps, lines, i = {}, open(path).read().split("\n"), 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step, n = int(lines[i + 1]), int(lines[i + 3])
            atoms = {}
            for row in lines[i + 9 : i + 9 + n]:
                w = row.split()
                atoms[int(w[0])] = [float(v) for v in w[1:]]
            steps.setdefault(step, atoms)  # a run's set-up repeats the last step: keep the first
            i += 9 + n
        else:
            i += 1
    return steps


def rows(args, steps):
    """One row (COLUMNS) per timestep; forces from the force on the moved sphere."""
    out = []
    for step in sorted(steps):
        atoms = steps[step]
        if len(atoms) != (1 if args.wall else 2):
            raise ProbeError(f"LIGGGHTS lost a sphere at step {step}")
        if args.wall:  # the plane z = 0 at rest, normal e_z
            moved = atoms[1]
            r, v = moved[0:3], moved[3:6]
            dist, n, reach = r[2], [0.0, 0.0, 1.0], args.radius
        else:
            moved = atoms[2]
            r = [moved[q] - atoms[1][q] for q in range(3)]
            v = [moved[3 + q] - atoms[1][3 + q] for q in range(3)]
            dist = math.sqrt(sum(c * c for c in r))
            n = [c / dist for c in r]  # from sphere 1 to sphere 2
            reach = args.radius + args.radius2
        f = moved[6:9]  # the force on the moved sphere is +fn n + f_t
        fn = sum(f[q] * n[q] for q in range(3))
        ft = math.sqrt(sum((f[q] - fn * n[q]) ** 2 for q in range(3)))
        rate = -sum(v[q] * n[q] for q in range(3))
        out.append([step * args.dt, reach - dist, fn, ft, rate] + r + v + f)
    return out


def run(args):
    out = os.path.abspath(args.out)
    stem = os.path.splitext(out)[0]
    infile, log, dump = stem + ".in", stem + ".log", stem + ".dump"
    cmd = command(args, os.path.basename(infile)) + ["-log", os.path.basename(log)]
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(infile, "w") as fh:
        fh.write(liggghts_input(args, os.path.basename(dump)))
    r = subprocess.run(cmd, cwd=os.path.dirname(out), capture_output=True, text=True)
    if r.returncode != 0 or not os.path.isfile(dump):
        tail = (r.stdout + r.stderr).strip().splitlines()[-3:]
        raise ProbeError(f"LIGGGHTS failed (status {r.returncode}): {' | '.join(tail)}")
    table = rows(args, read_dump(dump))
    os.remove(dump)
    with open(out, "w") as fh:
        fh.write(",".join(COLUMNS) + "\n")
        for row in table:
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    return len(table)


def main(argv=None):
    args = parse(sys.argv[1:] if argv is None else argv)
    try:
        n = run(args)
    except ProbeError as e:
        sys.stderr.write(f"{PROG}: error: {e}\n")
        return 1
    print(f"{PROG}: wrote {args.out} ({n} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
