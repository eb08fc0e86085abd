#!/usr/bin/env python3
"""The split-bottom ring shear cell: the paper's single numerical experiment, end to end.

Purpose
    Polydisperse adhesive spheres under gravity in a periodic wedge of a split-bottom ring shear
    cell (Luding et al., CHoPS 2009; docs/PHYSICS.md §3). The inner cylinder and the inner bottom
    (r < R_s) stand still; the outer cylinder and the outer bottom ring rotate at Ω_o = 2π f_o.
    Walls are rough: one layer of fixed particles (cut from the settled packing, as MercuryDPM's
    "mold"), backed by smooth analytic walls.

Protocol
    random non-overlapping insertion → settling with kc = 0 and 10× damping until
    E_kin/E_el < threshold → wall particles frozen, surplus removed from the top so that exactly N
    mobile particles remain → the settled packing is saved (``packing.npz``) and reused by every kc
    run of a sweep → run parameters (kc, nominal damping) → shear until t_end, averaging in
    [t_avg_start, t_end].

Run time (this machine, 2 cores): smoke ≈ 30 s, quick ≈ 8 min, reduced and paper: hours/days
(see README.md, "Presets").

Outputs (docs/RUN_DIRECTORY.md)
    config.json, packing.npz, fields.npz, fields.vts, particles.npz, run_stats.json, checkpoint/,
    log.txt; then ``python3 -m analysis`` adds report.md, summary.json, figures.

Usage
    /usr/bin/python3 scenarios/split_bottom.py --preset smoke --out results/smoke
    /usr/bin/python3 scenarios/split_bottom.py --preset quick --kc-ratios 0,0.2,0.4 --out results/sweep
    /usr/bin/python3 scenarios/split_bottom.py --resume results/smoke
    /usr/bin/python3 scenarios/split_bottom.py --resume results/sweep   # a whole sweep (sweep.json)
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, ROOT / "scenarios"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

import numpy as np  # noqa: E402

from kill_point import kill_point  # noqa: E402
from analysis.rundir import KIND_MOBILE, KIND_ROTATING_WALL, KIND_STATIC_WALL  # noqa: E402

CHECKPOINT_VERSION = 1
PROGRESS_SECONDS = 10.0  # wall time between progress lines of the settling phase
PACKING_FORMAT = 6  # bump when the preparation protocol changes (old packing.npz files are redone)

# ------------------------------------------------------------------------------------------------
# Parameters: name, unit, type, allowed range, doc. Declared once; argparse, validation, --help and
# config.json read this table. Defaults come from the presets below.
# ------------------------------------------------------------------------------------------------
INF = float("inf")
PARAMETERS = [
    # name, unit, type, (lo, hi, lo_open, hi_open), doc
    ("kc_ratio", "1", float, (0, INF, False, False), "adhesion stiffness kc / kp"),
    ("kp", "N/m", float, (0, INF, True, False), "maximum unloading stiffness (the paper's k2)"),
    ("k1", "N/m", float, (0, INF, True, False), "plastic loading stiffness (k1 <= kp)"),
    ("kt", "N/m", float, (0, INF, True, False), "tangential stiffness"),
    ("phi_f", "1", float, (0, 1, True, False), "plasticity depth"),
    ("friction", "1", float, (0, INF, False, False), "Coulomb friction coefficient mu_s = mu_d"),
    ("gamma_n", "kg/s", float, (0, INF, False, False), "normal viscosity"),
    ("gamma_t", "kg/s", float, (0, INF, False, False), "tangential viscosity"),
    ("density", "kg/m^3", float, (0, INF, True, False), "particle density"),
    ("n_particles", "1", int, (1, 10_000_000, False, False), "number of mobile particles N"),
    ("fill_height", "m", float, (0, INF, False, False),
     "filling height H (0 = use n_particles; else N is estimated from H)"),
    ("mean_radius", "m", float, (0, INF, True, False), "mean particle radius <a>"),
    ("polydispersity", "1", float, (0, 1, False, True),
     "radii uniform in [1-p, 1+p] <a> (0.5 gives [0.5, 1.5] <a>)"),
    ("wedge", "deg", float, (0, 360, True, False), "opening angle Theta of the periodic wedge"),
    ("r_inner", "m", float, (0, INF, True, False), "inner cylinder radius R_i"),
    ("r_split", "m", float, (0, INF, True, False), "split radius R_s"),
    ("r_outer", "m", float, (0, INF, True, False), "outer cylinder radius R_o"),
    ("f_rotation", "1/s", float, (0, INF, True, False), "rotation frequency f_o of the outer parts"),
    ("dt", "s", float, (0, INF, False, False), "time step (0 = critical_dt/50 of the stiffest law)"),
    ("t_end", "s", float, (0, INF, True, False), "end of the shear run"),
    ("t_avg_start", "s", float, (0, INF, False, False), "start of the averaging window"),
    ("avg_interval", "s", float, (0, INF, True, False), "time between averaging snapshots"),
    ("cg_width", "m", float, (0, INF, False, False), "coarse-graining width w (0 = <a>)"),
    ("cg_kernel", "", str, ("gauss", "lucy", "bin"), "coarse-graining kernel"),
    ("sensitivity", "1", int, (0, 1, False, False),
     "1 = also average with w/2 and 2w and over each half of the window (sensitivity/<name>/); "
     "costs < 1 %"),
    ("checkpoint_interval", "s", float, (0, INF, True, False), "simulated time between checkpoints"),
    ("vtk_interval", "s", float, (0, INF, False, False), "simulated time between VTK files (0 = none)"),
    ("settle_ratio", "1", float, (0, INF, True, False), "settling ends when E_kin/E_el < this"),
    ("settle_max_time", "s", float, (0, INF, True, False), "longest settling time"),
    ("coulomb_reference", "", str, ("shifted", "absolute"),
     "Coulomb limit mu*max(0, f_n + kc delta) (shifted, Luding 2008) or mu*|f_n| (absolute, YADE)"),
    ("normal_model", "", str, ("hysteretic", "linear"),
     "normal contact model: hysteretic (Luding 2008: k1, kp, kc, phi_f) or linear spring-dashpot "
     "f_n = kp delta + gamma_n delta_dot (no adhesion or plasticity: kc_ratio 0, coulomb_reference shifted)"),
    ("seed", "1", int, (0, 2**63 - 1, False, False), "random seed"),
    ("threads", "1", int, (0, 1024, False, False), "OpenMP threads (0 = chosen at run time from the measured step rate, 1 to all cores; results are the same bits)"),
]
PARAM = {p[0]: p for p in PARAMETERS}

# Paper defaults (docs/PHYSICS.md §0.2).
PAPER = dict(
    kc_ratio=0.0, kp=500.0, k1=100.0, kt=20.0, phi_f=0.05, friction=0.01, gamma_n=2e-3,
    gamma_t=5e-4, density=2000.0, n_particles=34518, fill_height=0.0, mean_radius=1.1e-3,
    polydispersity=0.5, wedge=90.0, r_inner=0.01466667, r_split=0.085, r_outer=0.110,
    f_rotation=0.01, dt=2e-6, t_end=60.0, t_avg_start=20.0, avg_interval=0.1, cg_width=0.0,
    cg_kernel="gauss", sensitivity=0, checkpoint_interval=2.0, vtk_interval=0.0, settle_ratio=1e-4,
    settle_max_time=3.0, coulomb_reference="shifted", normal_model="hysteretic", seed=1, threads=0,
)
PRESETS = {
    # CI: pipeline check only (small cell, fast drive, a few seconds).
    "smoke": dict(PAPER, n_particles=500, wedge=20.0, r_inner=0.02, r_split=0.045, r_outer=0.06,
                  f_rotation=0.1, dt=5e-6, t_end=0.6, t_avg_start=0.2, avg_interval=0.02,
                  checkpoint_interval=0.2, settle_max_time=0.6, settle_ratio=1e-3),
    # ./run.sh default: a smaller ring (R_i, R_s, R_o = 30, 60, 80 mm), 15° wedge, H ≈ 20 mm,
    # 5× drive (I < 1e-2 in the band); a recognisable yield locus in a few minutes.
    "quick": dict(PAPER, n_particles=1300, wedge=15.0, r_inner=0.03, r_split=0.06, r_outer=0.08,
                  f_rotation=0.05, dt=4e-6, t_end=8.0, t_avg_start=3.0, avg_interval=0.05,
                  checkpoint_interval=1.0, settle_max_time=1.0),
    # docs/PHYSICS.md §3.6: 30° wedge, full height, 2× drive.
    "reduced": dict(PAPER, n_particles=11506, wedge=30.0, f_rotation=0.02, dt=4e-6, t_end=30.0,
                    t_avg_start=10.0, avg_interval=0.1, checkpoint_interval=1.0,
                    sensitivity=1),
    # The paper: 90° wedge, N = 34518, f_o = 0.01/s, 60 s; the averaging window [20, 60] s and, with
    # the sensitivity averagers, its halves [20, 40] and [40, 60] s (the paper's "typically 40-60 s"
    # read as the window t in [40, 60] s); a checkpoint (and a row of energy.csv) every 0.5 s.
    # dt = 4 µs as quick and reduced (the time-step study, docs/RESULTS.md "The time step").
    "paper": dict(PAPER, dt=4e-6, sensitivity=1, checkpoint_interval=0.5),
}


class ConfigError(ValueError):
    """Invalid configuration: the message names the parameter and the allowed range."""


def _describe(spec):
    name, unit, typ, rng, _ = spec
    if typ is str:
        return "one of " + ", ".join(repr(x) for x in rng)
    lo, hi, lo_open, hi_open = rng
    if hi == INF:
        return ("> " if lo_open else ">= ") + f"{lo:g}"
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def check_table(cfg: dict, table) -> list[str]:
    """The range and type checks of the parameter table `table` (entries as in PARAMETERS) on a
    configuration: one message per invalid or missing value, naming it and its allowed range.
    Shared with scenarios/simple_shear.py, so that both scenarios word their refusals alike."""
    errors = []
    for spec in table:
        name, unit, typ, rng, _ = spec
        if name not in cfg:
            errors.append(f"{name} is missing")
            continue
        v = cfg[name]
        if typ is str:
            if v not in rng:
                errors.append(f"{name} = {v!r} is invalid: must be {_describe(spec)}")
            continue
        if typ is int and (isinstance(v, bool) or not isinstance(v, (int, np.integer))):
            if not (isinstance(v, float) and v.is_integer()):
                errors.append(f"{name} = {v!r} is invalid: must be an integer {_describe(spec)}")
                continue
        try:
            x = float(v)
        except (TypeError, ValueError):
            errors.append(f"{name} = {v!r} is invalid: must be a number {_describe(spec)}")
            continue
        lo, hi, lo_open, hi_open = rng
        ok = math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)
        if not ok:
            errors.append(f"{name} = {v!r} is invalid: must be {_describe(spec)}" + (f" [{unit}]" if unit else ""))
    return errors


def validate(cfg: dict) -> None:
    """Raise ConfigError listing every invalid value of a resolved configuration."""
    errors = check_table(cfg, PARAMETERS)
    if not errors:
        if cfg["k1"] > cfg["kp"]:
            errors.append(f"k1 = {cfg['k1']} is invalid: must be <= kp = {cfg['kp']}")
        errors += linear_model_errors(cfg, cfg["kc_ratio"])
        if not (cfg["r_inner"] < cfg["r_split"] < cfg["r_outer"]):
            errors.append(f"geometry r_inner = {cfg['r_inner']}, r_split = {cfg['r_split']}, "
                          f"r_outer = {cfg['r_outer']} is invalid: must satisfy r_inner < r_split < r_outer")
        a_max = cfg["mean_radius"] * (1 + cfg["polydispersity"])
        if cfg["r_outer"] - cfg["r_inner"] < 12 * a_max:
            errors.append(f"r_outer - r_inner = {cfg['r_outer'] - cfg['r_inner']:g} m is invalid: must be "
                          f">= 12 largest radii = {12 * a_max:g} m")
        if cfg["t_avg_start"] >= cfg["t_end"]:
            errors.append(f"t_avg_start = {cfg['t_avg_start']} is invalid: must be < t_end = {cfg['t_end']}")
        elif cfg["sensitivity"] and cfg["t_end"] - cfg["t_avg_start"] <= cfg["avg_interval"]:
            # sensitivity_variants: each half of the window must hold a snapshot
            errors.append(f"t_end - t_avg_start = {cfg['t_end'] - cfg['t_avg_start']:g} s is invalid with sensitivity = 1: "
                          f"must be > avg_interval = {cfg['avg_interval']:g} s (each half of the window needs a snapshot)")
        arc = math.radians(cfg["wedge"]) * cfg["r_inner"]
        if cfg["wedge"] < 360 and arc < 4 * a_max:
            errors.append(f"wedge = {cfg['wedge']} deg is invalid: the arc at r_inner ({arc:g} m) must be "
                          f">= 4 largest radii ({4 * a_max:g} m)")
        if cfg["dt"] > 0:
            limit = critical_dt_estimate(cfg) / 5
            if cfg["dt"] > limit:
                errors.append(f"dt = {cfg['dt']:g} s is invalid: must be <= {limit:.3g} s, the stability limit "
                              f"t_c/5 of the lightest pair (default t_c/50 = {limit / 10:.3g} s)")
    if errors:
        raise ConfigError("; ".join(errors))


def critical_dt_estimate(cfg: dict) -> float:
    """Contact duration t_c = pi / sqrt(kp / m12) of the two smallest particles (docs/PHYSICS.md §3.4)."""
    a_min = cfg["mean_radius"] * (1 - cfg["polydispersity"])
    m12 = 0.5 * cfg["density"] * 4.0 / 3.0 * math.pi * a_min ** 3
    return math.pi / math.sqrt(cfg["kp"] / m12)


def resolve(preset: str, overrides: dict) -> dict:
    if preset not in PRESETS:
        raise ConfigError(f"preset = {preset!r} is invalid: must be one of {', '.join(PRESETS)}")
    cfg = dict(PRESETS[preset])
    cfg.update({k: v for k, v in overrides.items() if v is not None})
    cfg["preset"] = preset
    validate(cfg)
    return cfg


# ------------------------------------------------------------------------------------------------
# Files: everything is written atomically (temporary file in the same directory + os.replace).
# ------------------------------------------------------------------------------------------------
def atomic_write_bytes(path: Path, writer) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            writer(f)
            f.flush()
            os.fsync(f.fileno())
        kill_point("write:" + path.name)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_json(path: Path, obj) -> None:
    atomic_write_bytes(path, lambda f: f.write((json.dumps(obj, indent=2, sort_keys=True) + "\n").encode()))


def atomic_npz(path: Path, arrays: dict) -> None:
    atomic_write_bytes(path, lambda f: np.savez(f, **arrays))


def load_npz(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


# ------------------------------------------------------------------------------------------------
# Building the scene
# ------------------------------------------------------------------------------------------------
def linear_model_errors(cfg: dict, kc_ratio: float) -> list[str]:
    """The linear spring-dashpot has no adhesion and refers its Coulomb limit to max(0, f_n)."""
    if cfg.get("normal_model", "hysteretic") != "linear":
        return []
    errors = []
    if kc_ratio != 0:
        errors.append(f"kc_ratio = {kc_ratio!r} is invalid with normal_model = 'linear': must be 0 (no adhesion)")
    if cfg["coulomb_reference"] != "shifted":
        errors.append(f"coulomb_reference = {cfg['coulomb_reference']!r} is invalid with normal_model = 'linear': "
                      "must be 'shifted' (mu*max(0, f_n))")
    return errors


def make_material(ye, cfg: dict, kc_ratio: float, damping_factor: float = 1.0):
    """The material of the configured normal model (the engine picks the contact law from it)."""
    if cfg.get("normal_model", "hysteretic") == "linear":
        errors = linear_model_errors(cfg, kc_ratio)
        if errors:
            raise ConfigError("; ".join(errors))
        return ye.LinearSpringDashpotMat(
            density=cfg["density"], normal_stiffness=cfg["kp"], normal_viscosity=damping_factor * cfg["gamma_n"],
            tangential_stiffness=cfg["kt"], static_friction=cfg["friction"], dynamic_friction=cfg["friction"],
            tangential_viscosity=damping_factor * cfg["gamma_t"])
    return ye.HystereticAdhesiveMat(
        density=cfg["density"], loading_stiffness=cfg["k1"], unloading_stiffness_max=cfg["kp"],
        adhesion_stiffness=kc_ratio * cfg["kp"], plasticity_depth=cfg["phi_f"],
        tangential_stiffness=cfg["kt"], static_friction=cfg["friction"],
        dynamic_friction=cfg["friction"], normal_viscosity=damping_factor * cfg["gamma_n"],
        tangential_viscosity=damping_factor * cfg["gamma_t"],
        coulomb_reference=cfg["coulomb_reference"])


def omega_drive(cfg: dict) -> float:
    return 2 * math.pi * cfg["f_rotation"]


def build_scene(ye, cfg: dict, kc_ratio: float, damping_factor: float = 1.0, floor_z: float = 0.0):
    """Scene with material 0 and the smooth backing walls (bottom plane at floor_z, inner and outer
    cylinder). Wall 0 is the floor."""
    scene = ye.Scene()
    mat = scene.add_material(make_material(ye, cfg, kc_ratio, damping_factor))
    scene.add_wall(ye.Wall.plane_z(floor_z, side=+1, material=mat))
    scene.add_wall(ye.Wall.cylinder(cfg["r_inner"], side=+1, material=mat))
    scene.add_wall(ye.Wall.cylinder(cfg["r_outer"], side=-1, material=mat, angular_velocity=omega_drive(cfg)))
    theta = math.radians(cfg["wedge"])
    scene.wedge = 0.0 if cfg["wedge"] >= 360 else theta
    scene.threads = int(cfg["threads"])
    return scene


def shear_floor_height(cfg: dict) -> float:
    """Height z_f of the smooth floor behind the rough bottom during the shear run: 1.2 <a>.

    The packing settles on z = 0; the mold cut then keeps as mobile only particles with
    z - a_i >= 1.2 <a> (the bottom layer takes the rest), so none of them touches a floor at z_f. A
    mobile particle that later falls into a hole of the rough bottom rests on this floor with its
    centre at z >= z_f + a_min; near the split the bottom keeps only wall particles with centres
    below that height (`split_zone_high`), so every contact of such a particle with the static and
    the rotating half pushes it upward and it is squeezed out of the split. On the floor at z = 0 it
    sat below the wall particles' centres, was pressed into the floor by the rotating ring and
    crushed (the overlap grew without bound and the run blew up). Wall particles do not interact with
    the smooth walls, so the floor may cut through them."""
    return 1.2 * cfg["mean_radius"]


def split_zone_high(P: np.ndarray, bottom: np.ndarray, cfg: dict) -> np.ndarray:
    """Bottom particles within 3 a_max of R_s whose centre is above z_f + a_min: they do not become
    wall particles, so that a mobile particle on the shear floor there is always above the wall
    particles it touches (see `shear_floor_height`). A particle that touches a static and a rotating
    wall particle at once has |r - R_s| <= a_max, so its wall neighbours lie within 3 a_max."""
    a, p = cfg["mean_radius"], cfg["polydispersity"]
    a_min, a_max = (1 - p) * a, (1 + p) * a
    r = np.hypot(P[:, 0], P[:, 1])
    return bottom & (np.abs(r - cfg["r_split"]) < 3 * a_max) & (P[:, 2] > shear_floor_height(cfg) + a_min)


def split_zone_drop(P: np.ndarray, R: np.ndarray, high: np.ndarray, cfg: dict) -> np.ndarray:
    """Of the `split_zone_high` particles, those that would overlap the shear floor (z - a_i < z_f)
    are removed; the others stay in the packing as mobile particles (no hole is left)."""
    return high & (P[:, 2] - R < shear_floor_height(cfg))


def standard_engines(ye, scene, cfg: dict, damping: float = 0.0):
    return [ye.ForceResetter(), ye.VerletCollider(skin=0.2 * cfg["mean_radius"], sort_every=10),
            ye.InteractionLoop(), ye.GravityEngine(), ye.NewtonIntegrator(damping=damping),
            ye.KinematicMotion()]


def wedge_area(cfg: dict) -> float:
    return 0.5 * math.radians(cfg["wedge"]) * (cfg["r_outer"] ** 2 - cfg["r_inner"] ** 2)


def mean_particle_volume(cfg: dict) -> float:
    a, p = cfg["mean_radius"], cfg["polydispersity"]
    lo, hi = (1 - p) * a, (1 + p) * a
    a3 = a ** 3 if hi == lo else (hi ** 4 - lo ** 4) / (4 * (hi - lo))  # <a^3>, uniform radii
    return 4.0 / 3.0 * math.pi * a3


def n_from_height(cfg: dict, packing_fraction: float = 0.6) -> int:
    return int(round(packing_fraction * wedge_area(cfg) * cfg["fill_height"] / mean_particle_volume(cfg)))


def insert_particles(cfg: dict, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """Random non-overlapping insertion: lattice sites (spacing 2 a_max) inside the wedge, taken in
    random order, each jittered by up to the free gap; radii uniform in [1-p, 1+p] <a>."""
    a, p = cfg["mean_radius"], cfg["polydispersity"]
    a_max = (1 + p) * a
    h = 2 * a_max * 1.02
    theta = math.radians(cfg["wedge"])
    r_lo, r_hi = cfg["r_inner"] + a_max, cfg["r_outer"] - a_max
    per_layer = []
    xs = np.arange(-r_hi, r_hi + h, h)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    R = np.hypot(X, Y)
    PHI = np.mod(np.arctan2(Y, X), 2 * math.pi)
    # Keep a margin a_max from both seam planes so that no insertion overlaps a periodic image.
    dist0 = np.where(X >= 0, np.abs(Y), R)
    Xm = np.cos(-theta) * X - np.sin(-theta) * Y
    Ym = np.sin(-theta) * X + np.cos(-theta) * Y
    dist1 = np.where(Xm >= 0, np.abs(Ym), np.hypot(Xm, Ym))
    ok = (R > r_lo) & (R < r_hi) & (PHI < theta) if cfg["wedge"] < 360 else (R > r_lo) & (R < r_hi)
    if cfg["wedge"] < 360:
        ok &= (dist0 > a_max) & (dist1 > a_max)
    per_layer = np.stack([X[ok], Y[ok]], axis=1)
    if len(per_layer) == 0:
        raise ConfigError("the wedge is too small to insert any particle")
    layers = int(math.ceil(n / len(per_layer)))
    sites = np.concatenate([np.column_stack([per_layer, np.full(len(per_layer), a_max * 1.05 + k * h)])
                            for k in range(layers)])
    sites = sites[rng.permutation(len(sites))[:n]]
    sites = sites[np.argsort(sites[:, 2], kind="stable")]
    radii = a * (1 + p * (2 * rng.random(n) - 1))
    gap = 0.5 * (h - 2 * radii) * 0.9
    jitter = (2 * rng.random((n, 3)) - 1) * gap[:, None] / math.sqrt(3)
    return sites + jitter, radii


def surface_height(pos: np.ndarray, radius: np.ndarray, cfg: dict) -> float:
    """Mean height of the free surface: the top (z + a) of the highest mobile particle in each
    column of size 2<a> x 2<a> (r, arc length), averaged over columns away from the cylinders."""
    a = cfg["mean_radius"]
    r = np.hypot(pos[:, 0], pos[:, 1])
    phi = np.mod(np.arctan2(pos[:, 1], pos[:, 0]), 2 * math.pi)
    keep = (r > cfg["r_inner"] + 4 * a) & (r < cfg["r_outer"] - 4 * a)
    if not np.any(keep):
        return float(np.max(pos[:, 2] + radius)) if len(pos) else 0.0
    cell = 4 * a
    ir = ((r[keep] - cfg["r_inner"]) / cell).astype(int)
    js = (phi[keep] * r[keep] / cell).astype(int)
    key = ir * 100000 + js
    top = pos[keep, 2] + radius[keep]
    order = np.argsort(key, kind="stable")
    k, t = key[order], top[order]
    starts = np.r_[0, np.flatnonzero(np.diff(k)) + 1]
    return float(np.mean(np.maximum.reduceat(t, starts)))


def prepare_packing(ye, cfg: dict, out: Path, log) -> dict:
    """Insert, settle with kc = 0 and 10x damping, cut the rough walls, keep exactly N mobile
    particles; returns the packing state (t = 0) with the contact history."""
    rng = np.random.default_rng(cfg["seed"])
    n_mobile = cfg["n_particles"] if cfg["fill_height"] <= 0 else n_from_height(cfg)
    # Wall-particle estimate: one layer on the bottom and on both cylinders up to ~1.4 H.
    a = cfg["mean_radius"]
    theta = math.radians(cfg["wedge"])
    h_est = n_mobile * mean_particle_volume(cfg) / (0.6 * wedge_area(cfg))
    wall_area = wedge_area(cfg) + theta * (cfg["r_inner"] + cfg["r_outer"]) * 1.4 * h_est
    n_wall_est = int(wall_area / (math.pi * a * a) * 0.9)
    n_total = int(1.25 * (n_mobile + n_wall_est)) + 50
    pos, rad = insert_particles(cfg, n_total, rng)
    kill_point("insertion")
    scene = build_scene(ye, cfg, 0.0, damping_factor=10.0)
    scene.add_spheres(pos, rad, material=0, kind="free")
    dt_settle = min(5 * sim_dt(ye, scene, cfg), scene.critical_dt(1.0 / 10))
    scene.dt = dt_settle
    scene.engines = standard_engines(ye, scene, cfg, damping=0.2)
    log(f"settling {n_total} particles (N = {n_mobile} mobile wanted), dt = {dt_settle:.3g} s")
    chunk = max(1, int(round(0.01 / dt_settle)))
    t0 = time.time()
    last_line = t0
    ratio = INF
    # The shear run that follows: its steps and particle count, for the run's ETA.
    shear_steps = int(round(cfg["t_end"] / (cfg["dt"] if cfg["dt"] > 0 else dt_settle / 5)))
    shear_particles = n_mobile + n_wall_est
    while scene.time < cfg["settle_max_time"]:
        scene.run(chunk)
        kill_point("settling")
        ekin, eel = scene.kinetic_energy(), scene.elastic_energy()
        ratio = ekin / eel if eel > 0 else INF
        if scene.time > 0.1 and ratio < cfg["settle_ratio"]:
            break
        now = time.time()
        if now - last_line >= PROGRESS_SECONDS:
            last_line = now
            rate = scene.step / max(now - t0, 1e-9)  # settling steps per second so far
            settle_left = (cfg["settle_max_time"] - scene.time) / dt_settle / rate
            shear_left = shear_steps * shear_particles / (rate * n_total)
            getattr(log, "progress", log)(
                f"settling: t = {scene.time:.3g} s of at most {cfg['settle_max_time']:g} s, E_kin/E_el = "
                f"{ratio:.3g} (done below {cfg['settle_ratio']:g}), wall {now - t0:.0f} s, {rate:.0f} steps/s | "
                f"ETA settling <= {settle_left:.0f} s, run ~ {settle_left + shear_left:.0f} s")
    log(f"settled: t = {scene.time:.3f} s, E_kin/E_el = {ratio:.3g}, wall {time.time() - t0:.1f} s")

    state = scene.get_state()
    kill_point("wall_cut")
    P, R = state["position"], state["radius"]
    r = np.hypot(P[:, 0], P[:, 1])
    # Rough walls: every particle that (nearly) touches a cylinder becomes a wall particle; the
    # bottom takes the particles with centres below a_i + 1.2 <a> (about 2.2 a thick, like
    # MercuryDPM's mold), so that no mobile particle can sink through the layer to the smooth floor
    # and be crushed there by the rotating ring.
    reach = R + 0.5 * a
    bottom = P[:, 2] < R + 1.2 * a
    inner = r - cfg["r_inner"] < reach
    outer = cfg["r_outer"] - r < reach
    # Bottom particles that straddle the split are moved radially to the side of their centre until
    # they touch the cylinder r = R_s: a static and a rotating wall particle then never overlap
    # each other, and the two halves close the split without a slot, so that no mobile particle
    # reaches the floor there and is scissored between the halves (wall particles do not interact,
    # so the moved ones may overlap their wall neighbours). Mobile particles they would overlap are
    # dropped before the N mobile particles are chosen.
    R_s = cfg["r_split"]
    straddle = bottom & (np.abs(r - R_s) < R)
    if straddle.any():
        r_new = np.where(r[straddle] < R_s, R_s - R[straddle], R_s + R[straddle])
        P[straddle, :2] *= (r_new / r[straddle])[:, None]
        r = np.hypot(P[:, 0], P[:, 1])
    high = split_zone_high(P, bottom, cfg)  # high bottom particles at the split (see there)
    bottom &= ~high
    wall = bottom | inner | outer
    # (a moved straddler overlaps its wall neighbours: it cannot become mobile, it is removed)
    drop = (split_zone_drop(P, R, high, cfg) | (high & straddle)) & ~wall
    rotating = (bottom & (r > R_s)) | outer
    moved = P[straddle]
    clash = drop.copy()
    for x, rad in zip(moved, R[straddle]):
        clash |= np.linalg.norm(P - x, axis=1) < rad + R
    mobile_idx = np.flatnonzero(~wall & ~clash)
    if len(mobile_idx) < n_mobile:
        raise RuntimeError(f"settling left only {len(mobile_idx)} mobile particles, {n_mobile} wanted; "
                           "increase the insertion surplus")
    # Keep the N lowest mobile particles (surplus removed from the top).
    mobile_sorted = mobile_idx[np.argsort(P[mobile_idx, 2], kind="stable")]
    keep = wall.copy()
    keep[mobile_sorted[:n_mobile]] = True
    state = subset_state(state, keep)
    kinds = np.where(wall[keep], np.where(rotating[keep], 2, 1), 0).astype(np.uint8)
    state["kind"] = kinds
    state["kin_omega"] = np.where(kinds == KIND_ROTATING_WALL, omega_drive(cfg), 0.0)
    state["kin_origin"] = state["position"].copy()
    state["velocity"][kinds != KIND_MOBILE] = 0.0
    state["angular_velocity"][kinds != KIND_MOBILE] = 0.0
    state["velocity"][kinds == KIND_MOBILE] = 0.0  # start the shear from rest
    state["angular_velocity"][kinds == KIND_MOBILE] = 0.0
    state["wrap"] = np.zeros_like(state["wrap"])
    state["time"] = 0.0
    state["step"] = 0
    mob = kinds == KIND_MOBILE
    H = surface_height(state["position"][mob], state["radius"][mob], cfg)
    counts = dict(mobile=int(mob.sum()), static_wall=int((kinds == KIND_STATIC_WALL).sum()),
                  rotating_wall=int((kinds == KIND_ROTATING_WALL).sum()))
    log(f"packing: {counts}, fill height H = {H * 1e3:.2f} mm")
    state["fill_height"] = H
    # Thickness of the rough layers (for the analysis: bins inside them are not bulk material).
    Pk, Rk = state["position"], state["radius"]
    rk = np.hypot(Pk[:, 0], Pk[:, 1])
    bot = (kinds != KIND_MOBILE) & (Pk[:, 2] < Rk + 1.2 * a)
    state["bottom_layer_height"] = float(np.max(Pk[bot, 2] + Rk[bot])) if bot.any() else 0.0
    cyl = (kinds != KIND_MOBILE) & ~bot
    inner_t = rk[cyl & (rk < cfg["r_split"])] + Rk[cyl & (rk < cfg["r_split"])] - cfg["r_inner"]
    outer_t = cfg["r_outer"] - (rk[cyl & (rk > cfg["r_split"])] - Rk[cyl & (rk > cfg["r_split"])])
    state["wall_layer_thickness"] = float(max(inner_t.max() if inner_t.size else 0.0,
                                              outer_t.max() if outer_t.size else 0.0))
    log(f"rough layers: bottom up to z = {state['bottom_layer_height'] * 1e3:.2f} mm, cylinders "
        f"{state['wall_layer_thickness'] * 1e3:.2f} mm thick")
    return state


def subset_state(state: dict, keep: np.ndarray) -> dict:
    """The state restricted to particles `keep`, ids renumbered (monotone), history filtered."""
    new_id = np.cumsum(keep) - 1
    out = dict(state)
    for k in ("position", "velocity", "angular_velocity", "kin_origin", "radius", "material", "kind",
              "kin_omega", "wrap"):
        out[k] = state[k][keep]
    hi, hj = state["history_id_i"], state["history_id_j"]
    ok = keep[hi] & np.where(hj >= 0, keep[np.maximum(hj, 0)], True)
    for k in list(state):
        if k.startswith("history_"):
            out[k] = state[k][ok]
    out["history_id_i"] = new_id[hi[ok]]
    out["history_id_j"] = np.where(hj[ok] >= 0, new_id[np.maximum(hj[ok], 0)], hj[ok])
    return out


def sim_dt(ye, scene, cfg: dict) -> float:
    return cfg["dt"] if cfg["dt"] > 0 else scene.critical_dt(1.0 / 50)


# ------------------------------------------------------------------------------------------------
# The shear run
# ------------------------------------------------------------------------------------------------
def make_averager(ye, cfg: dict, steps_per_snapshot: int, fill_height: float, stress_forces: str = "normal"):
    """The run's ToroidalAverager: grid Δr = Δz = ⟨a⟩ from R_i to R_o and up to 1.3 H; contact
    stress from the normal forces (the paper) or, with stress_forces="full", the total forces."""
    w = cfg["cg_width"] if cfg["cg_width"] > 0 else cfg["mean_radius"]
    dr = cfg["mean_radius"]
    r_min, r_max = cfg["r_inner"], cfg["r_outer"]
    nr = max(3, int(round((r_max - r_min) / dr)) + 1)
    z_max = max(1.3 * fill_height, 10 * cfg["mean_radius"])
    nz = max(3, int(round(z_max / dr)) + 1)
    return ye.ToroidalAverager(r_min=r_min, r_max=r_max, nr=nr, z_min=0.0, z_max=z_max, nz=nz, width=w,
                               kernel=cfg["cg_kernel"], wedge=math.radians(cfg["wedge"]),
                               t_start=cfg["t_avg_start"], t_end=cfg["t_end"] + 1e-9,
                               every_steps=steps_per_snapshot, stress_forces=stress_forces)


def sensitivity_variants(cfg: dict) -> dict:
    """The extra averagers of the sensitivity checks: name → configuration overrides.
    Each sees the same run; only the coarse-graining width or the averaging window differs."""
    if not cfg.get("sensitivity", 0):
        return {}
    w = cfg["cg_width"] if cfg["cg_width"] > 0 else cfg["mean_radius"]
    # The halves split between two snapshots, so that every snapshot lands in exactly one half.
    mid = 0.5 * (cfg["t_avg_start"] + cfg["t_end"]) - 0.5 * cfg["avg_interval"]
    return {"w0.5": dict(cg_width=0.5 * w), "w2": dict(cg_width=2.0 * w),
            "first_half": dict(t_end=mid), "second_half": dict(t_avg_start=mid)}


def averaging_meta(cfg, averager):
    w = cfg["cg_width"] if cfg["cg_width"] > 0 else cfg["mean_radius"]
    return dict(kernel=cfg["cg_kernel"], width=w, dr=cfg["mean_radius"], dz=cfg["mean_radius"],
                every_steps=int(averager.every_steps))


def run_config_json(cfg: dict, kc_ratio: float, extra: dict) -> dict:
    """config.json in the documented form (docs/RUN_DIRECTORY.md) plus the flat parameters."""
    mat = dict(density=cfg["density"], loading_stiffness=cfg["k1"], unloading_stiffness_max=cfg["kp"],
               adhesion_stiffness=kc_ratio * cfg["kp"], plasticity_depth=cfg["phi_f"],
               tangential_stiffness=cfg["kt"], static_friction=cfg["friction"],
               dynamic_friction=cfg["friction"], normal_viscosity=cfg["gamma_n"],
               tangential_viscosity=cfg["gamma_t"], coulomb_reference=cfg["coulomb_reference"])
    if cfg.get("normal_model", "hysteretic") == "linear":
        mat = dict(model="linear", density=cfg["density"], normal_stiffness=cfg["kp"],
                   normal_viscosity=cfg["gamma_n"], tangential_stiffness=cfg["kt"], static_friction=cfg["friction"],
                   dynamic_friction=cfg["friction"], tangential_viscosity=cfg["gamma_t"])
    geom = dict(r_inner=cfg["r_inner"], r_split=cfg["r_split"], r_outer=cfg["r_outer"], wedge_deg=cfg["wedge"],
                wall_layer="one layer of fixed particles cut from the settled packing (centres within a_i + <a>/2 of a backing wall)",
                wall_layer_thickness=float(extra.get("wall_layer_thickness", 0.0)),
                bottom_layer_height=float(extra.get("bottom_layer_height", 0.0)),
                floor_height=shear_floor_height(cfg))
    out = dict(host="yade_ext", preset=cfg["preset"], kc_ratio=kc_ratio, material=mat, geometry=geom,
               mean_radius=cfg["mean_radius"], f_rotation=cfg["f_rotation"], omega_drive=omega_drive(cfg),
               dt=cfg["dt"], t_end=cfg["t_end"], t_avg_start=cfg["t_avg_start"], parameters=dict(cfg))
    out["parameters"]["kc_ratio"] = kc_ratio
    out.update(extra)
    return out


def floor_contact_stats(scene) -> dict:
    """Contacts of mobile particles with the smooth floor (wall 0, raised to z_f under the rough
    bottom; docs/RUN_DIRECTORY.md): how many, and the share of the mobile particles' weight that
    they carry (vertical force on the floor / sum m g). Both are 0 while the rough bottom holds
    the granulate; a particle that fell through it shows up here long before it could sink."""
    c = scene.contacts()
    on_floor = c["id_j"] == -1  # id_j = -1 - wall index; the floor is wall 0
    mob = scene.kinds == KIND_MOBILE
    weight = float(np.sum(scene.masses[mob])) * float(np.linalg.norm(scene.gravity))
    f_z = float(np.sum(c["force"][on_floor, 2])) if on_floor.any() else 0.0
    return dict(floor_contacts=int(np.count_nonzero(on_floor)),
                floor_force_share=f_z / weight if weight > 0 else 0.0)


ENERGY_FILE = "energy.csv"
ENERGY_HEADER = ("time_s,kinetic_J,elastic_J,potential_J,drive_power_W,contacts,floor_contacts,"
                 "floor_force_share")


class Run:
    """One shear run in a run directory: start from a packing or resume from a checkpoint."""

    def __init__(self, ye, cfg: dict, kc_ratio: float, out: Path, log, quiet: bool = False):
        self.ye, self.cfg, self.kc, self.out, self.log, self.quiet = ye, cfg, kc_ratio, Path(out), log, quiet

    def setup(self, state: dict, averager_state: dict | None = None, resuming: bool = False,
              sensitivity_state: dict | None = None):
        ye, cfg = self.ye, self.cfg
        scene = build_scene(ye, cfg, self.kc, floor_z=shear_floor_height(cfg))
        scene.set_state(state)
        scene.dt = sim_dt(ye, scene, cfg)
        self.fill_height = float(state.get("fill_height", 0.0))
        every = max(1, int(round(cfg["avg_interval"] / scene.dt)))
        self.averager = make_averager(ye, cfg, every, self.fill_height)
        if averager_state is not None:
            self.averager.set_state(averager_state)
        # Sensitivity averagers: same snapshots, other width or window (written to sensitivity/).
        self.variants = {}
        for name, over in sensitivity_variants(cfg).items():
            vcfg = dict(cfg, **over)
            av = make_averager(ye, vcfg, every, self.fill_height)
            key = f"sensitivity__{name}__"
            if averager_state is not None and sensitivity_state is not None:
                av.set_state({k[len(key):]: v for k, v in sensitivity_state.items() if k.startswith(key)})
            self.variants[name] = (vcfg, av)
        engines = standard_engines(ye, scene, cfg) + [self.averager] + [av for _, av in self.variants.values()]
        if cfg["vtk_interval"] > 0:
            vtk_every = max(1, int(round(cfg["vtk_interval"] / scene.dt)))
            engines.append(ye.VTKRecorder(str(self.out / "vtk"), every_steps=vtk_every, append=resuming))
        scene.engines = engines
        scene.check()
        self.scene = scene

    def save_checkpoint(self):
        ck = self.out / "checkpoint"
        ck.mkdir(exist_ok=True)
        state = self.scene.get_state()
        state = {k: np.asarray(v) for k, v in state.items()}
        state["checkpoint_version"] = np.array(CHECKPOINT_VERSION)
        state["fill_height"] = np.array(self.fill_height)
        state["phi_start"] = self.phi_start
        state["t_phi_start"] = np.array(self.t_phi_start)
        state["wall_time_s"] = np.array(self.wall_time)
        state["cpu_time_s"] = np.array(self.cpu_time)
        state["cpu_time_from_step"] = np.array(self.cpu_from_step)
        for k, v in self.averager.get_state().items():
            state["averager__" + k] = np.asarray(v)
        for name, (_, av) in self.variants.items():
            for k, v in av.get_state().items():
                state[f"sensitivity__{name}__{k}"] = np.asarray(v)
        self.record_energy()  # before the state: a run killed between the two writes it again
        atomic_npz(ck / "state.npz", state)
        # The same state for an uninterrupted run: the next step rebuilds the neighbour list, as
        # after a restart (bitwise-identical continuation).
        self.scene.force_rebuild = True
        self.write_fields()

    def record_energy(self):
        """One row of energy.csv at this checkpoint (docs/RUN_DIRECTORY.md): kinetic, elastic and
        gravitational energy of the mobile particles and the power the driven wall particles put in,
        P = -sum(F.v + T.w) over them (the force on a wall particle is the granulate's reaction).
        Rows at or after this time (written by a process stopped after them) are replaced."""
        scene, path = self.scene, self.out / ENERGY_FILE
        t = float(scene.time)
        rows = []
        if path.is_file():
            rows = [line for line in path.read_text().splitlines()[1:]
                    if line and float(line.split(",")[0]) < t - 0.5 * scene.dt]
        kinds, mass = scene.kinds, scene.masses
        mob = kinds == KIND_MOBILE
        g = float(np.linalg.norm(scene.gravity))
        e_pot = float(np.sum(mass[mob] * g * scene.positions[mob, 2]))
        moving = kinds == KIND_ROTATING_WALL
        power = -float(np.sum(scene.forces[moving] * scene.velocities[moving])
                       + np.sum(scene.torques[moving] * scene.angular_velocities[moving]))
        floor = floor_contact_stats(scene)
        rows.append(f"{t:.9g},{scene.kinetic_energy():.9g},{scene.elastic_energy():.9g},{e_pot:.9g},"
                    f"{power:.9g},{int(scene.contact_count())},{floor['floor_contacts']},"
                    f"{floor['floor_force_share']:.9g}")
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(ENERGY_HEADER + "\n" + "\n".join(rows) + "\n")
        tmp.replace(path)

    def last_floor_stats(self) -> dict:
        """The floor contacts at t_end: the last row of energy.csv, written by the checkpoint at t_end
        (a run resumed from that checkpoint has evaluated no forces of its own before it finishes)."""
        path = self.out / ENERGY_FILE
        rows = path.read_text().splitlines()[1:] if path.is_file() else []
        if not rows or abs(float(rows[-1].split(",")[0]) - float(self.scene.time)) > 0.5 * self.scene.dt:
            return floor_contact_stats(self.scene)
        cols = dict(zip(ENERGY_HEADER.split(","), rows[-1].split(",")))
        return dict(floor_contacts=int(cols["floor_contacts"]), floor_force_share=float(cols["floor_force_share"]))

    def write_fields(self):
        if self.averager.n_snapshots > 0:
            fields = self.averager.fields()
            atomic_npz(self.out / "fields.npz", {k: np.asarray(v) for k, v in fields.items()})
            kill_point("fields_write")
            self.averager.write_vts(str(self.out / "fields.vts"))
        for name, (vcfg, av) in self.variants.items():
            if av.n_snapshots == 0:
                continue
            d = self.out / "sensitivity" / name
            d.mkdir(parents=True, exist_ok=True)
            # A run directory of its own (docs/RUN_DIRECTORY.md): python3 -m analysis DIR reads it.
            # Written once: only the averaged fields change from one checkpoint to the next.
            main_cfg = self.out / "config.json"
            if main_cfg.is_file() and not (d / "config.json").is_file():
                c = json.loads(main_cfg.read_text())
                c.update(t_end=vcfg["t_end"], t_avg_start=vcfg["t_avg_start"],
                         averaging=averaging_meta(vcfg, av), sensitivity_of=str(self.out.name),
                         sensitivity_variant=name)
                atomic_json(d / "config.json", c)
            atomic_npz(d / "fields.npz", {k: np.asarray(v) for k, v in av.fields().items()})

    def run(self, phi_start=None, t_phi_start=0.0, wall_time=0.0, cpu_time=None, cpu_from_step=None):
        """Runs to t_end. wall_time: seconds already spent (a resumed run), pauses included;
        cpu_time: the process's CPU seconds (all threads) already spent since step cpu_from_step,
        which a stopped (SIGSTOP) process does not accrue; None: counted from the current step on
        (a run resumed from a checkpoint that did not record it)."""
        scene, cfg = self.scene, self.cfg
        n_end = int(round(cfg["t_end"] / scene.dt))
        ck_every = max(1, int(round(cfg["checkpoint_interval"] / scene.dt)))
        n_avg_start = int(round(cfg["t_avg_start"] / scene.dt))
        self.phi_start = phi_start if phi_start is not None else np.zeros(len(scene))
        self.t_phi_start = t_phi_start
        self.wall_time = wall_time
        self.cpu_time = 0.0 if cpu_time is None else cpu_time
        self.cpu_from_step = int(scene.step) if cpu_time is None else int(cpu_from_step)
        progress = 0 if self.quiet else max(1, ck_every // 4)
        while scene.step < n_end:
            # Chunk boundaries: checkpoints and the start of the averaging window.
            nxt = min(n_end, (scene.step // ck_every + 1) * ck_every)
            if scene.step < n_avg_start < nxt:
                nxt = n_avg_start
            t0, c0 = time.time(), time.process_time()
            scene.run(nxt - scene.step, progress_every=progress, progress_end_step=n_end, progress_label="shear")
            self.wall_time += time.time() - t0
            self.cpu_time += time.process_time() - c0
            self.log_thread_decisions()
            kill_point("shear")
            if scene.step == n_avg_start:
                self.phi_start = scene.phi_unwrapped
                self.t_phi_start = scene.time
            if scene.step % ck_every == 0 or scene.step == n_end:
                self.save_checkpoint()
                self.log(f"checkpoint t = {scene.time:.4g} s (step {scene.step}), wall {self.wall_time:.1f} s")
        self.finish()

    def log_thread_decisions(self):
        """The thread governor's switches since the last call (threads = 0: chosen at run time)."""
        for line in self.scene.pop_thread_log():
            self.log(f"threads: {line}")

    def finish(self):
        scene, cfg = self.scene, self.cfg
        self.write_fields()
        kinds = scene.kinds
        pos = scene.positions
        phi = scene.phi_unwrapped
        span = max(scene.time - self.t_phi_start, 1e-30)
        r = np.hypot(pos[:, 0], pos[:, 1])
        disp = r * (phi - self.phi_start) / span
        atomic_npz(self.out / "particles.npz", dict(
            id=scene.ids, position=pos, velocity=scene.velocities, angular_velocity=scene.angular_velocities,
            radius=scene.radii, mass=scene.masses, kind=kinds, displacement_per_second=disp))
        kill_point("finish")
        n_all = len(scene)
        mob = kinds == KIND_MOBILE
        H = surface_height(pos[mob], scene.radii[mob], cfg)
        floor = self.last_floor_stats()
        if floor["floor_contacts"]:
            self.log(f"note: {floor['floor_contacts']} mobile particle(s) touch the smooth floor under the rough "
                     f"bottom, carrying {100 * floor['floor_force_share']:.3g} % of the weight")
        stats = dict(host="yade_ext", n_particles=int(mob.sum()), n_wall_particles=int((~mob).sum()),
                     **floor,
                     steps=int(scene.step), wall_time_s=self.wall_time,
                     cpu_time_s=self.cpu_time, cpu_time_from_step=self.cpu_from_step,
                     particle_steps_per_s=n_all * scene.step / max(self.wall_time, 1e-9),
                     threads=int(cfg["threads"]), fill_height=H, fill_height_settled=self.fill_height,
                     dt=scene.dt, t_end=scene.time, n_snapshots=int(self.averager.n_snapshots),
                     engine_seconds=scene.engine_seconds(), n_rebuilds=int(scene.n_rebuilds))
        atomic_json(self.out / "run_stats.json", stats)
        for name in self.variants:  # the same run seen by the sensitivity averagers
            if (self.out / "sensitivity" / name).is_dir():
                atomic_json(self.out / "sensitivity" / name / "run_stats.json", stats)
        self.log(f"done: {stats['steps']} steps, {stats['wall_time_s']:.1f} s, "
                 f"{stats['particle_steps_per_s']:.3g} particle-steps/s, H = {H * 1e3:.2f} mm")


def import_engine():
    try:
        import yade_ext as ye
    except ImportError as e:  # pragma: no cover - message for users without a build
        raise SystemExit(f"error: cannot import yade_ext ({e}); build first with ./run.sh or ./test.sh")
    return ye


def make_logger(path: Path | None, quiet: bool, prefix: str = "split_bottom"):
    def log(msg):
        line = f"[{prefix}] {msg}"
        if not quiet:
            print(line, flush=True)
        if path is not None:
            with open(path, "a") as f:
                f.write(line + "\n")

    def progress(msg):  # progress lines go to the terminal only, not to log.txt
        if not quiet:
            print(f"[{prefix}] {msg}", flush=True)
    log.progress = progress
    return log


def write_preliminary_config(run_dir: Path, cfg: dict, kc: float) -> None:
    """config.json before the first step (the resolved parameters, status "preparing"), so that a
    run killed while its packing is made is a run directory that ``--resume`` restarts. start_run
    replaces it with the complete one (averaging, rough-layer sizes) once the packing exists."""
    run_dir.mkdir(parents=True, exist_ok=True)
    if not (run_dir / "config.json").is_file():
        atomic_json(run_dir / "config.json", run_config_json(cfg, kc, dict(status="preparing")))


def clear_previous_run(run_dir: Path, log) -> None:
    """A run started afresh into a directory that held one: its config.json, checkpoint and
    run_stats.json go (a later --resume must continue this run, not the old one); its settled
    packing.npz stays and is reused if it matches."""
    old = [p for p in (run_dir / "config.json", run_dir / "run_stats.json") if p.is_file()]
    if old or (run_dir / "checkpoint").is_dir():
        log(f"{run_dir} held an earlier run: its config.json, run_stats.json and checkpoint/ are replaced")
    for p in old:
        p.unlink()
    if (run_dir / "checkpoint").is_dir():
        shutil.rmtree(run_dir / "checkpoint")


def remove_stale_temporaries(run_dir: Path) -> None:
    """Temporary files of atomic writes that a killed process left behind (never read)."""
    for d in (run_dir, run_dir / "checkpoint"):
        if d.is_dir():
            for tmp in d.glob(".*.tmp"):
                tmp.unlink(missing_ok=True)


def start_run(ye, cfg, kc, run_dir: Path, packing: dict, quiet: bool):
    run_dir.mkdir(parents=True, exist_ok=True)
    log = make_logger(run_dir / "log.txt", quiet)
    r = Run(ye, cfg, kc, run_dir, log, quiet)
    r.setup(dict(packing))
    atomic_json(run_dir / "config.json", run_config_json(cfg, kc, dict(
        averaging=averaging_meta(cfg, r.averager), fill_height_settled=r.fill_height,
        wall_layer_thickness=float(packing.get("wall_layer_thickness", 0.0)),
        bottom_layer_height=float(packing.get("bottom_layer_height", 0.0)))))
    log(f"shear run kc/kp = {kc} into {run_dir}: {len(r.scene)} particles, dt = {r.scene.dt:g} s, "
        f"{int(round(cfg['t_end'] / r.scene.dt))} steps")
    r.run()
    return run_dir


def split_checkpoint_state(st: dict) -> tuple[dict, dict, dict]:
    """A checkpoint's arrays → (scene state with its scalars converted, averager state, sensitivity
    averagers' state). KeyError/TypeError/ValueError where the checkpoint is incomplete."""
    averager_state = {k[len("averager__"):]: v for k, v in st.items() if k.startswith("averager__")}
    sensitivity_state = {k: v for k, v in st.items() if k.startswith("sensitivity__")}
    scene_state = {k: v for k, v in st.items() if not k.startswith(("averager__", "sensitivity__"))}
    for k in ("time", "dt", "wedge"):
        scene_state[k] = float(scene_state[k])
    scene_state["step"] = int(scene_state["step"])
    scene_state["state_version"] = int(scene_state["state_version"])
    return scene_state, averager_state, sensitivity_state


def resume_run(ye, run_dir: Path, quiet: bool, overrides: dict | None = None):
    """Continue the run in run_dir from its last checkpoint; a run killed before its first
    checkpoint starts again from the beginning (its packing reused if it was finished), a finished
    run is left as it is."""
    run_dir = Path(run_dir)
    cfg_path, ck = run_dir / "config.json", run_dir / "checkpoint" / "state.npz"
    if not cfg_path.is_file():
        raise ConfigError(f"--resume {run_dir}: no config.json there (not a run directory: a run writes it "
                          "before its first step, so none was started here; start one with --out)")
    if (run_dir / "checkpoint").exists() and not (run_dir / "checkpoint").is_dir():
        raise ConfigError(f"--resume {run_dir}: checkpoint/state.npz is unreadable (checkpoint is not a directory)")
    if (run_dir / "checkpoint").is_dir() and not ck.is_file() and any((run_dir / "checkpoint").iterdir()) \
            and not all(p.name.endswith(".tmp") for p in (run_dir / "checkpoint").iterdir()):
        raise ConfigError(f"--resume {run_dir}: checkpoint/ holds no checkpoint/state.npz but other files; "
                          "move them away or start the run again with --out")
    try:
        saved = json.loads(cfg_path.read_text())
        cfg = dict(saved["parameters"])
        cfg.setdefault("normal_model", "hysteretic")  # a run from before the parameter existed
        kc = saved["kc_ratio"]
        if isinstance(kc, bool) or not isinstance(kc, (int, float)):
            raise TypeError(f"kc_ratio = {kc!r} is not a number")
        kc = float(kc)
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as e:
        raise ConfigError(f"--resume {run_dir}: config.json is unreadable or incomplete "
                          f"({type(e).__name__}: {e})")
    if overrides:
        cfg.update({k: v for k, v in overrides.items() if v is not None and k == "threads"})
    validate(cfg)
    log = make_logger(run_dir / "log.txt", quiet)
    if run_is_finished(run_dir):
        log(f"--resume {run_dir}: the run is finished (run_stats.json); nothing to do")
        return run_dir
    remove_stale_temporaries(run_dir)
    if not ck.is_file():
        sweep_dir = run_dir.parent if (run_dir.parent / SWEEP_FILE).is_file() else run_dir
        log(f"--resume {run_dir}: no checkpoint yet (stopped before the first one); starting the run again "
            "from the beginning")
        packing = packing_for(ye, cfg, sweep_dir, log)
        start_run(ye, cfg, kc, run_dir, packing, quiet)
        return run_dir
    try:
        st = load_npz(ck)
    except Exception as e:  # noqa: BLE001 - corrupted or foreign file
        raise ConfigError(f"--resume {run_dir}: checkpoint/state.npz is unreadable ({e})")
    try:
        version = int(st.get("checkpoint_version", -1))
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{ck}: checkpoint_version is unreadable ({e})")
    if version != CHECKPOINT_VERSION:
        raise ConfigError(f"checkpoint version {version} in {ck} is not supported: this build reads version "
                          f"{CHECKPOINT_VERSION}; rerun from the start")
    try:
        scene_state, averager_state, sensitivity_state = split_checkpoint_state(st)
        phi_start, t_phi_start = st["phi_start"], float(st["t_phi_start"])
        wall_time = float(st["wall_time_s"])
        # CPU time: a checkpoint that does not store cpu_time_s (written before it was recorded)
        # counts it from this resumption (cpu_time_from_step says from where).
        cpu_time = float(st["cpu_time_s"]) if "cpu_time_s" in st else None
        cpu_from_step = int(st["cpu_time_from_step"]) if "cpu_time_from_step" in st else None
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"{ck}: checkpoint is incomplete or corrupted ({type(e).__name__}: {e})")
    r = Run(ye, cfg, kc, run_dir, log, quiet)
    r.setup(scene_state, averager_state, resuming=True, sensitivity_state=sensitivity_state)
    r.scene.dt = float(scene_state["dt"])
    log(f"resumed at t = {r.scene.time:.4g} s (step {r.scene.step})")
    r.run(phi_start=phi_start, t_phi_start=t_phi_start, wall_time=wall_time, cpu_time=cpu_time,
          cpu_from_step=cpu_from_step)
    return run_dir


