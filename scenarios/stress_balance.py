#!/usr/bin/env python3
"""Stress balance of the split-bottom cell: the averager's coarse-grained stress against the forces
the walls exert, measured independently of the averager (is our stress measure the cause of the gap
between our μ_macro and the paper's?).

Three balances of the time-averaged steady state (compression positive, σ_ab = Σ f_a b_b ψ, force
index first, as in yade_ext/averaging):

- **Torque about the axis** of the mobile material inside the cylinder r < R. Gravity has no
  z-torque and the periodic sides cancel, so the torque the walls exert on it through contacts at
  r_c < R equals the angular-momentum flux through the cylinder surface:
      Σ_contacts (c × F)_z S_r(r_c)  =  Θ R² ∫ σ_φr(R, z) dz,
  F the wall force on the mobile particle, c the contact point.
- **Weight** of the mobile material above the plane z = z0:
      Θ ∫ σ_zz(r, z0) r dr + Σ_contacts F_z S_z(z_c)  =  g Θ ∫∫_{z > z0} ρ r dr dz.

- **Radial force** (along the wedge's bisector) on the mobile material in R_a < r < R_b: the
  cylinder faces (σ_rr), the hoop stress on the periodic sides (σ_φφ) and the wall contacts
  together give the centripetal force of the mean flow (tiny here):
      2 sin(Θ/2) [R_a ∫σ_rr(R_a) dz − R_b ∫σ_rr(R_b) dz + ∫∫ σ_φφ dr dz] + F_walls = −2 sin(Θ/2) ∫∫ ρ V_φ² dr dz.
  With the torque (σ_φr) and the weight (σ_zz) this tests every component that p and |τ| use.

Outside a steady state (a short run) each balance also has the change of the mobile particles'
momentum in its control volume: (value at the last snapshot − at the first) / the time between.

S_r, S_z: the Gaussian coarse-graining kernel (width w) integrated over the control volume (the
fields are smoothed by it, so the sharp cut r_c < R is replaced by ½ erfc((r_c − R)/(√2 w))). Both
sides are averaged over the same snapshots. σ here is the *full* stress (normal and tangential
contact forces, plus the kinetic part); the paper's measure (normal forces only) is printed beside
it (docs/PHYSICS.md §6: the tangential share is ≈ 1 % at μ = 0.01).

Usage
    /usr/bin/python3 scenarios/stress_balance.py --preset quick --out results/balance_quick
    /usr/bin/python3 scenarios/stress_balance.py --preset smoke --out results/b --param friction=0
Writes OUT/stress_balance.json (and the usual run directory files of split_bottom.py).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from scipy.special import erfc  # noqa: E402

from scenarios import split_bottom as sb  # noqa: E402

GRAVITY = 9.81  # |g| [m/s²], as split_bottom's GravityEngine default
FREE = 0


# ------------------------------------------------------------------------------------------------
# Wall side: forces the walls exert on the mobile particles, from the contact list
# ------------------------------------------------------------------------------------------------
def smooth_below(x: np.ndarray, cut: float, width: float) -> np.ndarray:
    """Weight of a point at x inside the region x < cut, for fields smoothed by a Gaussian of
    standard deviation `width` (1 far below the cut, ½ on it, 0 far above)."""
    return 0.5 * erfc((np.asarray(x) - cut) / (math.sqrt(2.0) * width))


def wall_forces(contacts: dict, kinds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Contact points and forces on the mobile particle of every mobile–wall contact (wall
    particle or analytic wall). `kinds` is in id order. Returns (points (n, 3), forces (n, 3))."""
    id_i = np.asarray(contacts["id_i"], dtype=np.int64)
    id_j = np.asarray(contacts["id_j"], dtype=np.int64)
    point = np.asarray(contacts["point"], dtype=float).reshape(-1, 3)
    force = np.asarray(contacts["force"], dtype=float).reshape(-1, 3)  # on i
    kind_i = kinds[id_i]
    kind_j = np.where(id_j >= 0, kinds[np.clip(id_j, 0, None)], 255)  # 255: analytic wall
    i_free, j_free = kind_i == FREE, kind_j == FREE
    on_i = i_free & ~j_free  # i mobile, j a wall: F on the mobile particle is `force`
    on_j = ~i_free & j_free  # i a wall particle, j mobile: the mobile particle gets −force
    pts = np.concatenate([point[on_i], point[on_j]])
    fs = np.concatenate([force[on_i], -force[on_j]])
    return pts, fs


