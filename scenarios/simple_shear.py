#!/usr/bin/env python3
"""Homogeneous simple shear of a fully periodic box (the "RVE" element test), Lees–Edwards images.

Purpose
    The material of the split-bottom experiment (the same contact law and flags) in homogeneous
    simple shear: the macroscopic friction μ = |σ_xy|/p and the packing fraction φ at a given
    pressure and inertial number, to compare with the literature and with the split-bottom band.

Geometry and conventions
    A periodic box [0, L_x) × [0, L_y) × [0, L_z); x is the flow, y the gradient and z the vorticity
    direction; the images across the y faces are shifted in x by the accumulated offset and move at
    γ̇ L_y (Lees–Edwards; yade_ext/core/periodic_box.hpp). Stress is compression positive:
    σ = (Σ m v'⊗v' + Σ_contacts f⊗l)/V, v' relative to the mean flow γ̇ (y − L_y/2) e_x; the
    "normal-only" stress keeps the normal contact forces only. σ_xy is reported symmetrised,
    (σ_xy + σ_yx)/2; p = tr σ/3.

Protocol
    random non-overlapping insertion at φ0 → isotropic compression at a prescribed rate (kc = 0,
    Cundall damping 0.2) until p ≥ p0 → mean-stress servo until |p − p0| < 2 % p0 and
    E_kin/E_el < settle_ratio → the material's kc, no Cundall damping → shear at γ̇ with the box
    height servo-controlled to σ_yy = p0 (control = stress; Shi et al., Granular Matter 22:14 (2020))
    or at constant volume (control = volume), until the shear strain `strain`.
    γ̇ from --shear-rate, or from --inertial-number I = γ̇ d / sqrt(p0/ρ), d = 2⟨a⟩.

Outputs (run directory)
    config.json (before the first step), packing.npz (the prepared state), timeseries.csv (one row
    per sample: time averages of σ over the sample interval), summary.json (steady-state means and
    block-averaged standard errors of μ = |⟨σ_xy⟩|/⟨p⟩, μ_yy = |⟨σ_xy⟩|/⟨σ_yy⟩, φ, ... over
    strain ≥ steady_strain), log.txt.

Usage
    /usr/bin/python3 scenarios/simple_shear.py --preset smoke --out results/ss_smoke
    /usr/bin/python3 scenarios/simple_shear.py --preset standard --friction 0 --inertial-number 1e-2 \
        --pressure 100 --out results/ss_mu0_I1e-2
Bad input: one line naming the parameter and its allowed range, exit status 2, nothing written.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, ROOT / "scenarios"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

import numpy as np  # noqa: E402

import split_bottom as sb  # noqa: E402  (material flags, validation, file helpers)

INF = sb.INF
ConfigError = sb.ConfigError
CHECKPOINT_VERSION = 1

# ------------------------------------------------------------------------------------------------
# Parameters. The material (and dt, seed, threads) entries are split_bottom's own, by import: same
# names, units, ranges and validation. The element test adds its own entries in the same format.
# ------------------------------------------------------------------------------------------------
SHARED = (
    "kc_ratio",
    "kp",
    "k1",
    "kt",
    "phi_f",
    "friction",
    "gamma_n",
    "gamma_t",
    "density",
    "mean_radius",
    "polydispersity",
    "coulomb_reference",
    "normal_model",
    "noncontact_adhesion",
    "noncontact_range",
    "dt",
    "seed",
    "threads",
)
OWN = [
    ("n_particles", "1", int, (50, 10_000_000, False, False), "number of particles N"),
    (
        "pressure",
        "Pa",
        float,
        (0, INF, True, False),
        "target p0: mean stress of the preparation, sigma_yy of the shear (control = stress)",
    ),
    (
        "shear_rate",
        "1/s",
        float,
        (0, INF, False, False),
        "shear rate gamma_dot = du_x/dy (0 = from inertial_number; give exactly one of the two)",
    ),
    (
        "inertial_number",
        "1",
        float,
        (0, INF, False, False),
        "I = gamma_dot d / sqrt(p0/rho), d = 2<a> (0 = from shear_rate)",
    ),
    ("strain", "1", float, (0, 1000, True, False), "total shear strain gamma of the shear phase"),
    (
        "steady_strain",
        "1",
        float,
        (0, 1000, False, False),
        "transient cut: steady-state statistics over strain >= this (must be < strain)",
    ),
    (
        "control",
        "",
        str,
        ("stress", "volume"),
        "stress: box height servo-controlled to sigma_yy = p0; volume: constant volume",
    ),
    (
        "servo_rate",
        "1/s",
        float,
        (0, INF, True, False),
        "servo rate r_s: box strain rate per unit relative stress error, eps_dot = r_s (sigma - p0)/p0 "
        "(gain r_s/p0, the same for every contact stiffness)",
    ),
    (
        "compression_rate",
        "1/s",
        float,
        (0, INF, True, False),
        "isotropic compression rate of the preparation until p >= p0 (also the servo's rate limit there)",
    ),
    ("initial_packing_fraction", "1", float, (0, 0.5, True, False), "packing fraction of the random insertion"),
    ("settle_ratio", "1", float, (0, INF, True, False), "preparation ends when E_kin/E_el < this (and p = p0 +- 2 %)"),
    ("prep_max_time", "s", float, (0, INF, True, False), "longest preparation time"),
    ("sample_strain", "1", float, (0, INF, True, False), "shear strain between time-series samples"),
    ("n_blocks", "1", int, (2, 1000, False, False), "blocks for the block-averaged standard errors"),
    (
        "checkpoint_strain",
        "1",
        float,
        (0, INF, False, False),
        "shear strain between checkpoints (checkpoint/state.npz; 0 = none); --resume continues bitwise",
    ),
]
PARAMETERS = [sb.PARAM[k] for k in SHARED] + OWN
PARAM = {p[0]: p for p in PARAMETERS}

PAPER_MATERIAL = {k: sb.PAPER[k] for k in SHARED}
PRESETS = {
    # Tests: a pipeline check in a few seconds (small box, fast shear, short strain).
    "smoke": dict(
        PAPER_MATERIAL,
        dt=5e-6,
        n_particles=150,
        pressure=100.0,
        shear_rate=0.0,
        inertial_number=0.05,
        strain=0.3,
        steady_strain=0.1,
        control="stress",
        servo_rate=0.22,
        compression_rate=5.0,
        initial_packing_fraction=0.3,
        settle_ratio=1e-2,
        prep_max_time=0.5,
        sample_strain=0.005,
        n_blocks=5,
        checkpoint_strain=0.1,
    ),
    # A measurement: 2000 particles, I = 1e-2, strain 2 with the first 0.5 cut; dt = 4e-6 s as the
    # split-bottom quick and reduced presets (t_c/29 of the lightest pair).
    "standard": dict(
        PAPER_MATERIAL,
        dt=4e-6,
        n_particles=2000,
        pressure=100.0,
        shear_rate=0.0,
        inertial_number=0.01,
        strain=2.0,
        steady_strain=0.5,
        control="stress",
        servo_rate=0.22,
        compression_rate=2.0,
        initial_packing_fraction=0.3,
        settle_ratio=1e-2,
        prep_max_time=1.0,
        sample_strain=0.01,
        n_blocks=10,
        checkpoint_strain=0.1,
    ),
}


def validate(cfg: dict) -> None:
    """Raise ConfigError listing every invalid value."""
    # The shared entries through split_bottom's own validate, in a split-bottom configuration whose
    # geometry is scaled to the mean radius (so that only the shared values can be at fault).
    a = cfg.get("mean_radius")
    a = a if isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) and a > 0 else 1e-3
    probe = dict(sb.PRESETS["smoke"], wedge=360.0, r_inner=100 * a, r_split=200 * a, r_outer=300 * a)
    probe.update({k: cfg[k] for k in SHARED if k in cfg})
    errors = [f"{k} is missing" for k in SHARED if k not in cfg]
    try:
        sb.validate(probe)
    except ConfigError as e:
        errors.append(str(e))
    # the element test's own entries, in split_bottom's wording (servo_time instead of servo_rate in
    # a run configured before servo_rate existed)
    legacy = "servo_rate" not in cfg and "servo_time" in cfg
    own = [p for p in OWN if not (legacy and p[0] == "servo_rate")]
    if legacy:
        own.append(("servo_time", "s", float, (0, INF, True, False), "servo relaxation time (before servo_rate)"))
    errors += sb.check_table(cfg, own)
    if not errors:
        if (cfg["shear_rate"] > 0) == (cfg["inertial_number"] > 0):
            errors.append(
                f"shear_rate = {cfg['shear_rate']} and inertial_number = {cfg['inertial_number']} are "
                "invalid: exactly one of them must be > 0"
            )
        if cfg["steady_strain"] >= cfg["strain"]:
            errors.append(f"steady_strain = {cfg['steady_strain']} is invalid: must be < strain = {cfg['strain']}")
        n_samples = (cfg["strain"] - cfg["steady_strain"]) / cfg["sample_strain"]
        if n_samples < cfg["n_blocks"]:
            errors.append(
                f"sample_strain = {cfg['sample_strain']} is invalid: the steady window "
                f"[{cfg['steady_strain']}, {cfg['strain']}] must hold >= n_blocks = {cfg['n_blocks']} samples"
            )
        L_min = box_length(cfg, 0.74)  # densest packing: the smallest box the run can reach
        need = 2 * reach(cfg)
        if L_min <= need:
            n_min = int(math.ceil(cfg["n_particles"] * (need / L_min) ** 3))
            errors.append(
                f"n_particles = {cfg['n_particles']} is invalid: the box must stay wider than "
                f"2 (2 a_max + skin) = {need:g} m; need n_particles >= {n_min}"
            )
    if errors:
        raise ConfigError("; ".join(errors))


def resolve(preset: str, overrides: dict) -> dict:
    if preset not in PRESETS:
        raise ConfigError(f"preset = {preset!r} is invalid: must be one of {', '.join(PRESETS)}")
    cfg = dict(PRESETS[preset])
    cfg.update({k: v for k, v in overrides.items() if v is not None})
    # --shear-rate or --inertial-number given alone replaces the preset's way of setting the rate.
    if overrides.get("shear_rate") is not None and overrides.get("inertial_number") is None:
        cfg["inertial_number"] = 0.0
    if overrides.get("inertial_number") is not None and overrides.get("shear_rate") is None:
        cfg["shear_rate"] = 0.0
    cfg["preset"] = preset
    validate(cfg)
    return cfg


# ------------------------------------------------------------------------------------------------
# Derived quantities
# ------------------------------------------------------------------------------------------------
def skin(cfg: dict) -> float:
    return 0.2 * cfg["mean_radius"]


def reach(cfg: dict) -> float:
    return 2 * cfg["mean_radius"] * (1 + cfg["polydispersity"]) + skin(cfg)


def box_length(cfg: dict, packing_fraction: float) -> float:
    """Edge of a cubic box holding N mean particles at this packing fraction."""
    return (cfg["n_particles"] * sb.mean_particle_volume(cfg) / packing_fraction) ** (1 / 3)


def shear_rate(cfg: dict) -> float:
    if cfg["shear_rate"] > 0:
        return float(cfg["shear_rate"])
    d = 2 * cfg["mean_radius"]
    return cfg["inertial_number"] * math.sqrt(cfg["pressure"] / cfg["density"]) / d


def inertial_number(gamma_dot: float, p: float, cfg: dict) -> float:
    return gamma_dot * 2 * cfg["mean_radius"] / math.sqrt(p / cfg["density"]) if p > 0 else INF


def servo_gain(cfg: dict) -> float:
    """g = r_s/p0 [1/(Pa s)]: a relative stress error e moves the box at the strain rate r_s e,
    whatever the contact stiffness (docs/PHYSICS.md §11). A run configured before servo_rate
    existed has servo_time tau instead, with g = 1/(K tau), K = k1/(2<a>): a gain that fell as
    1/k1, too weak to hold sigma_yy in a stiffer material."""
    if "servo_rate" not in cfg:
        return 1.0 / (cfg["k1"] / (2 * cfg["mean_radius"]) * cfg["servo_time"])
    return cfg["servo_rate"] / cfg["pressure"]


def servo_relaxation_time(cfg: dict) -> float:
    """1/(g K), K = k1/(2<a>): the time in which the servo relaxes a stress error [s]."""
    if "servo_rate" not in cfg:
        return cfg["servo_time"]
    return 1.0 / (servo_gain(cfg) * cfg["k1"] / (2 * cfg["mean_radius"]))


# ------------------------------------------------------------------------------------------------
# Preparation
# ------------------------------------------------------------------------------------------------
def insert_particles(cfg: dict, rng) -> tuple[np.ndarray, np.ndarray, float]:
    """Random sequential non-overlapping insertion in a cubic periodic box at the packing fraction
    initial_packing_fraction; radii uniform in [1-p, 1+p] <a>. Returns positions, radii, L."""
    n, a, p = cfg["n_particles"], cfg["mean_radius"], cfg["polydispersity"]
    radii = a * (1 + p * (2 * rng.random(n) - 1))
    radii = radii[np.argsort(-radii, kind="stable")]  # large first: easier to place
    L = (np.sum(4.0 / 3.0 * math.pi * radii**3) / cfg["initial_packing_fraction"]) ** (1 / 3)
    pos = np.empty((n, 3))
    for k in range(n):
        for _ in range(10000):
            x = rng.random(3) * L
            d = pos[:k] - x
            d -= L * np.round(d / L)  # minimum image (no shear offset yet)
            if k == 0 or np.all(np.einsum("ij,ij->i", d, d) > (radii[:k] + radii[k]) ** 2):
                pos[k] = x
                break
        else:
            raise RuntimeError(f"insertion failed at particle {k}: lower initial_packing_fraction")
    return pos, radii, L


def make_scene(ye, cfg: dict, L: float, kc_ratio: float):
    scene = ye.Scene()
    scene.add_material(sb.make_material(ye, cfg, kc_ratio))
    scene.set_periodic_box((L, L, L))
    scene.gravity = (0.0, 0.0, 0.0)
    scene.threads = int(cfg["threads"])
    return scene


def make_engines(ye, cfg: dict, damping: float):
    deformation = ye.PeriodicBoxDeformation(measure=True)
    integrator = ye.NewtonIntegrator(damping=damping)
    engines = [
        ye.ForceResetter(),
        ye.PeriodicBoxCollider(skin=skin(cfg), sort_every=10),
        ye.InteractionLoop(),
        deformation,
        integrator,
    ]
    return engines, deformation, integrator


def packing_fraction(scene) -> float:
    return float(np.sum(4.0 / 3.0 * math.pi * scene.radii**3) / scene.periodic_box.volume)


def prepare(ye, cfg: dict, log):
    """Insertion, compression to p0 at the prescribed rate, mean-stress servo until settled.
    Returns the scene (kc = 0, state at rest) and a dict of preparation facts."""
    rng = np.random.default_rng(cfg["seed"])
    pos, radii, L = insert_particles(cfg, rng)
    scene = make_scene(ye, cfg, L, 0.0)
    scene.add_spheres(pos, radii, material=0, kind="free")
    scene.dt = cfg["dt"] if cfg["dt"] > 0 else scene.critical_dt(1.0 / 50)
    engines, deform, integ = make_engines(ye, cfg, damping=0.2)
    scene.engines = engines
    p0 = cfg["pressure"]
    chunk = max(10, int(round(0.1 * servo_relaxation_time(cfg) / scene.dt)))
    log(
        f"preparation: N = {len(scene)}, L = {L * 1e3:.3f} mm, phi0 = {packing_fraction(scene):.3f}, "
        f"dt = {scene.dt:.3g} s, compression at {cfg['compression_rate']:g} 1/s to p0 = {p0:g} Pa"
    )
    t0 = time.time()
    rate = cfg["compression_rate"]
    deform.strain_rate = (-rate, -rate, -rate)
    p = 0.0
    while scene.time < cfg["prep_max_time"]:
        scene.run(chunk)
        p = float(np.trace(deform.take_average()["stress"]) / 3)
        if p >= p0:
            break
    deform.strain_rate = (0.0, 0.0, 0.0)
    deform.control = "mean_stress"
    deform.target_stress = p0
    deform.gain = servo_gain(cfg)
    deform.max_strain_rate = rate
    log(
        f"compressed to p = {p:.4g} Pa at t = {scene.time:.4f} s, phi = {packing_fraction(scene):.4f}; "
        f"mean-stress servo (gain {deform.gain:.3g} 1/(Pa s))"
    )
    ratio = INF
    settled = False
    next_log = scene.time + 0.1 * cfg["prep_max_time"]
    t_settle0, wall_settle0 = scene.time, time.time()
    while scene.time < cfg["prep_max_time"]:
        scene.run(chunk)
        p = float(np.trace(deform.take_average()["stress"]) / 3)
        eel = scene.elastic_energy()
        ratio = ye.box_kinetic_energy(scene) / eel if eel > 0 else INF
        if abs(p - p0) < 0.02 * p0 and ratio < cfg["settle_ratio"]:
            settled = True
            break
        if scene.time >= next_log:
            next_log += 0.1 * cfg["prep_max_time"]
            left = (
                (time.time() - wall_settle0) * (cfg["prep_max_time"] - scene.time) / max(scene.time - t_settle0, 1e-30)
            )
            log(
                f"  t = {scene.time:.4f} s: p = {p:.4g} Pa, phi = {packing_fraction(scene):.4f}, "
                f"E_kin/E_el = {ratio:.3g} (done below {cfg['settle_ratio']:g}), wall {time.time() - t0:.1f} s, "
                f"ETA preparation <= {left:.0f} s"
            )
    facts = dict(
        time=scene.time,
        steps=scene.step,
        p=p,
        kinetic_elastic_ratio=ratio,
        settled=settled,
        phi=packing_fraction(scene),
        box_size=[float(x) for x in scene.periodic_box.size],
        wall_time_s=time.time() - t0,
    )
    log(
        f"prepared{'' if settled else ' (NOT settled: prep_max_time reached)'}: t = {scene.time:.4f} s, "
        f"p = {p:.4g} Pa, phi = {facts['phi']:.4f}, E_kin/E_el = {ratio:.3g}, wall {facts['wall_time_s']:.1f} s"
    )
    return scene, facts


# ------------------------------------------------------------------------------------------------
# Shear and statistics
# ------------------------------------------------------------------------------------------------
COLUMNS = (
    "strain",
    "time",
    "sigma_xy",
    "sigma_yy",
    "p",
    "sigma_xx",
    "sigma_zz",
    "sigma_xy_normal",
    "sigma_yy_normal",
    "p_normal",
    "mu",
    "mu_yy",
    "phi",
    "coordination",
    "kinetic_energy",
    "elastic_energy",
    "box_height",
    "samples",
)


def sample_row(ye, scene, deform) -> dict:
    av = deform.take_average()
    S, Sn = av["stress"], av["stress_normal"]
    sxy, sxy_n = 0.5 * (S[0, 1] + S[1, 0]), 0.5 * (Sn[0, 1] + Sn[1, 0])
    p, pn = np.trace(S) / 3, np.trace(Sn) / 3
    box = scene.periodic_box
    return dict(
        strain=box.shear_strain,
        time=scene.time,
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
        phi=packing_fraction(scene),
        coordination=2.0 * scene.contact_count() / len(scene),
        kinetic_energy=ye.box_kinetic_energy(scene),
        elastic_energy=scene.elastic_energy(),
        box_height=float(box.size[1]),
        samples=int(av["samples"]),
    )


def block_stats(values: np.ndarray, n_blocks: int) -> tuple[float, float]:
    """Mean and standard error from n_blocks contiguous block means (the last samples that do not
    fill a block are dropped)."""
    m = len(values) // n_blocks
    blocks = np.asarray(values[: m * n_blocks]).reshape(n_blocks, m).mean(axis=1)
    return float(blocks.mean()), float(blocks.std(ddof=1) / math.sqrt(n_blocks))


def summarise(rows: list[dict], cfg: dict, gamma_dot: float) -> dict:
    """Steady-state statistics over strain >= steady_strain. μ = |⟨σ_xy⟩|/⟨p⟩ (ratio of means, per
    block for the error); each sample is a time average over its strain interval."""
    data = {k: np.array([r[k] for r in rows], dtype=float) for k in COLUMNS}
    keep = data["strain"] >= cfg["steady_strain"] - 1e-12
    nb = cfg["n_blocks"]
    m = int(keep.sum()) // nb
    sel = {k: v[keep][: m * nb].reshape(nb, m).mean(axis=1) for k, v in data.items()}
    out = dict(
        transient_cut_strain=cfg["steady_strain"],
        strain_end=float(data["strain"][-1]),
        n_samples=int(keep.sum()),
        n_blocks=nb,
        samples_per_block=m,
        definition="mu = |<sigma_xy>|/<p>, mu_yy = |<sigma_xy>|/<sigma_yy>, sigma_xy symmetrised, "
        "compression positive; means over the steady window, standard errors from "
        "n_blocks contiguous block means; *_normal: normal contact forces only",
    )

    def stat(block_values):
        return dict(mean=float(block_values.mean()), stderr=float(block_values.std(ddof=1) / math.sqrt(nb)))

    mean = {k: float(v[keep].mean()) for k, v in data.items()}
    out["mu"] = dict(stat(np.abs(sel["sigma_xy"]) / sel["p"]), mean=abs(mean["sigma_xy"]) / mean["p"])
    out["mu_yy"] = dict(stat(np.abs(sel["sigma_xy"]) / sel["sigma_yy"]), mean=abs(mean["sigma_xy"]) / mean["sigma_yy"])
    out["mu_normal"] = dict(
        stat(np.abs(sel["sigma_xy_normal"]) / sel["p_normal"]), mean=abs(mean["sigma_xy_normal"]) / mean["p_normal"]
    )
    for k in ("phi", "p", "sigma_yy", "sigma_xy", "coordination", "kinetic_energy", "elastic_energy"):
        out[k] = dict(stat(sel[k]), mean=mean[k])
    out["shear_rate"] = gamma_dot
    out["inertial_number"] = inertial_number(gamma_dot, mean["p"], cfg)
    out["inertial_number_target_pressure"] = inertial_number(gamma_dot, cfg["pressure"], cfg)
    return out


def write_csv(path: Path, rows: list[dict]) -> None:
    def writer(f):
        import io

        text = io.StringIO()
        w = csv.DictWriter(text, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(float(r[k])) if k != "samples" else int(r[k])) for k in COLUMNS})
        f.write(text.getvalue().encode())

    sb.atomic_write_bytes(path, writer)


def setup_shear(ye, scene, cfg: dict):
    """Engines and box of the shear phase (material with its kc, no Cundall damping, the servo or
    constant volume). Returns the PeriodicBoxDeformation engine."""
    gamma_dot = shear_rate(cfg)
    scene.set_material(0, sb.make_material(ye, cfg, cfg["kc_ratio"]))
    engines, deform, _ = make_engines(ye, cfg, damping=0.0)
    scene.engines = engines
    scene.periodic_box.shear_rate = gamma_dot
    if cfg["control"] == "stress":
        deform.control = "normal_stress"
        deform.target_stress = cfg["pressure"]
        deform.gain = servo_gain(cfg)
        deform.max_strain_rate = gamma_dot
    return deform


def sampling(cfg: dict, dt: float) -> tuple[int, int, int]:
    """Steps per sample, number of samples, samples per checkpoint (0: none)."""
    gamma_dot = shear_rate(cfg)
    steps_per_sample = max(1, int(round(cfg["sample_strain"] / (gamma_dot * dt))))
    n_samples = int(math.ceil(cfg["strain"] / (gamma_dot * dt) / steps_per_sample - 1e-9))
    per_checkpoint = (
        max(1, int(round(cfg["checkpoint_strain"] / cfg["sample_strain"]))) if cfg["checkpoint_strain"] > 0 else 0
    )
    return steps_per_sample, n_samples, per_checkpoint


def save_checkpoint(ye, scene, rows: list[dict], out: Path) -> None:
    """Scene state with the contact history, the box, the samples so far (taken at a sample
    boundary, where the stress sums are empty); then the neighbour list is rebuilt at the next step,
    as after a resume, so that both continue bitwise alike."""
    ck = out / "checkpoint"
    ck.mkdir(exist_ok=True)
    st = state_arrays(ye, scene)
    st["checkpoint_version"] = np.array(CHECKPOINT_VERSION)
    st["box_shear_strain"] = np.array(scene.periodic_box.shear_strain)
    for k in COLUMNS:
        st["row__" + k] = np.array([r[k] for r in rows], dtype=np.int64 if k == "samples" else float)
    sb.atomic_npz(ck / "state.npz", st)
    scene.force_rebuild = True


def scene_from_state(ye, cfg: dict, st: dict, kc_ratio: float):
    """A scene rebuilt from state_arrays() (a packing or a checkpoint)."""
    scene_state = {k: v for k, v in st.items() if not k.startswith(("row__", "box_", "checkpoint_"))}
    for k in ("time", "dt", "wedge"):
        scene_state[k] = float(scene_state[k])
    scene_state["step"] = int(scene_state["step"])
    scene_state["state_version"] = int(scene_state["state_version"])
    size = [float(x) for x in st["box_size"]]
    scene = make_scene(ye, cfg, size[0], kc_ratio)
    scene.set_state(scene_state)
    scene.set_periodic_box_size(size)
    scene.periodic_box.shear_offset = float(st["box_shear_offset"])
    return scene


def shear_loop(ye, scene, deform, cfg: dict, out: Path, log, rows: list[dict]) -> list[dict]:
    steps_per_sample, n_samples, per_checkpoint = sampling(cfg, scene.dt)
    t0 = time.time()
    k0 = len(rows)
    for k in range(len(rows), n_samples):
        scene.run(steps_per_sample)
        rows.append(sample_row(ye, scene, deform))
        last = k + 1 == n_samples
        if (k + 1) % max(1, n_samples // 10) == 0 or last:
            r = rows[-1]
            log(
                f"strain {r['strain']:.3f}: sigma_yy = {r['sigma_yy']:.4g} Pa, p = {r['p']:.4g} Pa, "
                f"mu = {r['mu']:.4f}, phi = {r['phi']:.4f}, Z = {r['coordination']:.2f}, "
                f"wall {time.time() - t0:.1f} s, "
                f"ETA shear {(time.time() - t0) * (n_samples - k - 1) / (k + 1 - k0):.0f} s (the end of the run)"
            )
        if per_checkpoint and (k + 1) % per_checkpoint == 0 and not last:
            write_csv(out / "timeseries.csv", rows)
            save_checkpoint(ye, scene, rows, out)
    return rows


def shear(ye, scene, cfg: dict, out: Path, log) -> list[dict]:
    gamma_dot = shear_rate(cfg)
    deform = setup_shear(ye, scene, cfg)
    scene.periodic_box.shear_strain = 0.0
    ye.add_streaming_velocity(scene)  # start on the linear profile
    steps_per_sample, n_samples, _ = sampling(cfg, scene.dt)
    log(
        f"shear: gamma_dot = {gamma_dot:.4g} 1/s, I(p0) = {inertial_number(gamma_dot, cfg['pressure'], cfg):.3g}, "
        f"control = {cfg['control']}, {n_samples} samples of {steps_per_sample} steps"
    )
    return shear_loop(ye, scene, deform, cfg, out, log, [])


def state_arrays(ye, scene) -> dict:
    st = scene.get_state()
    box = scene.periodic_box
    st["box_size"] = np.array(box.size, dtype=float)
    st["box_shear_offset"] = np.array(box.shear_offset)
    return {k: np.asarray(v) for k, v in st.items()}


# ------------------------------------------------------------------------------------------------
# Command line
# ------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="simple_shear.py",
        description="Homogeneous simple shear of a periodic Lees-Edwards box (element test) with the split-bottom "
        "material. Every parameter defaults to the chosen preset's value.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="presets:\n"
        + "\n".join(
            f"  {k:9s} N = {v['n_particles']}, p0 = {v['pressure']:g} Pa, I = {v['inertial_number']:g}, "
            f"strain {v['strain']:g} (steady from {v['steady_strain']:g})"
            for k, v in PRESETS.items()
        ),
    )
    ap.add_argument("--preset", default="smoke", help="smoke | standard (default smoke)")
    ap.add_argument("--out", default=None, help="run directory (default results/simple_shear_<preset>)")
    ap.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="JSON object of parameters (names as in config.json 'parameters'); flags override it",
    )
    ap.add_argument("--resume", default=None, metavar="DIR", help="continue a stopped run from its last checkpoint")
    ap.add_argument(
        "--packing",
        default=None,
        metavar="FILE",
        help="start the shear from another run's packing.npz (its preparation reused; the same "
        "n_particles and pressure are expected)",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    for name, unit, typ, rng, doc in PARAMETERS:
        flag = "--" + name.replace("_", "-")
        default_txt = ", ".join(f"{k}: {PRESETS[k][name]}" for k in PRESETS)
        text = f"{doc} [{unit or '-'}], {sb._describe(PARAM[name])}; presets: {default_txt}"
        ap.add_argument(flag, dest=name, type=str, default=None, help=text.replace("%", "%%"))
    return ap


def parse_overrides(ns) -> dict:
    over = {}
    for name, unit, typ, rng, _ in PARAMETERS:
        v = getattr(ns, name)
        if v is None:
            continue
        flag = "--" + name.replace("_", "-")
        try:
            if typ is int:
                x = float(v)
                if not x.is_integer():
                    raise ConfigError(
                        f"{name} ({flag}) = {v!r} is invalid: must be an integer {sb._describe(PARAM[name])}"
                    )
                over[name] = int(x)
            else:
                over[name] = typ(v)
        except (ValueError, OverflowError):
            raise ConfigError(
                f"{name} ({flag}) = {v!r} is invalid: must be "
                f"{'a number ' if typ is not str else ''}{sb._describe(PARAM[name])}"
            )
    return over


def preset_and_overrides(ns, argv, ignore=()) -> tuple[str, dict]:
    """The preset and the parameter overrides of a command line (split_bottom's resolution, with this
    scenario's flags, --config reader and presets)."""
    return sb.preset_and_overrides(
        ns, argv, ignore, overrides=parse_overrides, reader=read_config_file, presets=PRESETS
    )


def read_config_file(path: str) -> dict:
    """Parameters from a JSON file: split_bottom's reader on this scenario's table."""
    return sb.read_config_file(path, PARAM)


def make_logger(path: Path, quiet: bool):
    return sb.make_logger(path, quiet, prefix="simple_shear")


def run(ye, cfg: dict, out: Path, quiet: bool, argv: list[str], packing: Path | None = None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    log = make_logger(out / "log.txt", quiet)
    gamma_dot = shear_rate(cfg)
    sb.atomic_json(
        out / "config.json",
        dict(
            host="yade_ext",
            scenario="simple_shear",
            preset=cfg["preset"],
            parameters=dict(cfg),
            command=["scenarios/simple_shear.py"] + list(argv),
            derived=dict(
                shear_rate=gamma_dot,
                inertial_number_target_pressure=inertial_number(gamma_dot, cfg["pressure"], cfg),
                servo_gain=servo_gain(cfg),
                skin=skin(cfg),
                mean_diameter=2 * cfg["mean_radius"],
            ),
            conventions=dict(
                axes="x flow, y gradient, z vorticity; Lees-Edwards images across the y faces",
                stress="compression positive; sigma = (sum m v'v' + sum f l)/V; sigma_xy symmetrised",
                inertial_number="I = gamma_dot d / sqrt(p/rho), d = 2 <a>",
            ),
        ),
    )
    if packing is None:
        scene, prep = prepare(ye, cfg, log)
        sb.atomic_npz(out / "packing.npz", dict(state_arrays(ye, scene), preparation=np.array(json.dumps(prep))))
    else:
        scene, prep = packing_scene(ye, cfg, packing, out, log)
    sb.atomic_json(out / "preparation.json", prep)
    rows = shear(ye, scene, cfg, out, log)
    return finish(cfg, out, log, scene, rows, prep)


def check_packing(path: Path, cfg: dict) -> None:
    """A --packing file must be another run's packing.npz with n_particles particles (checked before
    anything is written)."""
    try:
        st = sb.load_npz(path)
        n = len(st["radius"])
        json.loads(str(st["preparation"]))
        float(st["box_shear_offset"]), len(st["box_size"])
    except Exception as e:  # noqa: BLE001 - missing, corrupted or foreign file
        raise ConfigError(f"--packing {path} is invalid: not a simple_shear packing.npz ({type(e).__name__}: {e})")
    if n != cfg["n_particles"]:
        raise ConfigError(f"--packing {path} is invalid: it holds {n} particles, n_particles = {cfg['n_particles']}")


def packing_scene(ye, cfg: dict, path: Path, out: Path, log):
    """The prepared state of another run's packing.npz (one preparation, several shear rates)."""
    st = sb.load_npz(path)
    scene = scene_from_state(ye, cfg, st, 0.0)
    # The shear runs at this run's time step, not at the one the packing was prepared with.
    scene.dt = cfg["dt"] if cfg["dt"] > 0 else scene.critical_dt(1.0 / 50)
    prep = dict(json.loads(str(st["preparation"])), packing=str(path))
    sb.atomic_npz(out / "packing.npz", st)
    log(f"packing from {path}: N = {len(scene)}, phi = {packing_fraction(scene):.4f}, t = {scene.time:.4f} s")
    return scene, prep


def finish(cfg: dict, out: Path, log, scene, rows: list[dict], prep: dict) -> dict:
    write_csv(out / "timeseries.csv", rows)
    summary = summarise(rows, cfg, shear_rate(cfg))
    summary["preparation"] = prep
    summary["shear_steps"] = int(scene.step - prep["steps"])
    sb.atomic_json(out / "summary.json", summary)
    log(
        f"steady state (strain >= {cfg['steady_strain']:g}): mu = {summary['mu']['mean']:.4f} +- "
        f"{summary['mu']['stderr']:.4f}, mu_yy = {summary['mu_yy']['mean']:.4f} +- {summary['mu_yy']['stderr']:.4f}, "
        f"phi = {summary['phi']['mean']:.4f} +- {summary['phi']['stderr']:.4f}, I = {summary['inertial_number']:.3g}"
    )
    return summary


def resume(ye, run_dir: Path, quiet: bool, threads) -> dict:
    """Continue a run from checkpoint/state.npz: bitwise the same as an uninterrupted run."""
    cfg_path, ck = run_dir / "config.json", run_dir / "checkpoint" / "state.npz"
    if not cfg_path.is_file():
        raise ConfigError(
            f"--resume {run_dir}: no config.json there (not a run directory: a run writes it "
            "before its first step, so none was started here)"
        )
    if not ck.is_file():
        # Stopped before its first checkpoint (in the preparation or early in the shear): the run
        # starts again from the beginning, which gives the bits of an uninterrupted run (the
        # preparation is deterministic for its seed); a finished run is left as it is.
        try:
            saved = json.loads(cfg_path.read_text())
            cfg = dict(sb.PARAMETERS_ADDED_LATER, **saved["parameters"])
            command = list(saved.get("command", []))[1:]
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
            raise ConfigError(f"--resume {run_dir}: config.json is unreadable ({type(e).__name__}: {e})")
        if threads is not None:
            cfg["threads"] = threads
        validate(cfg)
        log = make_logger(run_dir / "log.txt", quiet)
        if (run_dir / "summary.json").is_file():
            log(f"--resume {run_dir}: the run is finished (summary.json); nothing to do")
            return json.loads((run_dir / "summary.json").read_text())
        log(f"--resume {run_dir}: no checkpoint yet; starting the run again from the beginning")
        return run(ye, cfg, run_dir, quiet, command)
    if (run_dir / "summary.json").is_file():
        make_logger(run_dir / "log.txt", quiet)(
            f"--resume {run_dir}: the run is finished (summary.json); nothing to do"
        )
        return json.loads((run_dir / "summary.json").read_text())
    try:
        cfg = dict(sb.PARAMETERS_ADDED_LATER, **json.loads(cfg_path.read_text())["parameters"])
        prep = json.loads((run_dir / "preparation.json").read_text())
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(
            f"--resume {run_dir}: config.json or preparation.json is unreadable ({type(e).__name__}: {e})"
        )
    if threads is not None:
        cfg["threads"] = threads
    validate(cfg)
    try:
        st = sb.load_npz(ck)
        version = int(st["checkpoint_version"])
    except Exception as e:  # noqa: BLE001 - corrupted or foreign file
        raise ConfigError(f"--resume {run_dir}: checkpoint/state.npz is unreadable ({e})")
    if version != CHECKPOINT_VERSION:
        raise ConfigError(
            f"checkpoint version {version} in {ck} is not supported: this build reads version " f"{CHECKPOINT_VERSION}"
        )
    log = make_logger(run_dir / "log.txt", quiet)
    scene = scene_from_state(ye, cfg, st, cfg["kc_ratio"])
    deform = setup_shear(ye, scene, cfg)
    scene.periodic_box.shear_strain = float(st["box_shear_strain"])
    n_rows = len(st["row__strain"])
    rows = [
        {k: (int(st["row__" + k][q]) if k == "samples" else float(st["row__" + k][q])) for k in COLUMNS}
        for q in range(n_rows)
    ]
    log(f"resumed at strain {scene.periodic_box.shear_strain:.4f} (step {scene.step}, {n_rows} samples)")
    rows = shear_loop(ye, scene, deform, cfg, run_dir, log, rows)
    return finish(cfg, run_dir, log, scene, rows, prep)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = build_parser()
    ns = ap.parse_args(argv)
    for key, value in vars(ns).items():
        if isinstance(value, list):
            ap.error(f"argument --{key.replace('_', '-')}: expected one value, got {value!r}")
    try:
        preset, over = preset_and_overrides(ns, argv)
        if ns.resume:
            given = [k for k in over if k != "threads"] + [
                f
                for f in ("--preset", "--out", "--config", "--packing")
                if any(a == f or a.startswith(f + "=") for a in argv)
            ]
            if given:
                raise ConfigError(
                    "with --resume only --threads (and --quiet) may be given; the run's parameters come "
                    f"from its config.json (got {', '.join(given)})"
                )
            resume(sb.import_engine(), Path(ns.resume), ns.quiet, over.get("threads"))
            return 0
        cfg = resolve(preset, over)
        packing = Path(ns.packing) if ns.packing else None
        if packing is not None:
            check_packing(packing, cfg)
        out = Path(ns.out) if ns.out else ROOT / "results" / f"simple_shear_{preset}"
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out {out} is invalid: exists and is not a directory")
        if (out / "config.json").exists():
            raise ConfigError(f"--out {out} is invalid: it already holds a run (config.json); choose another --out")
        ye = sb.import_engine()
        run(ye, cfg, out, ns.quiet, argv, packing)
        return 0
    except ConfigError as e:
        print(f"simple_shear.py: error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:  # ParameterError from the engine
        print(f"simple_shear.py: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        if type(e).__name__ == "BlowUpError":
            print(f"simple_shear.py: run stopped: {e}", file=sys.stderr)
            return 3
        print(f"simple_shear.py: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("simple_shear.py: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