SWEEP_FILE = "sweep.json"


def sweep_run_dir(out: Path, kc: float) -> Path:
    return out / f"kc_{kc:g}"


def read_sweep_json(out: Path, flag: str) -> tuple[dict, list]:
    """(parameters, kc/kp values) of sweep directory `out`; ConfigError naming `flag` if unreadable."""
    try:
        saved = json.loads((out / SWEEP_FILE).read_text())
        cfg, ratios = dict(saved["parameters"]), [float(k) for k in saved["kc_ratios"]]
        if not ratios:
            raise ValueError("kc_ratios is empty")
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as e:
        raise ConfigError(f"{flag} {out}: {SWEEP_FILE} is unreadable or incomplete ({type(e).__name__}: {e})")
    return cfg, ratios


def sweep_ratios(out: Path, cfg: dict, ratios: list) -> list:
    """The kc/kp list of sweep directory `out` once `ratios` are added: those already in its
    sweep.json first, then the new ones. Raises ConfigError if `out` holds a sweep with other
    parameters (its runs would not share one packing and one set of constants)."""
    if not (out / SWEEP_FILE).is_file():
        return [float(k) for k in ratios]
    old_cfg, old = read_sweep_json(out, "--out")
    differ = sorted(k for k in set(old_cfg) | set(cfg)
                    if k not in ("threads", "kc_ratio") and old_cfg.get(k) != cfg.get(k))
    if differ:
        raise ConfigError(f"--out {out} holds a sweep with other parameters ({', '.join(differ)}); "
                          "choose another --out")
    return old + [float(k) for k in ratios if float(k) not in old]


