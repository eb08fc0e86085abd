"""The simple-shear element test of scenarios/simple_shear.py in real YADE (Debian yade 2023.02a).

Purpose
    The same prepared state sheared by YADE's own Luding law (LudingMat,
    Ip2_LudingMat_LudingMat_LudingPhys, Law2_ScGeom_LudingPhys_Basic) in a YADE periodic cell, written
    as the same run directory (config.json, preparation.json, timeseries.csv, summary.json, log.txt,
    packing.npz) with the same columns and keys, so that the readers of ours read it unchanged.

Protocol
    The prepared state: --packing FILE (a packing.npz of scenarios/simple_shear.py: positions,
    velocities, radii, box size and shear offset, the contact history), or, without it, our own
    preparation (simple_shear.prepare with our engine, same seed) written to packing.npz. YADE then
    shears it: O.periodic, O.cell.setBox(box_size), the bodies at the packing's positions and
    velocities, the contacts' plastic history (our max overlap -> LudingPhys.DeltMax, DeltNull); then
    O.cell.velGrad = [[0, gamma_dot, 0], [0, eps_yy, 0], [0, 0, 0]] (x flow, y gradient, z vorticity).
    control = stress: eps_yy = clamp(g (sigma_yy - p0), -gamma_dot, gamma_dot) every step, with
    g = 1/(K tau), K = k1/(2<a>) and the sigma_yy of that step (ours: yade_ext/core/stress_servo.hpp,
    simple_shear.servo_gain); control = volume: eps_yy = 0. The cell flips to its most compact
    equivalent shape as the shear goes on (Cell.flipFlippable).

Stress (compression positive, as ours)
    sigma = (sum m v' v' + sum f (x) l)/V: the contact part is -utils.getStress() (YADE's Love-Weber
    sum over the interactions, tension positive, f = normalForce + shearForce on id2, l from id1 to
    the image of id2: the branch convention of docs/PHYSICS.md §6.3 with i = id2), the kinetic part
    utils.getTotalDynamicStress() (compression positive, against its docstring) with
    v' = v - velGrad x (YADE's state.vel is the full velocity, the affine part included).
    Averaged over every step of a sample interval, as ours; "normal-only" subtracts the tangential
    forces' part sum (-f_t) (x) l / V, a Python loop over the interactions averaged over
    SHEAR_PART_SAMPLES steps per interval only (zero for mu = 0). YADE's viscous tangential force
    while sticking is not stored in the interaction and is missing from the contact sum (zero for
    mu = 0). At the start YADE gives every body the affine velocity and the mean spin -gamma_dot/2
    e_z (ours: the affine velocity, no spin). simple_shear_yade_check.py checks all of this.

YADE's sign error at the sheared faces
    Law2_ScGeom_LudingPhys_Basic adds the image's velocity velGrad hSize cellDist to v_1 - v_2
    with the wrong sign: a contact across the y faces sees a relative velocity off by 2 gamma_dot L_y
    e_x (simple_shear_yade_check.py measures it). Its normal viscous force then differs by
    2 G0 (n . shiftVel) and its tangential spring grows with the wrong velocity; shift_velocity_error()
    sums the stress of the normal part, reported in summary.json ("yade_shift_velocity_error") as an
    estimate of the direct bias (not corrected).

Run (YADE uses /usr/bin/python3; threads are YADE's OpenMP threads, yade is started again with -j)::

    yade -x -n scenarios/yade/simple_shear_yade.py --preset smoke --out results/yade_ss_smoke
    yade -x -n scenarios/yade/simple_shear_yade.py --preset standard --n-particles 1000 \\
        --packing results/et/mu0_I1e-2/packing.npz --friction 0 --inertial-number 0.01 \\
        --strain 1.5 --steady-strain 0.5 --threads 1 --out results/yade_et/mu0_I1e-2
    yade -x -n scenarios/yade/simple_shear_yade.py --check     # the cell's conventions (JSON)

Bad input: one line naming the parameter and its allowed range, exit status 2, nothing written.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import time
import types
from pathlib import Path


def _script_path() -> Path:
    """This file. Under 'yade script.py' __file__ is yade's own launcher; sys.argv[0] is us."""
    for cand in (sys.argv[0] if sys.argv else "", globals().get("__file__", "")):
        if cand and Path(cand).name == "simple_shear_yade.py":
            return Path(cand).resolve()
    return Path(__file__).resolve()


