"""Synthetic run directories with known answers, for tests and demonstrations.

:func:`make_synthetic_run` writes config.json, fields.npz, run_stats.json and
particles.npz exactly in the format of docs/RUN_DIRECTORY.md, from closed-form fields:

* volume fraction nu = nu_b erfc((z - H) / (sqrt(2) w)) / 2 (so nu = nu_b / 2 at z = H);
* hydrostatic pressure p(z) = rho_p g int_z^inf nu dz' (closed form with ierfc), isotropic;
* shear stress |tau| = mu p + b p^2 (times 1 + noise, seeded), split between sigma_rphi
  and sigma_zphi;
* omega / Omega_o = 1/2 + 1/2 erf((r - R_c(z)) / W(z)) with
  R_c(z) = R_s - (R_s - R_c_top) (z / H)^1.5 and W(z) = W_bottom + (W_top - W_bottom) z/H;
* strain rate gamma_dot = (r / 2) |grad omega| from the analytic gradient (docs/PHYSICS.md §5).
"""

import json
import math
import os
from dataclasses import dataclass

import numpy as np
from scipy import special

from .rundir import KIND_ROTATING_WALL

G = 9.81


@dataclass
class SyntheticTruth:
    """The parameters a synthetic run was built from (SI)."""

    path: str
    mu: float
    b: float
    fill_height: float
    R_c_top: float
    W_top: float
    W_bottom: float
    r_split: float
    omega_drive: float
    width: float

    def R_c(self, z):
        """Band centre [m] at height z [m]."""
        zz = np.clip(np.asarray(z, dtype=float) / self.fill_height, 0, None)
        return self.r_split - (self.r_split - self.R_c_top) * zz**1.5

    def W(self, z):
        """Band width [m] at height z [m]."""
        return self.W_bottom + (self.W_top - self.W_bottom) * (np.asarray(z, dtype=float) / self.fill_height)


def default_config(
    kc_ratio=0.0, f_rotation=0.01, mean_radius=1.1e-3, host="yade_ext", preset="synthetic", wedge_deg=30.0
):
    """config.json content with the paper's defaults (docs/PHYSICS.md §0.2)."""
    return {
        "host": host,
        "preset": preset,
        "kc_ratio": kc_ratio,
        "material": {
            "density": 2000.0,
            "loading_stiffness": 100.0,
            "unloading_stiffness_max": 500.0,
            "adhesion_stiffness": 500.0 * kc_ratio,
            "plasticity_depth": 0.05,
            "tangential_stiffness": 20.0,
            "static_friction": 0.01,
            "dynamic_friction": 0.01,
            "normal_viscosity": 2e-3,
            "tangential_viscosity": 5e-4,
            "coulomb_reference": "fn_plus_kc",
        },
        "geometry": {"r_inner": 0.01467, "r_split": 0.085, "r_outer": 0.110, "wedge_deg": wedge_deg},
        "mean_radius": mean_radius,
        "f_rotation": f_rotation,
        "dt": 4e-6,
        "t_end": 60.0,
        "t_avg_start": 20.0,
        "averaging": {
            "kernel": "gauss",
            "width": mean_radius,
            "dr": mean_radius,
            "dz": mean_radius,
            "every_steps": 25000,
        },
    }


def _write_json(path, data):
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=2)