def write_sweep_json(out: Path, cfg: dict, ratios: list) -> None:
    """sweep.json: what a sweep directory is to hold (resolved parameters, kc/kp values in order),
    so that ``--resume DIR`` can continue the whole sweep."""
    atomic_json(out / SWEEP_FILE, dict(parameters=cfg, kc_ratios=[float(k) for k in ratios]))


def run_is_finished(run_dir: Path) -> bool:
    return (run_dir / "run_stats.json").is_file()  # written last by Run.finish


def resume_sweep(ye, out: Path, quiet: bool, overrides: dict | None = None) -> None:
    """Continue a sweep: finished runs are kept, a run with a checkpoint is resumed, a run not yet
    started is started from the sweep's settled packing, in the order of sweep.json."""
    cfg, ratios = read_sweep_json(out, "--resume")
    if overrides and overrides.get("threads") is not None:
        cfg["threads"] = overrides["threads"]
    validate(cfg)
    for kc in ratios:
        if not 0 <= kc:
            raise ConfigError(f"--resume {out}: kc_ratios in {SWEEP_FILE} must be >= 0 (got {kc:g})")
    log = make_logger(out / "log.txt", quiet)
    packing = None
    for kc in ratios:
        run_dir = sweep_run_dir(out, kc)
        if run_is_finished(run_dir):
            log(f"sweep: kc/kp = {kc:g} is finished ({run_dir})")
        elif (run_dir / "checkpoint" / "state.npz").is_file():
            log(f"sweep: resuming kc/kp = {kc:g}")
            resume_run(ye, run_dir, quiet, overrides)
        else:
            if packing is None:
                packing = packing_for(ye, cfg, out, log)
            start_run(ye, cfg, kc, run_dir, packing, quiet)


