#!/usr/bin/python3
"""A small settled stack in LIGGGHTS, on one and on N MPI ranks: the MPI path works.

Purpose
    A sanity run of LIGGGHTS's parallel path with the law of law_probe_liggghts.py (the same
    parameter mapping): a square, x-y periodic layer of frozen spheres (spacing 2.2 a) and
    ``--layers`` layers of free spheres above it, each layer shifted by half a spacing so that every
    sphere rests on four below (a body-centred stack, no contacts within a layer). Under gravity
    and the law's viscosity the stack settles; the total force on the frozen layer (``fix freeze``)
    then carries the weight of the free spheres, N m g. The setup is symmetric and deterministic,
    so one rank and ``--np`` ranks must give the same final force and positions.

Run (a few seconds: 20 000 steps of 80 spheres, 0.1 s, twice)::

    /usr/bin/python3 scenarios/liggghts/pile_mpi.py --np 2 --out results/liggghts/pile

Outputs
    ``--out``: the LIGGGHTS input (pile.in), one log per run (np1.log, npN.log) and result.json:
    the final total force on the frozen layer [N] (negative: downwards) and the largest speed
    [m/s] of each run, the weight N m g [N], and the largest position difference between the
    runs [m].
"""
import argparse
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import law_probe_liggghts as probe  # noqa: E402

PROG = "pile_mpi.py"
G = 9.81  # [m/s^2]


def parse(argv):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("--side", type=int, default=4, help="spheres per layer along x and y")
    p.add_argument("--layers", type=int, default=4, help="free layers above the frozen one")
    p.add_argument("--steps", type=int, default=20000, help="time steps (0.1 s)")
    p.add_argument("--dt", type=float, default=5e-6, help="time step [s]")
    p.add_argument("--np", dest="np", type=int, default=2, help="MPI ranks of the second run")
    p.add_argument("--out", type=str, default="pile", help="output directory")
    args = p.parse_args(argv)
    if args.side < 2 or args.layers < 1 or args.steps < 1 or not args.dt > 0 or args.np < 2:
        p.error("need --side >= 2, --layers >= 1, --steps >= 1, --dt > 0, --np >= 2")
    # the law: docs/PHYSICS.md §0.2 with a strong normal viscosity (e = 0.3) so that it settles
    law = argparse.Namespace(
        k1=100.0, kp=500.0, kc=0.0, phi_f=0.05, kt=20.0, mu=0.01, density=2000.0, radius=1e-3, gamma_t=0.0
    )
    m12 = probe.reduced_mass(law)
    law.gamma_n = 2 * math.sqrt(m12 * law.k1) / math.sqrt(1 + (math.pi / math.log(0.3)) ** 2)
    args.law = law
    return args


def liggghts_input(args):
    law, a = args.law, args.law.radius
    d = 2.2 * a  # lateral spacing: no contact within a layer
    h = math.sqrt((2 * a) ** 2 - d * d / 2) + 0.01 * a  # layer height: 1 % of a above touching
    top = a + (args.layers + 2) * h
    lines = [
        "# written by scenarios/liggghts/pile_mpi.py",
        "atom_style granular",
        "atom_modify map array",
        "boundary p p f",
        "newton off",
        "communicate single vel yes",
        "units si",
        f"region box block 0 {args.side * d!r} 0 {args.side * d!r} 0 {top!r} units box",
        "create_box 1 box",
        f"neighbor {0.2 * a!r} bin",
        "neigh_modify delay 0",
    ]
    for i, (name, value) in enumerate(probe.mapping(law).items()):
        lines.append(f"fix m{i} all property/global {name} peratomtypepair 1 {value!r}")
    lines += [
        "pair_style gran model luding tangential tan_luding tangential_damping off " "limitForce off",
        "pair_coeff * *",
        f"timestep {args.dt!r}",
    ]
    for layer in range(args.layers + 1):
        shift = 0.5 * d * (layer % 2)
        for i in range(args.side):
            for j in range(args.side):
                lines.append(
                    f"create_atoms 1 single {shift + (i + 0.25) * d!r} "
                    f"{shift + (j + 0.25) * d!r} {a + layer * h!r} units box"
                )
    lines += [
        f"set group all diameter {2 * a!r} density {law.density!r}",
        f"region floor block INF INF INF INF INF {1.5 * a!r} units box",
        "group frozen region floor",
        "group free subtract all frozen",
        "fix frz frozen freeze",
        "fix integr free nve/sphere",
        f"fix grav free gravity {G!r} vector 0 0 -1",
        "variable speed atom sqrt(vx*vx+vy*vy+vz*vz)",
        "compute vmax free reduce max v_speed",
        "thermo_style custom step f_frz[3] c_vmax",
        "thermo_modify format float %.17g",
        f"thermo {args.steps}",
        f"run {args.steps}",
        "write_dump all custom final_${np}.dump id x y z modify sort id format " '"%d %.17g %.17g %.17g"',
    ]
    return "\n".join(lines) + "\n"


def run_once(args, out, np_):
    ns = argparse.Namespace(np=np_)
    cmd = probe.command(ns, "pile.in") + ["-log", f"np{np_}.log", "-var", "np", str(np_)]
    r = subprocess.run(cmd, cwd=out, capture_output=True, text=True)
    if r.returncode != 0:
        tail = (r.stdout + r.stderr).strip().splitlines()[-3:]
        raise probe.ProbeError(f"LIGGGHTS failed (status {r.returncode}): {' | '.join(tail)}")
    final = None  # the thermo row of the last step: step, f_z, largest speed
    for line in open(os.path.join(out, f"np{np_}.log")):
        w = line.split()
        if len(w) == 3 and w[0] == str(args.steps):
            final = [float(v) for v in w[1:]]
    if final is None:
        raise probe.ProbeError(f"no thermo row of step {args.steps} in np{np_}.log")
    pos = {}
    for line in open(os.path.join(out, f"final_{np_}.dump")).read().split("ITEM: ATOMS")[1].splitlines()[1:]:
        w = line.split()
        pos[int(w[0])] = [float(v) for v in w[1:4]]
    return final[0], final[1], pos


def main(argv=None):
    args = parse(sys.argv[1:] if argv is None else argv)
    out = os.path.abspath(args.out)
    try:
        probe.command(argparse.Namespace(np=args.np), "pile.in")  # both programs present
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "pile.in"), "w") as fh:
            fh.write(liggghts_input(args))
        f1, v1, p1 = run_once(args, out, 1)
        fn, vn, pn = run_once(args, out, args.np)
    except probe.ProbeError as e:
        sys.stderr.write(f"{PROG}: error: {e}\n")
        return 1
    law = args.law
    mass = 4.0 / 3.0 * math.pi * law.radius**3 * law.density
    weight = args.side**2 * args.layers * mass * G
    dx = max(abs(p1[i][q] - pn[i][q]) for i in p1 for q in range(3))
    result = {
        "force_np1": f1,
        f"force_np{args.np}": fn,
        "max_speed_np1": v1,
        f"max_speed_np{args.np}": vn,
        "weight": weight,
        "max_position_difference": dx,
        "n_free": args.side**2 * args.layers,
        "steps": args.steps,
        "dt": args.dt,
    }
    with open(os.path.join(out, "result.json"), "w") as fh:
        json.dump(result, fh, indent=1)
    print(
        f"{PROG}: force on the frozen layer {f1!r} N (1 rank), {fn!r} N ({args.np} ranks); "
        f"weight {weight!r} N; largest position difference {dx!r} m"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