def wall_sample(
    points: np.ndarray,
    forces: np.ndarray,
    radii: np.ndarray,
    heights: np.ndarray,
    width: float,
    wedge: float = 2 * math.pi,
) -> dict:
    """One snapshot of the wall side of the three balances."""
    rc = np.hypot(points[:, 0], points[:, 1])
    tz = points[:, 0] * forces[:, 1] - points[:, 1] * forces[:, 0]  # (c × F)_z
    inside = [smooth_below(rc, R, width) for R in radii]
    torque = np.array([np.sum(tz * s) for s in inside])
    fz_above = np.array([np.sum(forces[:, 2] * (1.0 - smooth_below(points[:, 2], z0, width))) for z0 in heights])
    # Force along the bisector x̂ of the wedge [0, Θ): the contact is rotated into the wedge.
    phi = np.arctan2(points[:, 1], points[:, 0])
    f_r = (points[:, 0] * forces[:, 0] + points[:, 1] * forces[:, 1]) / np.maximum(rc, 1e-300)
    f_phi = tz / np.maximum(rc, 1e-300)
    psi = np.mod(phi, wedge) - 0.5 * wedge
    f_bis = f_r * np.cos(psi) - f_phi * np.sin(psi)
    f_bisector = np.array([np.sum(f_bis * s) for s in inside])
    return dict(torque=torque, fz_above=fz_above, f_bisector=f_bisector, torque_total=float(np.sum(tz)))


def momentum_sample(
    pos: np.ndarray,
    vel: np.ndarray,
    angvel: np.ndarray,
    mass: np.ndarray,
    radius: np.ndarray,
    radii: np.ndarray,
    heights: np.ndarray,
    width: float,
    wedge: float = 2 * math.pi,
) -> dict:
    """Momenta of the mobile particles in the three control volumes, weighted as the contacts are:
    angular momentum about the axis inside r < R (orbital + spin, spheres I = 2/5 m a²), vertical
    momentum above z0, momentum along the bisector inside r < R. Their change over the window is
    the part of the wall forces that the stress does not carry (zero in a steady state)."""
    r = np.hypot(pos[:, 0], pos[:, 1])
    lz = mass * (pos[:, 0] * vel[:, 1] - pos[:, 1] * vel[:, 0]) + 0.4 * mass * radius**2 * angvel[:, 2]
    psi = np.mod(np.arctan2(pos[:, 1], pos[:, 0]), wedge) - 0.5 * wedge
    v_r = (pos[:, 0] * vel[:, 0] + pos[:, 1] * vel[:, 1]) / np.maximum(r, 1e-300)
    v_phi = (pos[:, 0] * vel[:, 1] - pos[:, 1] * vel[:, 0]) / np.maximum(r, 1e-300)
    p_bis = mass * (v_r * np.cos(psi) - v_phi * np.sin(psi))
    inside = [smooth_below(r, R, width) for R in radii]
    return dict(
        torque=np.array([np.sum(lz * w) for w in inside]),
        fz_above=np.array([np.sum(mass * vel[:, 2] * (1.0 - smooth_below(pos[:, 2], z0, width))) for z0 in heights]),
        f_bisector=np.array([np.sum(p_bis * w) for w in inside]),
    )


def momentum_rate(first: dict, last: dict, t_first: float, t_last: float) -> dict:
    """(last − first)/(t_last − t_first) of every entry; zeros for a single snapshot."""
    span = t_last - t_first
    return {k: (last[k] - first[k]) / span if span > 0 else np.zeros_like(first[k]) for k in first}