SCRIPT = _script_path()
ROOT = SCRIPT.parents[2]
for _p in (str(ROOT), str(ROOT / "scenarios"), str(ROOT / "scenarios" / "yade")):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import numpy as np  # noqa: E402

import simple_shear as ss  # noqa: E402  (parameters, presets, validation, statistics, writers)
import split_bottom as sb  # noqa: E402
import split_bottom_yade as sby  # noqa: E402  (thread choice, YADE version, elastic energy)

PROG = "simple_shear_yade.py"
REEXEC_ENV = "SIMPLE_SHEAR_YADE_REEXEC"
#: Flags of simple_shear.py that have no meaning here: no checkpoints; YADE's Coulomb limit is
#: mu |f_n| ("absolute"), the preset's coulomb_reference applies to our preparation only.
NOT_HERE = ("checkpoint_strain", "coulomb_reference", "normal_model", "noncontact_adhesion", "noncontact_range")
PARAMETERS = [p for p in ss.PARAMETERS if p[0] not in NOT_HERE]
#: The tangential part of the contact stress (a Python loop over the interactions) is evaluated
#: this many times per sample interval; the full stress at every step.
SHEAR_PART_SAMPLES = 2


class ConfigError(ValueError):
    pass


# ------------------------------------------------------------------------------------------------
# Command line
# ------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="Simple shear of a periodic box (element test) in real YADE (LudingMat), the flags, presets "
        "and run directory of scenarios/simple_shear.py. Run as "
        "'yade -x -n scenarios/yade/simple_shear_yade.py ARGS'.",
    )
    ap.add_argument("--preset", default="smoke", help="smoke | standard (default smoke)")
    ap.add_argument("--out", default=None, help="run directory (default results/yade_simple_shear_<preset>)")
    ap.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="JSON object of parameters (names as in config.json 'parameters'); flags override it",
    )
    ap.add_argument(
        "--packing",
        default=None,
        metavar="FILE",
        help="shear this packing.npz of scenarios/simple_shear.py (its n_particles expected); without "
        "it our preparation (simple_shear.py's, same seed) makes one",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    ap.add_argument(
        "--check",
        action="store_true",
        help="only run the deterministic checks of the shear cell (simple_shear_yade_check.py; prints "
        "JSON, exit 0 if all pass)",
    )
    for name, unit, typ, rng, doc in PARAMETERS:
        default_txt = ", ".join(f"{k}: {ss.PRESETS[k][name]}" for k in ss.PRESETS)
        ap.add_argument(
            "--" + name.replace("_", "-"),
            dest=name,
            type=str,
            default=None,
            help=f"{doc} [{unit or '-'}], {sb._describe(ss.PARAM[name])}; presets: {default_txt}".replace("%", "%%"),
        )
    ap.set_defaults(**{k: None for k in NOT_HERE})
    return ap


def resolve(ns, argv) -> dict:
    """simple_shear.py's resolution and validation (same rules and wording) plus YADE's k1 < kp."""
    preset, over = ss.preset_and_overrides(ns, argv, ignore=NOT_HERE)
    cfg = ss.resolve(preset, over)
    if not cfg["k1"] < cfg["kp"]:
        raise ConfigError(f"k1 = {cfg['k1']} is invalid for YADE: LudingMat needs k1 < kp = {cfg['kp']}")
    return cfg


def maybe_reexec(cfg, argv) -> None:
    """YADE fixes its OpenMP threads at start (-j): start again with the wanted number."""
    from yade import O

    want, why = sby.threads_wanted(cfg)
    os.environ[sby.THREADS_ENV] = f"{want} {why}"
    if O.numThreads == want or os.environ.get(REEXEC_ENV):
        return
    yade = shutil.which("yade") or "/usr/bin/yade"
    os.environ[REEXEC_ENV] = "1"
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(yade, [yade, "-j", str(want), "-x", "-n", str(SCRIPT)] + list(argv))


# ------------------------------------------------------------------------------------------------
# The YADE scene
# ------------------------------------------------------------------------------------------------
def yade_mapping(cfg) -> dict:
    """Our parameters -> YADE's LudingMat (identical materials: the Ip2 harmonic mean of two equal
    values is the value itself)."""
    return dict(
        material="LudingMat",
        ip2="Ip2_LudingMat_LudingMat_LudingPhys",
        law2="Law2_ScGeom_LudingPhys_Basic",
        k1=cfg["k1"],
        kp=cfg["kp"],
        kc=cfg["kc_ratio"] * cfg["kp"],
        ks=cfg["kt"],
        PhiF=cfg["phi_f"],
        G0=cfg["gamma_n"],
        frictionAngle=math.atan(cfg["friction"]),
        density=cfg["density"],
        notes=[
            "k1 = loading_stiffness, kp = unloading_stiffness_max, kc = kc_ratio*kp, ks = kt, PhiF = phi_f",
            f"G0 = gamma_n damps the normal AND the tangential relative velocity (ours: gamma_t = {cfg['gamma_t']} "
            "kg/s tangentially); no tangential damping while sliding",
            "Coulomb limit mu*|f_n| with f_n including the viscous force (our 'absolute' reference)",
            "YADE evaluates k2 with DeltMax of the previous step (one-step lag, see law_probe_yade.py)",
            "contact history of the packing: our max overlap -> DeltMax, DeltNull = min((1 - k1/k2) DeltMax, "
            "DeltPNull); tangential springs start at zero",
        ],
    )


def make_material(cfg):
    from yade.wrapper import LudingMat

    mp = yade_mapping(cfg)
    return LudingMat(
        k1=mp["k1"],
        kp=mp["kp"],
        kc=mp["kc"],
        PhiF=mp["PhiF"],
        G0=mp["G0"],
        ks=mp["ks"],
        frictionAngle=mp["frictionAngle"],
        density=mp["density"],
        label="luding",
    )


def build_scene(cfg, st: dict) -> dict:
    """YADE periodic cell with the bodies of the state arrays `st` (a packing.npz); interactions made
    by one step of a vanishing dt, then the packing's plastic history put into them. Returns facts."""
    from yade import O, utils
    from yade.minieigenHP import Matrix3, Vector3
    from yade.wrapper import (
        Bo1_Sphere_Aabb,
        ForceResetter,
        Ig2_Sphere_Sphere_ScGeom,
        InsertionSortCollider,
        InteractionLoop,
        Ip2_LudingMat_LudingMat_LudingPhys,
        Law2_ScGeom_LudingPhys_Basic,
        NewtonIntegrator,
    )

    O.reset()
    O.periodic = True
    size = [float(x) for x in st["box_size"]]
    O.cell.setBox(*size)
    offset = float(st["box_shear_offset"])
    if offset != 0.0:  # the images across the y faces shifted by the offset: a sheared cell
        h = O.cell.hSize
        O.cell.hSize = Matrix3(h[0, 0], offset, 0, 0, h[1, 1], 0, 0, 0, h[2, 2])
    mat = O.materials.append(make_material(cfg))
    pos, rad = np.asarray(st["position"], float), np.asarray(st["radius"], float)
    ids = O.bodies.append([utils.sphere(tuple(map(float, p)), float(r), material=mat) for p, r in zip(pos, rad)])
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()]),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom()], [Ip2_LudingMat_LudingMat_LudingPhys()], [Law2_ScGeom_LudingPhys_Basic()]
        ),
        NewtonIntegrator(damping=0.0, gravity=(0, 0, 0), label="newton"),
    ]
    O.dt = 1e-300  # nothing moves: the collider and the law make the interactions of the packing
    O.step()
    history = {}
    for i, j, d in zip(st["history_id_i"].tolist(), st["history_id_j"].tolist(), st["history_max_overlap"].tolist()):
        key = (min(i, j), max(i, j))  # ours' ids are YADE's: the bodies were appended in order
        history[key] = max(d, history.get(key, 0.0))
    n_set = 0
    for it in O.interactions:
        if not it.isReal:
            continue
        d_max = history.get((min(it.id1, it.id2), max(it.id1, it.id2)))
        ph = it.phys
        delta = it.geom.penetrationDepth
        if d_max is None or not d_max > delta:
            continue  # on the loading branch already (DeltMax = delta)
        k2 = ph.kp if d_max >= ph.DeltPMax else ph.k1 + (ph.kp - ph.k1) * d_max / ph.DeltPMax
        ph.DeltMax = d_max
        ph.DeltNull = min((1.0 - ph.k1 / k2) * d_max, ph.DeltPNull)
        ph.DeltPrev = delta
        n_set += 1
    vel, ang = np.asarray(st["velocity"], float), np.asarray(st["angular_velocity"], float)
    for q, i in enumerate(ids):
        s = O.bodies[i].state
        s.vel = Vector3(*map(float, vel[q]))
        s.angVel = Vector3(*map(float, ang[q]))
    O.dt = float(cfg["dt"]) if cfg["dt"] > 0 else float(st["dt"])
    O.cell.flipFlippable = True
    return dict(
        time=float(st["time"]), n_bodies=len(ids), n_contacts=int(O.interactions.countReal()), n_history_set=n_set
    )


