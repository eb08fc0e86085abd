"""The cell: material, smooth backing walls, drive, engines and the cell's geometry
(docs/PHYSICS.md §3)."""
from __future__ import annotations

import math

import numpy as np

from .parameters import ConfigError, linear_model_errors


def make_material(ye, cfg: dict, kc_ratio: float, damping_factor: float = 1.0):
    """The material of the configured normal model (the engine picks the contact law from it)."""
    if cfg.get("normal_model", "hysteretic") == "linear":
        errors = linear_model_errors(cfg, kc_ratio)
        if errors:
            raise ConfigError("; ".join(errors))
        return ye.LinearSpringDashpotMat(
            density=cfg["density"],
            normal_stiffness=cfg["kp"],
            normal_viscosity=damping_factor * cfg["gamma_n"],
            tangential_stiffness=cfg["kt"],
            static_friction=cfg["friction"],
            dynamic_friction=cfg["friction"],
            tangential_viscosity=damping_factor * cfg["gamma_t"],
            **noncontact_fields(cfg),
        )
    return ye.HystereticAdhesiveMat(
        density=cfg["density"],
        loading_stiffness=cfg["k1"],
        unloading_stiffness_max=cfg["kp"],
        adhesion_stiffness=kc_ratio * cfg["kp"],
        plasticity_depth=cfg["phi_f"],
        tangential_stiffness=cfg["kt"],
        static_friction=cfg["friction"],
        dynamic_friction=cfg["friction"],
        normal_viscosity=damping_factor * cfg["gamma_n"],
        tangential_viscosity=damping_factor * cfg["gamma_t"],
        coulomb_reference=cfg["coulomb_reference"],
        **noncontact_fields(cfg),
    )


def noncontact_fields(cfg: dict) -> dict:
    """The non-contact adhesion part of the material (off unless configured)."""
    return dict(
        noncontact_adhesion=cfg.get("noncontact_adhesion", 0.0), noncontact_range=cfg.get("noncontact_range", 0.0)
    )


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


def standard_engines(ye, scene, cfg: dict, damping: float = 0.0):
    return [
        ye.ForceResetter(),
        ye.VerletCollider(skin=0.2 * cfg["mean_radius"], sort_every=10),
        ye.InteractionLoop(),
        ye.GravityEngine(),
        ye.NewtonIntegrator(damping=damping),
        ye.KinematicMotion(),
    ]


def wedge_area(cfg: dict) -> float:
    return 0.5 * math.radians(cfg["wedge"]) * (cfg["r_outer"] ** 2 - cfg["r_inner"] ** 2)


def mean_particle_volume(cfg: dict) -> float:
    a, p = cfg["mean_radius"], cfg["polydispersity"]
    lo, hi = (1 - p) * a, (1 + p) * a
    a3 = a**3 if hi == lo else (hi**4 - lo**4) / (4 * (hi - lo))  # <a^3>, uniform radii
    return 4.0 / 3.0 * math.pi * a3


def n_from_height(cfg: dict, packing_fraction: float = 0.6) -> int:
    return int(round(packing_fraction * wedge_area(cfg) * cfg["fill_height"] / mean_particle_volume(cfg)))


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


def sim_dt(ye, scene, cfg: dict) -> float:
    return cfg["dt"] if cfg["dt"] > 0 else scene.critical_dt(1.0 / 50)