# ------------------------------------------------------------------------------------------------
# Field side: the averager's stress and density
# ------------------------------------------------------------------------------------------------
def _interp_r(field: np.ndarray, r: np.ndarray, R: float) -> np.ndarray:
    """field (nr, nz) linearly interpolated at radius R: (nz,)."""
    k = int(np.clip(np.searchsorted(r, R) - 1, 0, len(r) - 2))
    u = (R - r[k]) / (r[k + 1] - r[k])
    return (1 - u) * field[k] + u * field[k + 1]


def _interp_z(field: np.ndarray, z: np.ndarray, z0: float) -> np.ndarray:
    k = int(np.clip(np.searchsorted(z, z0) - 1, 0, len(z) - 2))
    u = (z0 - z[k]) / (z[k + 1] - z[k])
    return (1 - u) * field[:, k] + u * field[:, k + 1]


def field_torque(fields: dict, wedge: float, R: float, component=(1, 0)) -> float:
    """Θ R² ∫ σ_φr(R, z) dz [N m]: the angular-momentum flux through the cylinder r = R."""
    r, z = np.asarray(fields["r"]), np.asarray(fields["z"])
    s = np.nan_to_num(np.asarray(fields["sigma"])[..., component[0], component[1]])
    return float(wedge * R * R * np.trapz(_interp_r(s, r, R), z))


def field_vertical(fields: dict, wedge: float, z0: float, gravity: float = GRAVITY) -> tuple[float, float]:
    """(Θ ∫ σ_zz(r, z0) r dr, g Θ ∫∫_{z>z0} ρ r dr dz) [N]."""
    r, z = np.asarray(fields["r"]), np.asarray(fields["z"])
    szz = np.nan_to_num(np.asarray(fields["sigma"])[..., 2, 2])
    rho = np.nan_to_num(np.asarray(fields["density"]))
    up = float(wedge * np.trapz(_interp_z(szz, z, z0) * r, r))
    # ∫_{z0}^{z_max} ρ dz on the grid, the partial first cell by linear interpolation
    zz = np.concatenate([[z0], z[z > z0]])
    col = np.column_stack([_interp_z(rho, z, z0), rho[:, z > z0]])
    weight = float(gravity * wedge * np.trapz(np.trapz(col, zz, axis=1) * r, r))
    return up, weight


def field_radial(fields: dict, wedge: float, R_a: float, R_b: float) -> tuple[float, float]:
    """Force along the wedge's bisector on the mobile material in R_a < r < R_b from the stress
    on its faces, 2 sin(Θ/2) [R_a ∫σ_rr(R_a) dz − R_b ∫σ_rr(R_b) dz + ∫∫ σ_φφ dr dz] (the cylinder
    faces and the hoop stress of the periodic sides), and the centripetal force that the mean flow
    needs, −2 sin(Θ/2) ∫∫ ρ V_φ² dr dz [N]. Returns (stress force, centripetal force, the mean
    force on one cylinder face, the scale of the residual)."""
    r, z = np.asarray(fields["r"]), np.asarray(fields["z"])
    sig = np.nan_to_num(np.asarray(fields["sigma"]))
    srr, spp = sig[..., 0, 0], sig[..., 1, 1]
    rho = np.nan_to_num(np.asarray(fields["density"]))
    vphi = np.nan_to_num(np.asarray(fields["v_phi"]))
    sel = (r > R_a) & (r < R_b)
    rr = np.concatenate([[R_a], r[sel], [R_b]])

    def area_integral(f):
        col = np.vstack([_interp_r(f, r, R_a), f[sel], _interp_r(f, r, R_b)])
        return float(np.trapz(np.trapz(col, z, axis=1), rr))

    k = 2.0 * math.sin(0.5 * wedge)
    inner = R_a * float(np.trapz(_interp_r(srr, r, R_a), z))
    outer = R_b * float(np.trapz(_interp_r(srr, r, R_b), z))
    faces = inner - outer + area_integral(spp)
    return k * faces, -k * area_integral(rho * vphi**2), k * 0.5 * (abs(inner) + abs(outer))