class Shear:
    """The shear phase: the servo (a PyRunner after the InteractionLoop, before Newton, so that the
    positions are those of the forces) and the per-step stress sums of the sample intervals."""

    def __init__(self, cfg, t_start: float, shear_every: int = 1):
        from yade import O

        self.O, self.cfg = O, cfg
        self.t_offset = t_start - O.time  # O.time cannot be set: the packing's clock continued
        self.gamma_dot = ss.shear_rate(cfg)
        self.servo_on = cfg["control"] == "stress"
        self.gain = ss.servo_gain(cfg)
        self.p0 = cfg["pressure"]
        self.rate_yy = 0.0
        self.shear_every = shear_every if cfg["friction"] > 0 else 0  # mu = 0: no tangential force
        self.reset_sums()
        self.steps = 0
        self.error_rows = []  # shift_velocity_error() at each sample

    def reset_sums(self):
        self.sum = np.zeros((3, 3))
        self.sum_shear = np.zeros((3, 3))
        self.samples = self.shear_samples = 0

    def start(self):
        from yade.wrapper import PyRunner

        self.runner = PyRunner(command="shear.step()", iterPeriod=1, label="servo")
        self.O.engines = self.O.engines[:3] + [self.runner] + self.O.engines[3:]
        self.set_vel_grad()

    def set_vel_grad(self):
        from yade.minieigenHP import Matrix3

        self.O.cell.velGrad = Matrix3(0, self.gamma_dot, 0, 0, self.rate_yy, 0, 0, 0, 0)

    @staticmethod
    def measure() -> np.ndarray:
        """sigma of the current state, compression positive [Pa]: kinetic + contact. The signs as
        measured in YADE 2023.02a (simple_shear_yade_check.py): getStress is tension positive (as
        documented), getTotalDynamicStress compression positive (its docstring says the opposite)."""
        from yade import utils

        return mat3(utils.getTotalDynamicStress()) - mat3(utils.getStress())

    @staticmethod
    def shear_part() -> np.ndarray:
        """The tangential forces' part of the contact stress, sum (-f_t) (x) (x_1 - x_2') / V [Pa]
        (f_t = LudingPhys.shearForce, the force on id2; x_2' the image of id2). A loop in Python:
        YADE's normalShearStressTensors does not give it (measured on a pressed pair: its
        normal part uses the radii instead of |l|, its shear part is not f_t (x) l)."""
        from yade import O

        H = mat3(O.cell.hSize)
        rows = [(tuple(it.phys.shearForce), it.id1, it.id2, tuple(it.cellDist)) for it in O.interactions.all(True)]
        if not rows:
            return np.zeros((3, 3))
        pos = np.array([tuple(b.state.pos) for b in O.bodies])
        ft = np.array([r[0] for r in rows], float)
        i1, i2 = np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
        l = pos[i1] - pos[i2] - np.array([r[3] for r in rows], float) @ H.T  # noqa: E741
        return -np.einsum("ci,cj->ij", ft, l) / float(O.cell.volume)

    def step(self):
        total = self.measure()
        self.sum += total
        self.samples += 1
        if self.shear_every and self.steps % self.shear_every == 0:
            self.sum_shear += self.shear_part()
            self.shear_samples += 1
        self.steps += 1
        if self.servo_on:
            g = self.gamma_dot
            self.rate_yy = min(max(self.gain * (total[1, 1] - self.p0), -g), g)
            self.set_vel_grad()

    def averages(self) -> tuple[np.ndarray, np.ndarray]:
        """(sigma, sigma normal-only) over the sample interval: sigma averaged over every step, its
        tangential part over every shear_every-th step (subtracted for the normal-only stress)."""
        S = self.sum / self.samples
        return S, S - (self.sum_shear / self.shear_samples if self.shear_samples else 0.0)

    @property
    def strain(self):
        return self.steps * self.gamma_dot * self.O.dt