def packing_for(ye, cfg: dict, out: Path, log) -> dict:
    """The settled packing of this configuration: reused from out/packing.npz if it matches."""
    path = out / "packing.npz"
    key = {k: cfg[k] for k in ("kp", "k1", "kt", "phi_f", "friction", "gamma_n", "gamma_t", "density",
                               "n_particles", "fill_height", "mean_radius", "polydispersity", "wedge",
                               "r_inner", "r_split", "r_outer", "f_rotation", "seed", "settle_ratio",
                               "settle_max_time", "coulomb_reference", "dt")}
    if cfg.get("normal_model", "hysteretic") != "hysteretic":  # (the key of earlier packings unchanged)
        key["normal_model"] = cfg["normal_model"]
    key["packing_format"] = PACKING_FORMAT
    key_json = json.dumps(key, sort_keys=True)
    if path.is_file():
        st = load_npz(path)
        if str(st.get("packing_key", "")) == key_json:
            log(f"reusing settled packing {path}")
            return unpack_state(st)
        log(f"{path} was made with other parameters: settling again")
    state = prepare_packing(ye, cfg, out, log)
    arrays = {k: np.asarray(v) for k, v in state.items()}
    arrays["packing_key"] = np.array(key_json)
    atomic_npz(path, arrays)
    return state


