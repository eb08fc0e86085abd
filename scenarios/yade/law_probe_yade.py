"""Drive YADE's built-in Luding law through a normal-overlap path (cross-check of our kernel).

Purpose
    Reference data for tests/python/test_contact_yade.py: two spheres with YADE's LudingMat,
    Ip2_LudingMat_LudingMat_LudingPhys and Law2_ScGeom_LudingPhys_Basic; sphere 0 fixed at the
    origin, sphere 1 moved along e_z with a prescribed velocity so that the overlap follows
    ``--path`` with the convention of scenarios/contact_loop.py (overlaps in units of the radius,
    speed <= --speed, every vertex hit exactly; see contact_loop.segments). At every step the moving
    sphere's state is prescribed: its position on the schedule and its velocity equal to the
    approach rate of that step (which YADE's damping term G0 * normal velocity sees).

    ``--settle`` removes the one-step lag of YADE's implementation (it evaluates k2 with the
    maximum overlap of the previous step and keeps the force-free overlap computed with that k2;
    docs/PHYSICS.md §2.3 and our kernel use the current one, see yade_ext/contact/hysteretic_adhesive/
    README.md). It inserts extra steps, recorded like all others so that our kernel can be driven
    through exactly the same history: one at (1 - 1e-12) x every local maximum of the path, one at
    the plastic-flow overlap delta* where loading crosses it, and, after a local minimum reached on
    the adhesive branch, one step further open, onto the overlap where the un/reloading line of the
    current DeltMax meets -kc delta (see run()).

Run (Debian yade 2023.02a; YADE runs it with /usr/bin/python3)::

    yade -x -n scenarios/yade/law_probe_yade.py --kp 500 --k1 100 --kc 200 --phi-f 0.05 \\
        --gamma-n 0 --radius 1e-3 --path 0,0.06,0.02,0,0.10,0.03,-0.01 --speed 0.01 \\
        --dt 1e-6 --settle --out yade_loop.csv

Expected run time
    About 3 s for the example (YADE start-up included).

Outputs
    ``--out``: CSV with columns step,t,overlap,fn,approach_rate,inserted (SI; fn > 0 repulsive,
    inserted = 1 for a --settle step); an .npz beside it with the same columns plus YADE's
    per-step DeltMax, DeltNull and k2 (NaN while there is no contact), and the parameters.
"""
import argparse
import math
import os
import sys

# YADE runs the script with __file__ set to /usr/bin/yade; sys.argv[0] is the script.
HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
sys.path.insert(0, os.path.dirname(HERE))  # scenarios/: the shared path convention
import contact_loop  # noqa: E402

import numpy as np  # noqa: E402
from yade import O  # noqa: E402
from yade.wrapper import (  # noqa: E402
    Bo1_Sphere_Aabb,
    ForceResetter,
    Ig2_Sphere_Sphere_ScGeom,
    InsertionSortCollider,
    InteractionLoop,
    Ip2_LudingMat_LudingMat_LudingPhys,
    Law2_ScGeom_LudingPhys_Basic,
    LudingMat,
    NewtonIntegrator,
)
from yade import utils  # noqa: E402
from yade.minieigenHP import Vector3  # noqa: E402

SETTLE_FRACTION = 1e-12


def parse(argv):
    p = argparse.ArgumentParser(prog="law_probe_yade.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--kp", type=float, default=500.0, help="LudingMat.kp [N/m]")
    p.add_argument("--k1", type=float, default=100.0, help="LudingMat.k1 [N/m] (< kp in YADE)")
    p.add_argument("--kc", type=float, default=0.0, help="LudingMat.kc [N/m]")
    p.add_argument("--phi-f", dest="phi_f", type=float, default=0.05, help="LudingMat.PhiF [1]")
    p.add_argument(
        "--gamma-n",
        dest="gamma_n",
        type=float,
        default=0.0,
        help="LudingMat.G0 [kg/s] (YADE uses it for normal AND tangential damping)",
    )
    p.add_argument("--kt", type=float, default=20.0, help="LudingMat.ks [N/m]")
    p.add_argument("--mu", type=float, default=0.01, help="tan(LudingMat.frictionAngle) [1]")
    p.add_argument("--density", type=float, default=2000.0, help="[kg/m^3]")
    p.add_argument("--radius", type=float, default=1e-3, help="radius of both spheres [m]")
    p.add_argument(
        "--path",
        type=str,
        default="0,0.06,0.02,0,0.10,0.03,-0.01",
        help="overlaps in units of the radius (contact_loop.py convention)",
    )
    p.add_argument("--speed", type=float, default=0.01, help="largest speed [m/s]")
    p.add_argument("--dt", type=float, default=1e-6, help="time step [s]")
    p.add_argument("--settle", action="store_true", help="remove YADE's one-step lag (see doc)")
    p.add_argument("--out", type=str, default="yade_loop.csv", help="CSV; .npz beside it")
    args = p.parse_args(argv)
    try:
        args.path_values = contact_loop.parse_path(args.path)
    except contact_loop.InputError as e:
        p.error(str(e))
    for name in ("radius", "speed", "dt"):
        if not getattr(args, name) > 0:
            p.error(f"--{name} must be > 0")
    return args