def mat3(m) -> np.ndarray:
    return np.array([[float(m[i, j]) for j in range(3)] for i in range(3)])


def kinetic_energy() -> float:
    """1/2 sum m |v'|^2 + 1/2 sum I |w|^2, v' = v - velGrad x (as ours' box_kinetic_energy) [J]."""
    from yade import O

    G = mat3(O.cell.velGrad)
    e = 0.0
    for b in O.bodies:
        s = b.state
        v = np.array(tuple(s.vel)) - G @ np.array(tuple(s.pos))
        e += 0.5 * s.mass * float(v @ v) + 0.5 * float(s.inertia[0]) * float(s.angVel.squaredNorm())
    return e


def shift_velocity_error() -> np.ndarray:
    """The stress of YADE's sign error at the sheared faces, compression positive [Pa]: for a contact
    across them Law2_ScGeom_LudingPhys_Basic adds the image's velocity velGrad hSize cellDist with
    the wrong sign (check() measures it), so its normal viscous force is off by 2 G0 (n . shiftVel);
    sum of that force (x) l over those contacts / V (the tangential part is not included)."""
    from yade import O

    G, H = mat3(O.cell.velGrad), mat3(O.cell.hSize)
    out = np.zeros((3, 3))
    for it in O.interactions.all(True):  # the real ones only
        if it.cellDist[1] == 0:
            continue
        shift_vel = G @ H @ np.array(tuple(it.cellDist), float)
        n = np.array(tuple(it.geom.normal))
        b1, b2 = O.bodies[it.id1].state.pos, O.bodies[it.id2].state.pos
        d = float(np.linalg.norm(np.array(tuple(b2)) + H @ np.array(tuple(it.cellDist), float) - np.array(tuple(b1))))
        out += 2.0 * it.phys.G0 * float(n @ shift_vel) * d * np.outer(n, n)
    return out / float(O.cell.volume)