def unpack_state(st: dict) -> dict:
    st = {k: v for k, v in st.items() if k != "packing_key"}
    for k in ("time", "dt", "wedge", "fill_height", "wall_layer_thickness", "bottom_layer_height"):
        st[k] = float(st[k])
    st["step"] = int(st["step"])
    st["state_version"] = int(st["state_version"])
    return st


# ------------------------------------------------------------------------------------------------
# Command line
# ------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="split_bottom.py",
        description="Split-bottom ring shear cell (Luding's adhesive hysteretic DEM), one run or a kc sweep. "
                    "Every parameter defaults to the chosen preset's value.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="presets:\n" + "\n".join(
            f"  {k:8s} N = {v['n_particles']}, wedge {v['wedge']:g} deg, f_o = {v['f_rotation']:g}/s, "
            f"t_end = {v['t_end']:g} s, window [{v['t_avg_start']:g}, {v['t_end']:g}] s, dt = {v['dt']:g} s"
            for k, v in PRESETS.items()))
    ap.add_argument("--preset", default="quick", help="smoke | quick | reduced | paper (default quick)")
    ap.add_argument("--out", default=None, help="run directory (default results/<preset>_kc<ratio>)")
    ap.add_argument("--resume", default=None, metavar="DIR", help="continue a stopped run from its last checkpoint")
    ap.add_argument("--kc-ratios", default=None,
                    help="comma-separated kc/kp values: a sweep from one settled packing, one run directory each")
    ap.add_argument("--config", default=None, metavar="FILE",
                    help="JSON file of parameters (names as in config.json 'parameters', e.g. "
                         "{\"kc_ratio\": 0.4}); command-line flags override it")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    for name, unit, typ, rng, doc in PARAMETERS:
        flag = "--" + name.replace("_", "-")
        default_txt = ", ".join(f"{k}: {PRESETS[k][name]}" for k in PRESETS)
        text = f"{doc} [{unit or '-'}], {_describe(PARAM[name])}; presets: {default_txt}"
        ap.add_argument(flag, dest=name, type=str, default=None,
                        help=text.replace("%", "%%"))  # argparse %-formats help strings
    return ap