def mean_and_error(samples: np.ndarray, n_blocks: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Mean over snapshots (axis 0) and its standard error from `n_blocks` equal blocks (the
    snapshots are correlated, the block means much less)."""
    x = np.asarray(samples, dtype=float)
    mean = x.mean(axis=0)
    b = min(n_blocks, len(x))
    if b < 2:
        return mean, np.full_like(mean, np.nan)
    blocks = np.array([blk.mean(axis=0) for blk in np.array_split(x, b)])
    return mean, blocks.std(axis=0, ddof=1) / math.sqrt(b)


def balance_table(
    fields_full: dict, fields_paper: dict, wedge: float, radii, heights, wall: dict, rate: dict | None = None
) -> dict:
    """The three balances from the averaged fields, the per-snapshot wall samples and the rate of
    change of the momenta over the window (`momentum_rate`; None: a steady state)."""
    if rate is None:
        rate = dict(torque=np.zeros(len(radii)), fz_above=np.zeros(len(heights)), f_bisector=np.zeros(len(radii)))
    t_mean, t_err = mean_and_error(wall["torque"])
    f_mean, f_err = mean_and_error(wall["fz_above"])
    torque = []
    for k, R in enumerate(radii):
        cg = field_torque(fields_full, wedge, R)
        cg_sym = 0.5 * (cg + field_torque(fields_full, wedge, R, (0, 1)))
        paper = field_torque(fields_paper, wedge, R)
        # walls − flux through the cylinder = dL/dt
        carried = t_mean[k] - rate["torque"][k]
        torque.append(
            dict(
                R=float(R),
                wall=float(t_mean[k]),
                wall_err=float(t_err[k]),
                field=cg,
                field_symmetrised=cg_sym,
                field_normal_forces=paper,
                momentum_rate=float(rate["torque"][k]),
                ratio=cg / carried if carried != 0 else float("nan"),
            )
        )
    b_mean, b_err = mean_and_error(wall["f_bisector"])
    radial = []
    for k in range(1, len(radii)):
        stress, centripetal, scale = field_radial(fields_full, wedge, radii[0], radii[k])
        stress_paper = field_radial(fields_paper, wedge, radii[0], radii[k])[0]
        walls = float(b_mean[k] - b_mean[0])
        dp = float(rate["f_bisector"][k] - rate["f_bisector"][0])
        radial.append(
            dict(
                R_a=float(radii[0]),
                R_b=float(radii[k]),
                stress=stress,
                stress_normal_forces=stress_paper,
                walls=walls,
                walls_err=float(math.hypot(b_err[k], b_err[0])),
                centripetal=centripetal,
                momentum_rate=dp,
                face_force=scale,
                relative_residual=(stress + walls - centripetal - dp) / scale if scale else float("nan"),
            )
        )
    vertical = []
    for k, z0 in enumerate(heights):
        up, weight = field_vertical(fields_full, wedge, z0)
        up_paper, _ = field_vertical(fields_paper, wedge, z0)
        # stress from below + walls − weight = dP_z/dt
        needed = weight + rate["fz_above"][k]
        vertical.append(
            dict(
                z0=float(z0),
                stress_below=up,
                stress_below_normal_forces=up_paper,
                walls=float(f_mean[k]),
                walls_err=float(f_err[k]),
                weight=weight,
                momentum_rate=float(rate["fz_above"][k]),
                ratio=(up + f_mean[k]) / needed if needed != 0 else float("nan"),
            )
        )
    return dict(torque=torque, vertical=vertical, radial=radial)


# ------------------------------------------------------------------------------------------------
# The run
# ------------------------------------------------------------------------------------------------
def parse_params(items: list[str]) -> dict:
    over = {}
    for it in items:
        if "=" not in it:
            raise sb.ConfigError(
                f"--param {it!r} is invalid: must be NAME=VALUE with NAME one of " + ", ".join(sb.PARAM)
            )
        name, value = it.split("=", 1)
        name = name.strip().replace("-", "_")
        if name not in sb.PARAM:
            raise sb.ConfigError(f"--param {name!r} is unknown: allowed " + ", ".join(sb.PARAM))
        typ = sb.PARAM[name][2]
        try:
            over[name] = typ(float(value)) if typ is int else typ(value)
        except ValueError:
            raise sb.ConfigError(f"--param {name} = {value!r} is invalid: must be {sb._describe(sb.PARAM[name])}")
    return over


def parse_mm_list(text: str | None, name: str) -> np.ndarray | None:
    if text is None:
        return None
    try:
        vals = np.array([float(x) for x in text.split(",") if x.strip()]) * 1e-3
    except ValueError:
        raise sb.ConfigError(f"{name} = {text!r} is invalid: must be comma-separated lengths in mm")
    if len(vals) == 0 or not np.all(np.isfinite(vals)) or np.any(vals <= 0):
        raise sb.ConfigError(f"{name} = {text!r} is invalid: must be comma-separated lengths > 0 in mm")
    return vals


def default_radii(cfg: dict) -> np.ndarray:
    """Six cylinders between the rough inner and outer walls (4 mean radii clear of each)."""
    lo = cfg["r_inner"] + 4 * cfg["mean_radius"] * (1 + cfg["polydispersity"])
    hi = cfg["r_outer"] - 4 * cfg["mean_radius"] * (1 + cfg["polydispersity"])
    return np.linspace(lo, hi, 6)


def run_balance(ye, cfg: dict, out: Path, radii, heights, log, quiet: bool) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    packing = sb.packing_for(ye, cfg, out, log)
    run = sb.Run(ye, cfg, cfg["kc_ratio"], out, log, quiet)
    run.setup(dict(packing))
    scene = run.scene
    fill = run.fill_height
    if heights is None:
        heights = np.array([0.25, 0.5, 0.75]) * fill
    if radii is None:
        radii = default_radii(cfg)
    every = int(run.averager.every_steps)
    w = cfg["cg_width"] if cfg["cg_width"] > 0 else cfg["mean_radius"]
    # The same grid and snapshots as the run's averager, with the full contact forces.
    full = sb.make_averager(ye, cfg, every, fill, stress_forces="full")
    scene.engines = list(scene.engines) + [full]
    scene.check()
    kinds = scene.kinds
    free = kinds == FREE
    masses = np.where(free, scene.masses, 0.0)  # the momenta of the mobile particles only
    radius = scene.radii
    n_end = int(round(cfg["t_end"] / scene.dt))
    log(
        f"stress balance, preset {cfg['preset']}: {len(scene)} particles, {n_end} steps, snapshot every "
        f"{every} steps, R = {', '.join(f'{x * 1e3:.1f}' for x in radii)} mm, "
        f"z0 = {', '.join(f'{x * 1e3:.1f}' for x in heights)} mm"
    )
    samples = dict(torque=[], fz_above=[], f_bisector=[], torque_total=[])
    momenta = []  # (time, momentum_sample) of the first and the latest snapshot
    t0 = time.time()
    while scene.step < n_end:
        nxt = min(n_end, (scene.step // every + 1) * every)
        scene.run(nxt - scene.step, progress_every=0 if quiet else max(1, 20 * every))
        if full.n_snapshots > len(samples["torque"]):  # the averagers took this snapshot
            pts, fs = wall_forces(scene.contacts(), kinds)
            s = wall_sample(pts, fs, radii, heights, w, math.radians(cfg["wedge"]))
            for k in samples:
                samples[k].append(s[k])
            m = momentum_sample(
                scene.positions,
                scene.velocities,
                scene.angular_velocities,
                masses,
                radius,
                radii,
                heights,
                w,
                math.radians(cfg["wedge"]),
            )
            momenta = [momenta[0] if momenta else (scene.time, m), (scene.time, m)]
    if full.n_snapshots != len(samples["torque"]):
        raise RuntimeError(f"{full.n_snapshots} averager snapshots but {len(samples['torque'])} wall samples")
    wall = {k: np.asarray(v) for k, v in samples.items()}
    (t_first, m_first), (t_last, m_last) = momenta
    rate = momentum_rate(m_first, m_last, t_first, t_last)
    table = balance_table(full.fields(), run.averager.fields(), math.radians(cfg["wedge"]), radii, heights, wall, rate)
    table.update(
        preset=cfg["preset"],
        parameters={k: cfg[k] for k in sb.PARAM},
        n_snapshots=len(wall["torque"]),
        coarse_graining_width=w,
        fill_height=fill,
        wall_time_s=time.time() - t0,
        wall_torque_total=float(np.mean(wall["torque_total"])),
    )
    sb.atomic_json(out / "stress_balance.json", table)
    return table


def format_table(t: dict) -> str:
    lines = [
        "torque about the axis inside r < R [N m]:",
        "  R [mm]   walls (± SE)             dL/dt        Θ R² ∫σ_φr dz   ratio   symmetrised   normal forces only",
    ]
    for e in t["torque"]:
        lines.append(
            f"  {e['R'] * 1e3:6.1f}   {e['wall']:+.4e} ± {e['wall_err']:.1e}   "
            f"{e.get('momentum_rate', 0):+.2e}   {e['field']:+.4e}    "
            f"{e['ratio']:.4f}  {e['field_symmetrised']:.4e}    {e['field_normal_forces']:.4e}"
        )
    lines += [
        "weight above z0 [N]:",
        "  z0 [mm]  Θ∫σ_zz r dr   walls (± SE)            g M_above     ratio   (σ_zz from normal forces only)",
    ]
    for e in t["vertical"]:
        lines.append(
            f"  {e['z0'] * 1e3:6.1f}   {e['stress_below']:.4e}   {e['walls']:.4e} ± {e['walls_err']:.1e}   "
            f"{e['weight']:.4e}   {e['ratio']:.4f}  ({e['stress_below_normal_forces']:.4e})"
        )
    lines += [
        "radial (bisector) force on R_a < r < R_b [N]: faces + walls = centripetal",
        "  R_a-R_b [mm]   faces (σ_rr, σ_φφ)   walls (± SE)             centripetal   residual/face force",
    ]
    for e in t.get("radial", []):
        lines.append(
            f"  {e['R_a'] * 1e3:5.1f}-{e['R_b'] * 1e3:5.1f}   {e['stress']:+.4e}        "
            f"{e['walls']:+.4e} ± {e['walls_err']:.1e}   {e['centripetal']:+.2e}     "
            f"{e['relative_residual']:+.4f}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="stress_balance.py",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--preset", default="quick", help="smoke | quick | reduced | paper (default quick)")
    ap.add_argument("--out", required=True, help="run directory")
    ap.add_argument("--threads", default="1", help="OpenMP threads (0 = chosen at run time; default 1)")
    ap.add_argument(
        "--radii",
        default=None,
        help="cylinder radii R in mm, comma-separated (default: six " "between the rough walls)",
    )
    ap.add_argument("--heights", default=None, help="plane heights z0 in mm (default 0.25, 0.5, 0.75 H)")
    ap.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="any split_bottom.py parameter, e.g. --param friction=0 (repeatable)",
    )
    ap.add_argument("--quiet", action="store_true")
    ns = ap.parse_args(argv)
    try:
        over = parse_params(ns.param)
        over.update(parse_params([f"threads={ns.threads}"]))
        cfg = sb.resolve(ns.preset, over)
        radii = parse_mm_list(ns.radii, "--radii")
        heights = parse_mm_list(ns.heights, "--heights")
        if radii is not None and np.any((radii <= cfg["r_inner"]) | (radii >= cfg["r_outer"])):
            raise sb.ConfigError(
                f"--radii = {ns.radii!r} is invalid: every R must lie in "
                f"({cfg['r_inner'] * 1e3:g}, {cfg['r_outer'] * 1e3:g}) mm"
            )
        out = Path(ns.out)
        if out.exists() and not out.is_dir():
            raise sb.ConfigError(f"--out {out} is invalid: exists and is not a directory")
        ye = sb.import_engine()
        out.mkdir(parents=True, exist_ok=True)
        log = sb.make_logger(out / "log.txt", ns.quiet)
        table = run_balance(ye, cfg, out, radii, heights, log, ns.quiet)
        print(format_table(table))
        return 0
    except ValueError as e:  # ConfigError, and ParameterError from the engine
        print(f"stress_balance.py: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