def sample_row(shear: Shear) -> dict:
    from yade import O

    S, Sn = shear.averages()
    sxy, sxy_n = 0.5 * (S[0, 1] + S[1, 0]), 0.5 * (Sn[0, 1] + Sn[1, 0])
    p, pn = np.trace(S) / 3, np.trace(Sn) / 3
    V = float(O.cell.volume)
    vs = sum(4.0 / 3.0 * math.pi * b.shape.radius**3 for b in O.bodies)
    row = dict(
        strain=shear.strain,
        time=O.time + shear.t_offset,
        sigma_xy=sxy,
        sigma_yy=S[1, 1],
        p=p,
        sigma_xx=S[0, 0],
        sigma_zz=S[2, 2],
        sigma_xy_normal=sxy_n,
        sigma_yy_normal=Sn[1, 1],
        p_normal=pn,
        mu=abs(sxy) / p if p > 0 else math.nan,
        mu_yy=abs(sxy) / S[1, 1] if S[1, 1] > 0 else math.nan,
        phi=vs / V,
        coordination=2.0 * O.interactions.countReal() / len(O.bodies),
        kinetic_energy=kinetic_energy(),
        elastic_energy=sby.YadeCell.elastic_energy(types.SimpleNamespace(O=O)),
        box_height=float(O.cell.hSize[1, 1]),
        samples=int(shear.samples),
    )
    shear.error_rows.append(shift_velocity_error())
    shear.reset_sums()
    return row


