"""The settled packing (docs/PHYSICS.md §3.3): random insertion, settling with kc = 0 and 10x
damping, the rough walls cut from it (walls.py), exactly N mobile particles; saved as packing.npz and
reused by every run of a sweep whose parameters match."""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from kill_point import kill_point
from analysis.rundir import KIND_MOBILE, KIND_ROTATING_WALL, KIND_STATIC_WALL

from . import cell, files
from .cell import mean_particle_volume, n_from_height, omega_drive, sim_dt, standard_engines, surface_height, wedge_area
from .parameters import INF, ConfigError
from .walls import cut_rough_walls

PROGRESS_SECONDS = 10.0  # wall time between progress lines of the settling phase
PACKING_FORMAT = 6  # bump when the preparation protocol changes (old packing.npz files are redone)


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
    sites = np.concatenate(
        [np.column_stack([per_layer, np.full(len(per_layer), a_max * 1.05 + k * h)]) for k in range(layers)]
    )
    sites = sites[rng.permutation(len(sites))[:n]]
    sites = sites[np.argsort(sites[:, 2], kind="stable")]
    radii = a * (1 + p * (2 * rng.random(n) - 1))
    gap = 0.5 * (h - 2 * radii) * 0.9
    jitter = (2 * rng.random((n, 3)) - 1) * gap[:, None] / math.sqrt(3)
    return sites + jitter, radii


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
    scene = cell.build_scene(ye, cfg, 0.0, damping_factor=10.0)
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
                f"ETA settling <= {settle_left:.0f} s, run ~ {settle_left + shear_left:.0f} s"
            )
    log(f"settled: t = {scene.time:.3f} s, E_kin/E_el = {ratio:.3g}, wall {time.time() - t0:.1f} s")

    state = scene.get_state()
    kill_point("wall_cut")
    cut = cut_rough_walls(state["position"], state["radius"], cfg, n_mobile)  # moves the straddlers
    wall, rotating, keep = cut["wall"], cut["rotating"], cut["keep"]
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
    counts = dict(
        mobile=int(mob.sum()),
        static_wall=int((kinds == KIND_STATIC_WALL).sum()),
        rotating_wall=int((kinds == KIND_ROTATING_WALL).sum()),
    )
    log(f"packing: {counts}, fill height H = {H * 1e3:.2f} mm")
    state["fill_height"] = H
    # Thickness of the rough layers (for the analysis: bins inside them are not bulk material).
    state["bottom_layer_height"] = cut["bottom_layer_height"]
    state["wall_layer_thickness"] = cut["wall_layer_thickness"]
    log(
        f"rough layers: bottom up to z = {state['bottom_layer_height'] * 1e3:.2f} mm, cylinders "
        f"{state['wall_layer_thickness'] * 1e3:.2f} mm thick"
    )
    return state


def subset_state(state: dict, keep: np.ndarray) -> dict:
    """The state restricted to particles `keep`, ids renumbered (monotone), history filtered."""
    new_id = np.cumsum(keep) - 1
    out = dict(state)
    for k in (
        "position",
        "velocity",
        "angular_velocity",
        "kin_origin",
        "radius",
        "material",
        "kind",
        "kin_omega",
        "wrap",
    ):
        out[k] = state[k][keep]
    hi, hj = state["history_id_i"], state["history_id_j"]
    ok = keep[hi] & np.where(hj >= 0, keep[np.maximum(hj, 0)], True)
    for k in list(state):
        if k.startswith("history_"):
            out[k] = state[k][ok]
    out["history_id_i"] = new_id[hi[ok]]
    out["history_id_j"] = np.where(hj[ok] >= 0, new_id[np.maximum(hj[ok], 0)], hj[ok])
    return out


def packing_for(ye, cfg: dict, out: Path, log) -> dict:
    """The settled packing of this configuration: reused from out/packing.npz if it matches."""
    path = out / "packing.npz"
    key = {
        k: cfg[k]
        for k in (
            "kp",
            "k1",
            "kt",
            "phi_f",
            "friction",
            "gamma_n",
            "gamma_t",
            "density",
            "n_particles",
            "fill_height",
            "mean_radius",
            "polydispersity",
            "wedge",
            "r_inner",
            "r_split",
            "r_outer",
            "f_rotation",
            "seed",
            "settle_ratio",
            "settle_max_time",
            "coulomb_reference",
            "dt",
        )
    }
    if cfg.get("normal_model", "hysteretic") != "hysteretic":  # (the key of earlier packings unchanged)
        key["normal_model"] = cfg["normal_model"]
    key["packing_format"] = PACKING_FORMAT
    key_json = json.dumps(key, sort_keys=True)
    if path.is_file():
        st = files.load_npz(path)
        if str(st.get("packing_key", "")) == key_json:
            log(f"reusing settled packing {path}")
            return unpack_state(st)
        log(f"{path} was made with other parameters: settling again")
    state = prepare_packing(ye, cfg, out, log)
    arrays = {k: np.asarray(v) for k, v in state.items()}
    arrays["packing_key"] = np.array(key_json)
    files.atomic_npz(path, arrays)
    return state


def unpack_state(st: dict) -> dict:
    st = {k: v for k, v in st.items() if k != "packing_key"}
    for k in ("time", "dt", "wedge", "fill_height", "wall_layer_thickness", "bottom_layer_height"):
        st[k] = float(st[k])
    st["step"] = int(st["step"])
    st["state_version"] = int(st["state_version"])
    return st
