#!/usr/bin/python3
"""Contact probe: drive two equal spheres through a normal-overlap history with the engine.

Purpose
    Show the force–overlap loop of Luding's adhesive, plastic, hysteretic contact law (the figure
    powder people draw for it) and serve as the law's test bench. The probe runs THROUGH THE
    ENGINE: a ``yade_ext.Scene`` with two spheres, the Ig2/Ip2/Law2 chain of the InteractionLoop,
    one sphere at rest and one kinematic sphere moved with a prescribed velocity
    (``scene.set_velocity``) along the line of centres.

Path convention (shared with scenarios/yade/law_probe_yade.py)
    ``--path`` lists overlaps δ/a in units of the radius. Between two entries the moving sphere
    travels at most ``--speed`` [m/s]: a segment of length L takes n = ceil(L/(speed·dt)) steps and
    the speed is L/(n dt) ≤ --speed, so that every listed overlap is hit exactly. Row k of the CSV
    is the force evaluated at step k (time k·dt) with the velocity of the segment that starts
    there; the last row is the final overlap at rest.

Expected run time
    About 1 s for the example below (33 000 steps, one Python call per step).

Outputs
    ``--out`` (CSV, columns t,overlap,fn,ft in SI: s, m, N, N; fn > 0 repulsive, ft = |f_t|) and a
    PNG of the loop beside it (same name, .png).

Example::

    /usr/bin/python3 scenarios/contact_loop.py --kp 500 --k1 100 --kc 200 --phi-f 0.05 \\
        --gamma-n 0 --radius 1e-3 --path 0,0.06,0.02,0,0.10,0.03,-0.01 --speed 0.01 --dt 1e-6 \\
        --out loop.csv

Bad input (a parameter outside its range, a path with one entry, dt <= 0, ...) prints one line
per problem naming the option and its allowed range, and exits with status 2 without writing.
"""
import argparse
import math
import os
import re
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROG = "contact_loop.py"
MAX_STEPS = 20_000_000
PATH_RANGE = (-1.0, 0.5)  # δ/a; 0.5 is the engine's blow-up guard (half the radius)

# Command-line option → HystereticAdhesiveMat parameter (the spec table gives units and ranges).
MATERIAL_OPTIONS = {
    "kp": "unloading_stiffness_max",
    "k1": "loading_stiffness",
    "kc": "adhesion_stiffness",
    "phi_f": "plasticity_depth",
    "gamma_n": "normal_viscosity",
    "kt": "tangential_stiffness",
    "mu": "static_friction",
    "gamma_t": "tangential_viscosity",
    "density": "density",
}


class InputError(Exception):
    """Bad command-line input: one message per problem."""

    def __init__(self, messages):
        super().__init__("; ".join(messages))
        self.messages = list(messages)


def parse_path(text):
    """'0,0.06,0.02' → [0.0, 0.06, 0.02] (overlaps in units of the radius)."""
    rule = (
        f"must be at least 2 comma-separated overlaps in units of --radius, each in "
        f"[{PATH_RANGE[0]:g}, {PATH_RANGE[1]:g}]"
    )
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError([f"--path = '{text}' is invalid: {rule}"]) from None
    bad = [v for v in values if not (math.isfinite(v) and PATH_RANGE[0] <= v <= PATH_RANGE[1])]
    if len(values) < 2 or bad:
        raise InputError([f"--path = '{text}' is invalid: {rule}"])
    return values


def segments(path, radius, speed, dt):
    """(start overlap [m], end overlap [m], steps) of every non-empty segment of the path.

    Segment a → b (in units of the radius) takes n = ceil(|b − a| radius/(speed dt)) steps, so that
    every vertex is hit exactly and the speed never exceeds ``speed``; zero-length segments are
    skipped. Pure Python, shared with scenarios/yade/law_probe_yade.py.
    """
    out = []
    for a, b in zip(path[:-1], path[1:]):
        length = abs(b - a) * radius
        if length > 0:
            # the factor absorbs rounding in length/(speed dt) (6000.0000001 must give 6000)
            n = max(1, math.ceil(length / (speed * dt) * (1 - 1e-12)))
            out.append((a * radius, b * radius, n))
    return out


def overlap_schedule(path, radius, speed, dt):
    """Overlaps δ_k [m] at every step and the approach rate δ̇_k [m/s] during step k.

    The last entry is the final vertex at rest (δ̇ = 0), so there are (total steps + 1) entries.
    """
    overlaps, rates = [path[0] * radius], []
    for a, b, n in segments(path, radius, speed, dt):
        overlaps += [a + (b - a) * s / n for s in range(1, n + 1)]
        rates += [(b - a) / (n * dt)] * n
    rates.append(0.0)
    return overlaps, rates