# ------------------------------------------------------------------------------------------------
# The run
# ------------------------------------------------------------------------------------------------
def prepared_state(cfg, packing: Path | None, out: Path, log) -> tuple[dict, dict]:
    """The state arrays and the preparation facts: the packing file's, or our preparation's."""
    if packing is not None:
        st = sb.load_npz(packing)
        prep = dict(json.loads(str(st["preparation"])), packing=str(packing))
        log(f"packing from {packing}: N = {len(st['radius'])}, t = {float(st['time']):.4f} s")
    else:
        ye = sb.import_engine()
        log("no --packing: our preparation (simple_shear.prepare, our engine)")
        scene, prep = ss.prepare(ye, cfg, log)
        st = dict(ss.state_arrays(ye, scene), preparation=np.array(json.dumps(prep)))
    sb.atomic_npz(out / "packing.npz", st)
    return st, prep


def run(cfg, out: Path, log, quiet, argv, packing: Path | None) -> dict:
    from yade import O

    gamma_dot = ss.shear_rate(cfg)
    mp = yade_mapping(cfg)
    sb.atomic_json(
        out / "config.json",
        dict(
            host="yade",
            scenario="simple_shear",
            preset=cfg["preset"],
            parameters=dict(cfg),
            command=["scenarios/yade/simple_shear_yade.py"] + list(argv),
            yade_version=sby.yade_version(),
            yade_mapping=mp,
            threads=int(O.numThreads),
            material=dict(normal_viscosity=mp["G0"], tangential_viscosity=mp["G0"], coulomb_reference="absolute"),
            derived=dict(
                shear_rate=gamma_dot,
                inertial_number_target_pressure=ss.inertial_number(gamma_dot, cfg["pressure"], cfg),
                servo_gain=ss.servo_gain(cfg),
                mean_diameter=2 * cfg["mean_radius"],
            ),
            servo=(
                "control = stress: O.cell.velGrad[1,1] = clamp(servo_gain (sigma_yy - pressure), -shear_rate, "
                "shear_rate) every step, sigma_yy of that step (kinetic + contact); volume: 0"
            ),
            conventions=dict(
                axes="x flow, y gradient, z vorticity; YADE periodic cell sheared by velGrad[0,1] "
                "(flipped to its most compact equivalent shape)",
                stress="compression positive; sigma = (sum m v'v' + sum f l)/V; sigma_xy symmetrised; "
                "v' = v - velGrad x; YADE's viscous tangential force while sticking is not in f",
                inertial_number="I = gamma_dot d / sqrt(p/rho), d = 2 <a>",
            ),
        ),
    )
    st, prep = prepared_state(cfg, packing, out, log)
    sb.atomic_json(out / "preparation.json", prep)
    facts = build_scene(cfg, st)
    log(
        f"YADE {O.numThreads} thread(s): N = {facts['n_bodies']}, {facts['n_contacts']} contacts, plastic "
        f"history put into {facts['n_history_set']}; dt = {O.dt:.3g} s"
    )
    steps_per_sample, n_samples, _ = ss.sampling(cfg, O.dt)
    shear = Shear(cfg, facts["time"], shear_every=max(1, steps_per_sample // SHEAR_PART_SAMPLES))
    import builtins

    builtins.shear = shear  # the PyRunner's command runs in YADE's __main__/builtins namespace
    shear.start()
    log(
        f"shear: gamma_dot = {gamma_dot:.4g} 1/s, I(p0) = {ss.inertial_number(gamma_dot, cfg['pressure'], cfg):.3g}, "
        f"control = {cfg['control']}, {n_samples} samples of {steps_per_sample} steps"
    )
    rows = []
    t0 = time.time()
    step0 = O.iter
    for k in range(n_samples):
        O.run(steps_per_sample, True)
        rows.append(sample_row(shear))
        if not all(math.isfinite(rows[-1][c]) for c in ("sigma_yy", "p", "box_height")):
            raise RuntimeError(f"non-finite stress at strain {rows[-1]['strain']:.4g}")
        if (k + 1) % max(1, n_samples // 10) == 0 or k + 1 == n_samples:
            ss.write_csv(out / "timeseries.csv", rows)  # the series so far (no checkpoints here)
            r = rows[-1]
            log(
                f"strain {r['strain']:.3f}: sigma_yy = {r['sigma_yy']:.4g} Pa, p = {r['p']:.4g} Pa, "
                f"mu = {r['mu']:.4f}, phi = {r['phi']:.4f}, Z = {r['coordination']:.2f}, "
                f"wall {time.time() - t0:.1f} s, "
                f"ETA shear {(time.time() - t0) * (n_samples - k - 1) / (k + 1):.0f} s (the end of the run)"
            )
    wall = time.time() - t0
    ss.write_csv(out / "timeseries.csv", rows)
    summary = ss.summarise(rows, cfg, gamma_dot)
    summary["preparation"] = prep
    summary["shear_steps"] = int(O.iter - step0)
    summary["host"] = "yade"
    keep = np.array([r["strain"] for r in rows]) >= cfg["steady_strain"] - 1e-12
    err = np.array(shear.error_rows)[keep].mean(axis=0)
    summary["yade_shift_velocity_error"] = dict(
        definition="mean over the steady window, at the samples, of the stress of the spurious normal viscous force "
        "2 G0 (n . velGrad hSize cellDist) of the contacts across the sheared faces (YADE's sign error); "
        "compression positive [Pa], included in YADE's sigma; "
        "mu_bias = mu - |sigma_xy - err_xy|/(p - err_p)",
        sigma_xy=0.5 * float(err[0, 1] + err[1, 0]),
        sigma_yy=float(err[1, 1]),
        p=float(np.trace(err) / 3),
    )
    sxy, p = summary["sigma_xy"]["mean"], summary["p"]["mean"]
    e = summary["yade_shift_velocity_error"]
    e["mu_bias"] = abs(sxy) / p - abs(sxy - e["sigma_xy"]) / (p - e["p"])
    summary["wall_time_shear_s"] = wall
    summary["particle_steps_per_s"] = facts["n_bodies"] * summary["shear_steps"] / max(wall, 1e-9)
    sb.atomic_json(out / "summary.json", summary)
    log(
        f"steady state (strain >= {cfg['steady_strain']:g}): mu = {summary['mu']['mean']:.4f} +- "
        f"{summary['mu']['stderr']:.4f}, mu_yy = {summary['mu_yy']['mean']:.4f} +- {summary['mu_yy']['stderr']:.4f}, "
        f"phi = {summary['phi']['mean']:.4f} +- {summary['phi']['stderr']:.4f}, I = {summary['inertial_number']:.3g}; "
        f"shear wall {wall:.1f} s, {summary['particle_steps_per_s']:.3g} particle-steps/s"
    )
    return summary


def main(argv) -> int:
    ap = build_parser()
    ns = ap.parse_args(argv)
    if ns.check:
        import simple_shear_yade_check

        res = simple_shear_yade_check.check()
        print(json.dumps(res, indent=2))
        return 0 if res["ok"] else 1
    try:
        cfg = resolve(ns, argv)
        packing = Path(ns.packing) if ns.packing else None
        if packing is not None:
            ss.check_packing(packing, cfg)
        out = Path(ns.out) if ns.out else ROOT / "results" / f"yade_simple_shear_{ns.preset}"
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out {out} is invalid: exists and is not a directory")
        if (out / "config.json").exists():
            raise ConfigError(f"--out {out} is invalid: it already holds a run (config.json); choose another --out")
        maybe_reexec(cfg, argv)
        out.mkdir(parents=True, exist_ok=True)
        log = sb.make_logger(out / "log.txt", ns.quiet, prefix="simple_shear_yade")
        log(f"threads: {sby.O_num_threads()} ({sby.threads_wanted(cfg)[1]})")
        run(cfg, out, log, ns.quiet, argv, packing)
        return 0
    except (ConfigError, sb.ConfigError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"{PROG}: run stopped: {e}", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sby.exit_with(main)