def build_scene(args):
    O.reset()
    mat = O.materials.append(
        LudingMat(
            k1=args.k1,
            kp=args.kp,
            kc=args.kc,
            PhiF=args.phi_f,
            G0=args.gamma_n,
            ks=args.kt,
            frictionAngle=math.atan(args.mu),
            density=args.density,
        )
    )
    a = args.radius
    O.bodies.append(utils.sphere((0, 0, 0), a, material=mat, fixed=True))
    O.bodies.append(utils.sphere((0, 0, 2 * a - args.path_values[0] * a), a, material=mat, fixed=True))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()]),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom()], [Ip2_LudingMat_LudingMat_LudingPhys()], [Law2_ScGeom_LudingPhys_Basic()]
        ),
        NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
    ]
    O.dt = args.dt


class Recorder:
    def __init__(self, args):
        self.a = args.radius
        self.dt = args.dt
        self.rows = []
        self.extra = []

    def step(self, overlap, rate, inserted):
        """One YADE step with sphere 1 at `overlap` moving with approach rate `rate`."""
        b = O.bodies[1]
        b.state.pos = Vector3(0, 0, 2 * self.a - overlap)
        b.state.vel = Vector3(0, 0, -rate)  # approach: the gap closes
        t = O.time
        O.step()
        fn, d = 0.0, overlap
        dmax = dnull = k2 = float("nan")
        if O.interactions.has(0, 1) and O.interactions[0, 1].isReal:
            i = O.interactions[0, 1]
            d = i.geom.penetrationDepth
            fn = i.phys.normalForce.dot(i.geom.normal)  # forceHys + G0 * normal velocity
            dmax, dnull, k2 = i.phys.DeltMax, i.phys.DeltNull, i.phys.k2
        self.rows.append((len(self.rows), t, d, fn, rate, 1.0 if inserted else 0.0))
        self.extra.append((dmax, dnull, k2))
        return dmax


def run(args):
    a = args.radius
    overlaps, _ = contact_loop.overlap_schedule(args.path_values, a, args.speed, args.dt)
    flow = args.kp / (args.kp - args.k1) * args.phi_f * a  # YADE's DeltPMax (a12 = a)
    rec = Recorder(args)
    last_dmax = float("nan")
    for k, target in enumerate(overlaps):
        nxt = overlaps[k + 1] if k + 1 < len(overlaps) else target
        prev = overlaps[k - 1] if k > 0 else target
        if args.settle and k > 0:
            # delta* crossed while loading: land a step on it first (unless the scheduled step
            # itself lands on it within rounding; then the next loading step is beyond it).
            if prev < flow and target - flow > 1e-6 * (target - prev):
                rec.step(flow, (target - flow) / args.dt, True)
            # a local maximum: approach it with a tiny last increment.
            if target > 0 and prev < target and nxt < target:
                near = target * (1 - SETTLE_FRACTION)
                rec.step(near, (target - near) / args.dt, True)
        dmax = rec.step(target, (nxt - target) / args.dt, False)
        if args.settle and 0 < target and prev > target and nxt > target and math.isfinite(dmax) and dmax != last_dmax:
            # A local minimum reached on the adhesive (kc = 0: force-free) branch, where YADE
            # has just reduced DeltMax = dm but kept the force-free overlap of the previous k2.
            # One more opening step exactly onto the meeting point of the consistent line
            # k2(dm)(delta - delta0(dm)) with -kc delta: YADE clamps there again, which leaves
            # DeltMax at dm and makes its DeltNull consistent; our kernel sits on both lines.
            capped = min(dmax, flow)
            k2 = args.k1 + (args.kp - args.k1) * capped / flow
            meet = (k2 - args.k1) * capped / (k2 + args.kc)
            if 0 < meet < target:
                dmax = rec.step(meet, (nxt - meet) / args.dt, True)
        last_dmax = dmax
    return rec


def write(args, rec):
    out = os.path.abspath(args.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    rows = np.array(rec.rows, dtype=float)
    extra = np.array(rec.extra, dtype=float)
    with open(out, "w") as fh:
        fh.write("step,t,overlap,fn,approach_rate,inserted\n")
        for r in rows:
            fh.write(f"{int(r[0])},{r[1]!r},{r[2]!r},{r[3]!r},{r[4]!r},{int(r[5])}\n")
    np.savez(
        os.path.splitext(out)[0] + ".npz",
        step=rows[:, 0],
        t=rows[:, 1],
        overlap=rows[:, 2],
        fn=rows[:, 3],
        approach_rate=rows[:, 4],
        inserted=rows[:, 5],
        DeltMax=extra[:, 0],
        DeltNull=extra[:, 1],
        k2=extra[:, 2],
        parameters=np.array([args.kp, args.k1, args.kc, args.phi_f, args.gamma_n, args.radius, args.dt]),
        parameter_names=np.array(["kp", "k1", "kc", "phi_f", "gamma_n", "radius", "dt"]),
    )
    print(f"law_probe_yade.py: wrote {args.out} ({len(rows)} steps)")


def main(argv):
    args = parse(argv)
    build_scene(args)
    rec = run(args)
    write(args, rec)


main(sys.argv[1:])