def parse_overrides(ns) -> dict:
    over = {}
    for name, unit, typ, rng, _ in PARAMETERS:
        v = getattr(ns, name)
        if v is None:
            continue
        try:
            over[name] = typ(v) if typ is not int else int(float(v)) if float(v).is_integer() else float("nan")
        except ValueError:
            raise ConfigError(f"{name} (--{name.replace('_', '-')}) = {v!r} is invalid: must be "
                              f"{'a number ' if typ is not str else ''}{_describe(PARAM[name])}")
        if typ is int and isinstance(over[name], float):
            raise ConfigError(f"{name} (--{name.replace('_', '-')}) = {v!r} is invalid: must be an integer "
                              f"{_describe(PARAM[name])}")
    return over


def read_config_file(path: str, params: dict | None = None) -> dict:
    """Parameters from a JSON file: an object whose keys are parameter names (or a full config.json,
    whose 'parameters' object is used). Unknown keys and wrong types are refused."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as e:
        raise ConfigError(f"--config {path}: cannot read it ({e.strerror or e})")
    except (ValueError, RecursionError) as e:
        raise ConfigError(f"--config {path}: not valid JSON ({type(e).__name__}: {e})")
    if isinstance(data, dict) and isinstance(data.get("parameters"), dict):
        data = data["parameters"]
    if not isinstance(data, dict):
        raise ConfigError(f"--config {path}: must hold a JSON object of parameters")
    params = PARAM if params is None else params  # (simple_shear.py passes its own table)
    allowed = set(params) | {"preset"}
    unknown = sorted(k for k in data if k not in allowed)
    if unknown:
        raise ConfigError(f"--config {path}: unknown parameter(s) {', '.join(map(repr, unknown))}; allowed: "
                          + ", ".join(sorted(allowed)))
    out = {}
    for k, v in data.items():
        if k == "preset":
            out[k] = v
            continue
        typ = params[k][2]
        ok = (isinstance(v, str) if typ is str else
              isinstance(v, (int, float)) and not isinstance(v, bool))
        if not ok:
            raise ConfigError(f"--config {path}: {k} = {v!r} is invalid: must be "
                              f"{'a string' if typ is str else 'a number'} {_describe(params[k])}")
        out[k] = v
    return out


def parse_ratios(text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise ConfigError(f"--kc-ratios = {text!r} is invalid: must be comma-separated numbers >= 0")
    if not vals or any(not math.isfinite(v) or v < 0 for v in vals):
        raise ConfigError(f"--kc-ratios = {text!r} is invalid: must be comma-separated numbers >= 0")
    names = [f"kc_{v:g}" for v in vals]
    if len(set(names)) != len(names):  # two values, one run directory
        raise ConfigError(f"--kc-ratios = {text!r} is invalid: the values must differ (in 6 significant digits)")
    return vals


def drop_preliminary_config(run_dir: Path | None) -> None:
    """After refused input: the config.json that write_preliminary_config wrote goes again (a
    refused run leaves no run directory behind to resume)."""
    if run_dir is None:
        return
    path = Path(run_dir) / "config.json"
    try:
        if json.loads(path.read_text()).get("status") == "preparing":
            path.unlink()
    except (OSError, ValueError, AttributeError):
        pass


def _stop_on_signal(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def stop_on_sigint_and_sigterm() -> None:
    """`kill -INT` and `kill -TERM` stop a run as Ctrl-C does (exit 130, the last checkpoint kept):
    also a run started in the background by a shell, which starts it with SIGINT ignored."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _stop_on_signal)