class _Parser(argparse.ArgumentParser):
    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        # Values such as "-1e-6" or "-0.01,0.05" are values, not options (argparse only knows
        # plain negative numbers); no option of this script starts with a digit.
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message):  # one line, status 2, no usage dump
        sys.stderr.write(f"{PROG}: error: {message}\n")
        sys.exit(2)


def build_parser(specs):
    """The command line; material defaults, units and ranges come from the law's spec table."""
    p = _Parser(prog=PROG, description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    for opt, name in MATERIAL_OPTIONS.items():
        s = specs[name]
        what = "static_friction = dynamic_friction" if opt == "mu" else name
        doc = "Coulomb friction coefficient" if opt == "mu" else s["doc"]
        p.add_argument(
            "--" + opt.replace("_", "-"),
            dest=opt,
            type=float,
            default=s["default"],
            help=f"{doc} ({what}) [{s['unit']}], {s['range']}; " f"default {s['default']:g}",
        )
    p.add_argument(
        "--coulomb-reference",
        choices=("shifted", "absolute"),
        default="shifted",
        help="Coulomb limit mu (f_n + kc delta) (Luding 2008) or mu |f_n| (YADE)",
    )
    p.add_argument("--radius", type=float, default=1e-3, help="radius of both spheres [m] (> 0)")
    p.add_argument(
        "--path",
        type=str,
        default="0,0.06,0.02,0,0.10,0.03,-0.01",
        help="overlaps in units of the radius, comma-separated, each in "
        f"[{PATH_RANGE[0]:g}, {PATH_RANGE[1]:g}], at least 2",
    )
    p.add_argument("--speed", type=float, default=0.01, help="largest speed of the moving sphere [m/s] (> 0)")
    p.add_argument("--dt", type=float, default=1e-6, help="time step [s] (> 0)")
    p.add_argument("--out", type=str, default="loop.csv", help="CSV file; the PNG goes beside it")
    p.add_argument("--no-plot", action="store_true", help="write the CSV only")
    return p


def check_inputs(args):
    """All problems of the non-material inputs, then the material (raises InputError)."""
    problems = []
    for opt, rule in (("radius", "must be > 0"), ("speed", "must be > 0"), ("dt", "must be > 0")):
        v = getattr(args, opt)
        if not (math.isfinite(v) and v > 0):
            problems.append(f"--{opt} = {v:g} is invalid: {rule}")
    try:
        path = parse_path(args.path)
    except InputError as e:
        problems += e.messages
        path = None
    if not problems:
        steps = sum(n for _, _, n in segments(path, args.radius, args.speed, args.dt)) + 1
        if steps > MAX_STEPS:
            problems.append(
                f"--dt = {args.dt:g} is invalid: the path needs {steps} steps, "
                f"more than {MAX_STEPS}; use a larger --dt or --speed"
            )
    if problems:
        raise InputError(problems)
    return path


def make_material(ye, args):
    """The material; its ParameterError is translated into the command-line option names."""
    kw = {name: getattr(args, opt) for opt, name in MATERIAL_OPTIONS.items()}
    kw["dynamic_friction"] = args.mu
    kw["coulomb_reference"] = args.coulomb_reference
    try:
        return ye.HystereticAdhesiveMat(**kw)
    except ye.ParameterError as e:
        lines = []
        for msg in str(e).split("; "):
            for opt, name in MATERIAL_OPTIONS.items():
                prefix = f"HystereticAdhesiveMat.{name} ="
                if msg.startswith(prefix):
                    msg = f"--{opt.replace('_', '-')} ({name}) =" + msg[len(prefix) :]
                    break
            lines.append(msg.replace("HystereticAdhesiveMat.", ""))
        raise InputError(lines) from None


def run_probe(ye, mat, path, radius, speed, dt):
    """Runs the two-sphere scene; returns lists t, overlap, fn, ft (one entry per step).

    The engine's collider pairs a particle only with free ones (fixed and kinematic wall particles
    never touch each other), so the sphere at rest is a free sphere held at the origin: its
    position, velocity and spin are reset before every step. The moving sphere is kinematic; its
    velocity is set at the start of every segment (and its position re-anchored at the vertex).
    """
    scene = ye.Scene()
    m = scene.add_material(mat)
    rest = scene.add_sphere(position=(0.0, 0.0, 0.0), radius=radius, material=m, kind="free")
    z0 = 2 * radius - path[0] * radius
    mover = scene.add_sphere(position=(0.0, 0.0, z0), radius=radius, material=m, kind="kinematic")
    scene.gravity = (0.0, 0.0, 0.0)
    scene.dt = dt
    scene.engines = [
        ye.ForceResetter(),
        ye.VerletCollider(skin=0.2 * radius, sort_every=0),
        ye.InteractionLoop(),
        ye.NewtonIntegrator(damping=0.0),
        ye.KinematicMotion(),
    ]
    scene.check()
    start_at, k = {}, 0
    for a, b, n in segments(path, radius, speed, dt):
        start_at[k] = (a, (b - a) / (n * dt))
        k += n
    start_at[k] = (path[-1] * radius, 0.0)  # the final vertex, at rest
    total = k + 1
    t, overlap, fn, ft = [], [], [], []
    for k in range(total):
        if k in start_at:
            d, v = start_at[k]
            scene.set_position(mover, (0.0, 0.0, 2 * radius - d))
            scene.set_velocity(mover, (0.0, 0.0, -v))  # approach rate v: the gap closes
        scene.set_position(rest, (0.0, 0.0, 0.0))
        scene.set_velocity(rest, (0.0, 0.0, 0.0))
        scene.set_angular_velocity(rest, (0.0, 0.0, 0.0))
        # The overlap at which this step's force is evaluated: from the positions before the
        # step (the contact record after run(1) already refers to the moved positions).
        x = scene.positions
        overlap.append(2 * radius - math.dist(x[rest], x[mover]))
        t.append(scene.time)
        scene.run(1)
        c = scene.contacts()
        if len(c["normal_force"]):
            f, n, fnk = c["force"][0], c["normal"][0], float(c["normal_force"][0])
            fn.append(fnk)
            ft.append(math.sqrt(sum((f[q] - fnk * n[q]) ** 2 for q in range(3))))
        else:  # open: no contact record
            fn.append(0.0)
            ft.append(0.0)
    return t, overlap, fn, ft


def write_csv(path, columns):
    with open(path, "w") as fh:
        fh.write("t,overlap,fn,ft\n")
        for row in zip(*columns):
            fh.write(",".join(repr(float(v)) for v in row) + "\n")


def plot_loop(png, overlap, fn, radius, args):
    """The loop, with the three limit lines of the law as thin dashed guides (a12 = a)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5), dpi=120)
    lo, hi = min(0.0, min(overlap)), max(overlap)
    xs = [lo + (hi - lo) * q / 100 for q in range(101)]
    guides = [
        (r"$k_1\delta$", lambda d: args.k1 * d),
        (r"$k_p(\delta-\phi_f a_{12})$", lambda d: args.kp * (d - args.phi_f * radius)),
    ]
    if args.kc > 0:
        guides.append((r"$-k_c\delta$", lambda d: -args.kc * d))
    for label, f in guides:
        pos = [d for d in xs if d >= 0]
        ax.plot([d / radius for d in pos], [f(d) * 1e3 for d in pos], ls="--", lw=0.7, color="0.55", label=label)
    ax.plot([d / radius for d in overlap], [f * 1e3 for f in fn], lw=1.3, color="C0", label="contact probe")
    ax.set_ylim(1.15 * min(0.0, min(fn)) * 1e3 - 0.5, 1.1 * max(fn) * 1e3 + 0.5)
    ax.legend(fontsize=8, loc="upper left")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel(r"overlap $\delta/a$")
    ax.set_ylabel(r"normal force $f_n$ [mN] (> 0 repulsive)")
    ax.set_title(
        f"kp={args.kp:g} k1={args.k1:g} kc={args.kc:g} N/m, phi_f={args.phi_f:g}, "
        f"gamma_n={args.gamma_n:g} kg/s, a={radius:g} m",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)


def main(argv=None):
    sys.path.insert(0, REPO)
    import yade_ext as ye

    specs = {s["name"]: s for s in ye.HystereticAdhesiveMat.parameters()}
    parser = build_parser(specs)
    args = parser.parse_args(argv)
    for key, value in vars(args).items():  # Python 3.11 argparse turns "--kp=--" into []
        if isinstance(value, list):
            parser.error(f"argument --{key.replace('_', '-')}: expected one value, got {value!r}")
    try:
        path = check_inputs(args)
        mat = make_material(ye, args)
        t, overlap, fn, ft = run_probe(ye, mat, path, args.radius, args.speed, args.dt)
    except InputError as e:
        for msg in e.messages:
            sys.stderr.write(f"{PROG}: error: {msg}\n")
        return 2
    except ye.ParameterError as e:
        sys.stderr.write(f"{PROG}: error: {e}\n")
        return 2
    out = os.path.abspath(args.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    write_csv(out, (t, overlap, fn, ft))
    msg = f"wrote {args.out} ({len(t)} rows)"
    if not args.no_plot:
        png = os.path.splitext(out)[0] + ".png"
        plot_loop(png, overlap, fn, args.radius, args)
        msg += f" and {os.path.splitext(args.out)[0]}.png"
    print(msg)
    return 0


if __name__ == "__main__":
    sys.exit(main())