def make_synthetic_run(
    path,
    mu=0.15,
    b=0.0,
    fill_height=0.040,
    R_c_top=0.072,
    W_top=0.010,
    W_bottom=0.003,
    kc_ratio=0.0,
    f_rotation=0.01,
    noise=0.01,
    seed=1,
    n_particles=1500,
    host="yade_ext",
    with_particles=True,
    with_run_stats=True,
    run_stats_fill_height=True,
    omit_fields=(),
    nu_bulk=0.6,
    particle_steps_per_s=2.0e6,
):
    """Write a synthetic run directory at ``path`` and return its :class:`SyntheticTruth`.

    Args:
        path: directory to create. mu [1], b [1/Pa]: locus tau = mu p + b p^2.
        fill_height: H [m]; R_c_top, W_top, W_bottom [m]: band (see module docstring).
        kc_ratio, f_rotation [1/s], host: written to config.json.
        noise: relative Gaussian noise on tau [1] (seeded with ``seed``).
        n_particles: mobile particles in particles.npz.
        with_particles / with_run_stats: write those files.
        run_stats_fill_height: include fill_height in run_stats.json.
        omit_fields: fields.npz keys to leave out (bad-input tests).
        nu_bulk: bulk volume fraction [1].
    """
    os.makedirs(path, exist_ok=True)
    cfg = default_config(kc_ratio=kc_ratio, f_rotation=f_rotation, host=host)
    w = cfg["mean_radius"]
    geo = cfg["geometry"]
    rho_p = cfg["material"]["density"]
    omega_drive = 2 * math.pi * f_rotation
    truth = SyntheticTruth(path, mu, b, fill_height, R_c_top, W_top, W_bottom, geo["r_split"], omega_drive, w)
    r = np.arange(geo["r_inner"], geo["r_outer"] + 1e-12, w)
    z = np.arange(0.0, fill_height + 6 * w, w)
    R, Z = np.meshgrid(r, z, indexing="ij")
    u = (Z - fill_height) / (math.sqrt(2) * w)
    nu = nu_bulk * 0.5 * special.erfc(u)
    p = nu_bulk * rho_p * G * (w / math.sqrt(2)) * (np.exp(-u * u) / math.sqrt(math.pi) - u * special.erfc(u))
    rng = np.random.default_rng(seed)
    tau = (mu * p + b * p * p) * (1.0 + noise * rng.standard_normal(p.shape))
    Rc, W = truth.R_c(Z), truth.W(Z)
    xi = (R - Rc) / W
    omega_hat = 0.5 + 0.5 * special.erf(xi)
    omega = omega_drive * omega_hat
    gauss = np.exp(-xi * xi) / (math.sqrt(math.pi) * W)
    dRc = -(geo["r_split"] - R_c_top) * 1.5 * np.sqrt(np.clip(Z, 0, None) / fill_height) / fill_height
    dW = (W_top - W_bottom) / fill_height
    d_r = omega_drive * gauss
    d_z = -omega_drive * gauss * (dRc + xi * dW)
    strain_rate = 0.5 * R * np.hypot(d_r, d_z)
    density = rho_p * nu
    v_phi = omega * R
    zeros = np.zeros_like(p)
    sigma = np.zeros(p.shape + (3, 3))
    for k in range(3):
        sigma[..., k, k] = p
    theta = 0.3
    sigma[..., 0, 1] = sigma[..., 1, 0] = tau * math.cos(theta)
    sigma[..., 2, 1] = sigma[..., 1, 2] = tau * math.sin(theta)
    fields = {
        "r": r,
        "z": z,
        "volume_fraction": nu,
        "density": density,
        "momentum": np.stack([zeros, density * v_phi, zeros], axis=-1),
        "v_r": zeros,
        "v_phi": v_phi,
        "v_z": zeros,
        "omega": omega,
        "strain_rate": strain_rate,
        "sigma": sigma,
        "sigma_contact": sigma,
        "sigma_kinetic": np.zeros_like(sigma),
        "p": p,
        "tau": np.abs(tau),
    }
    for key in ("volume_fraction", "density", "v_phi", "omega", "strain_rate", "p", "tau"):
        fields[key + "_err"] = 0.01 * np.abs(fields[key])
    fields.update(
        t_start=np.array(20.0),
        t_end=np.array(60.0),
        n_snapshots=np.array(400),
        kernel=np.array("gauss"),
        width=np.array(w),
        cutoff=np.array(3 * w),
        wedge_angle=np.array(math.radians(geo["wedge_deg"])),
        stress_forces=np.array("normal"),
        strain_rate_half=np.array(True),
        n_blocks=np.array(4),
    )
    for key in omit_fields:
        fields.pop(key, None)
    _write_json(os.path.join(path, "config.json"), cfg)
    np.savez(os.path.join(path, "fields.npz"), **fields)
    n_wall = 200
    if with_run_stats:
        steps = 15_000_000
        stats = {
            "n_particles": n_particles,
            "n_wall_particles": n_wall,
            "steps": steps,
            "wall_time_s": (n_particles + n_wall) * steps / particle_steps_per_s,
            "particle_steps_per_s": particle_steps_per_s,
            "threads": 2,
            "host": host,
        }
        if run_stats_fill_height:
            stats["fill_height"] = fill_height
        _write_json(os.path.join(path, "run_stats.json"), stats)
    if with_particles:
        wedge = math.radians(geo["wedge_deg"])
        rad = rng.uniform(0.5 * w, 1.5 * w, n_particles + n_wall)
        rp = np.sqrt(rng.uniform(geo["r_inner"] ** 2, geo["r_outer"] ** 2, rad.size))
        ph = rng.uniform(0, wedge, rad.size)
        zp = np.concatenate([rng.uniform(w, fill_height - w, n_particles), np.full(n_wall, -0.5 * w)])
        vphi = rp * omega_drive * (0.5 + 0.5 * special.erf((rp - truth.R_c(zp)) / truth.W(zp)))
        kind = np.concatenate([np.zeros(n_particles, int), np.where(rp[n_particles:] > geo["r_split"], 2, 1)])
        vphi[n_particles:] = np.where(kind[n_particles:] == KIND_ROTATING_WALL, rp[n_particles:] * omega_drive, 0.0)
        pos = np.column_stack([rp * np.cos(ph), rp * np.sin(ph), zp])
        vel = np.column_stack([-vphi * np.sin(ph), vphi * np.cos(ph), np.zeros_like(rp)])
        np.savez(
            os.path.join(path, "particles.npz"),
            id=np.arange(rad.size),
            position=pos,
            velocity=vel,
            angular_velocity=np.zeros_like(pos),
            radius=rad,
            mass=4.0 / 3.0 * math.pi * rad**3 * rho_p,
            kind=kind,
            displacement_per_second=vphi,
        )
    return truth