def main(argv=None) -> int:
    ap = build_parser()
    preliminary = None  # the run directory whose preliminary config.json this call wrote
    ns = ap.parse_args(argv)
    for key, value in vars(ns).items():  # Python 3.11 argparse turns "--flag=--" into []
        if isinstance(value, list):
            ap.error(f"argument --{key.replace('_', '-')}: expected one value, got {value!r}")
    try:
        over = parse_overrides(ns)
        preset = ns.preset
        if ns.config:
            from_file = read_config_file(ns.config)
            if "preset" in from_file and not any(a == "--preset" or a.startswith("--preset=")
                                                 for a in (argv if argv is not None else sys.argv[1:])):
                preset = from_file["preset"]
            from_file.pop("preset", None)
            from_file.update(over)
            over = from_file
        if not isinstance(preset, str):
            raise ConfigError(f"preset = {preset!r} is invalid: must be one of {', '.join(PRESETS)}")
        ye = import_engine()
        if ns.resume:
            extra = sorted(k for k in over if k != "threads")
            given = argv if argv is not None else sys.argv[1:]
            for flag in ("--preset", "--out"):
                if any(a == flag or a.startswith(flag + "=") for a in given):
                    extra.append(flag)
            if extra or ns.kc_ratios is not None or ns.config:
                raise ConfigError("with --resume only --threads (and --quiet) may be given; the run's parameters "
                                  f"come from its config.json (got {', '.join(extra) or '--kc-ratios/--config'})")
            target = Path(ns.resume)
            if (target / SWEEP_FILE).is_file() and not (target / "config.json").is_file():
                resume_sweep(ye, target, ns.quiet, over)
            else:
                resume_run(ye, target, ns.quiet, over)
            return 0
        ratios = parse_ratios(ns.kc_ratios) if ns.kc_ratios is not None else None
        cfg = resolve(preset, over)
        ratios = ratios or [cfg["kc_ratio"]]
        out = Path(ns.out) if ns.out else ROOT / "results" / (
            f"{preset}_sweep" if ns.kc_ratios is not None else f"{preset}_kc{cfg['kc_ratio']:g}")
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out {out} is invalid: exists and is not a directory")
        if ns.kc_ratios is not None:  # a sweep never overwrites a run: it is continued with --resume
            started = [d for d in (sweep_run_dir(out, kc) for kc in ratios)
                       if (d / "checkpoint").exists() or run_is_finished(d)]
            if started:
                raise ConfigError(f"--out {out}: {started[0].name} is already started or finished; continue the "
                                  f"sweep with --resume {out}, or choose another --out")
            all_ratios = sweep_ratios(out, cfg, ratios)
        out.mkdir(parents=True, exist_ok=True)
        log = make_logger(out / "log.txt", ns.quiet)
        if ns.kc_ratios is not None:  # written before the first step: --resume works from here on
            write_sweep_json(out, cfg, all_ratios)
        else:
            clear_previous_run(out, log)  # a fresh run: nothing of an older run in --out is continued
            write_preliminary_config(out, cfg, ratios[0])
            preliminary = out
        packing = packing_for(ye, cfg, out, log)
        if ns.kc_ratios is not None:
            for kc in ratios:
                start_run(ye, cfg, kc, sweep_run_dir(out, kc), packing, ns.quiet)
        else:
            start_run(ye, cfg, ratios[0], out, packing, ns.quiet)
        return 0
    except ConfigError as e:
        drop_preliminary_config(preliminary)
        print(f"split_bottom.py: error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:  # ParameterError from the engine
        drop_preliminary_config(preliminary)
        print(f"split_bottom.py: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        if type(e).__name__ == "BlowUpError":  # the last good checkpoint is kept
            drop_preliminary_config(preliminary)  # blown up while settling: nothing to resume
            print(f"split_bottom.py: run stopped: {e}", file=sys.stderr)
            return 3
        print(f"split_bottom.py: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("split_bottom.py: interrupted; continue with --resume DIR", file=sys.stderr)
        return 130
    except OSError as e:  # disk full, permissions: the last complete checkpoint is kept
        print(f"split_bottom.py: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    stop_on_sigint_and_sigterm()
    sys.exit(main())
