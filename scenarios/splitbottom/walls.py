"""The rough walls cut from the settled packing (docs/PHYSICS.md §3.3), as MercuryDPM's "mold": one
set of rules for both hosts (this engine's packing.py and the YADE host, which adds the side planes
of its sector)."""
from __future__ import annotations

import numpy as np

from .cell import shear_floor_height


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


def cut_rough_walls(P: np.ndarray, R: np.ndarray, cfg: dict, n_mobile: int, side: np.ndarray | None = None) -> dict:
    """Which particles of a settled packing (centres P, radii R) become wall particles, which of
    those rotate, and which N mobile particles stay. P is changed in place: the bottom particles
    that straddle the split are moved off it (see below). `side`: further wall particles (the YADE
    host's sector planes). Returns the masks wall, rotating, straddle, clash (mobile particles
    dropped), keep (wall particles and the N lowest remaining mobile ones), cylinder (the wall
    particles at the cylinders) and the thickness of the
    rough layers (bottom_layer_height, wall_layer_thickness: bins inside them are not bulk
    material)."""
    a = cfg["mean_radius"]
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
    if side is not None:
        wall |= side
    # (a moved straddler overlaps its wall neighbours: it cannot become mobile, it is removed)
    drop = (split_zone_drop(P, R, high, cfg) | (high & straddle)) & ~wall
    rotating = ((bottom & (r > R_s)) | outer) & wall
    clash = drop.copy()
    for x, rad in zip(P[straddle], R[straddle]):
        clash |= np.linalg.norm(P - x, axis=1) < rad + R
    mobile_idx = np.flatnonzero(~wall & ~clash)
    if len(mobile_idx) < n_mobile:
        raise RuntimeError(
            f"settling left only {len(mobile_idx)} mobile particles, {n_mobile} wanted; "
            "increase the insertion surplus"
        )
    # Keep the N lowest mobile particles (surplus removed from the top).
    mobile_sorted = mobile_idx[np.argsort(P[mobile_idx, 2], kind="stable")]
    keep = wall.copy()
    keep[mobile_sorted[:n_mobile]] = True
    # Thickness of the rough layers, over the kept wall particles.
    kept = keep & wall
    bot = kept & (P[:, 2] < R + 1.2 * a)
    bottom_height = float(np.max(P[bot, 2] + R[bot])) if bot.any() else 0.0
    cyl = kept & (inner | outer) & ~bot
    inn, out = cyl & (r < R_s), cyl & (r > R_s)
    t_in = float((r[inn] + R[inn] - cfg["r_inner"]).max()) if inn.any() else 0.0
    t_out = float((cfg["r_outer"] - (r[out] - R[out])).max()) if out.any() else 0.0
    return dict(
        wall=wall,
        rotating=rotating,
        straddle=straddle,
        clash=clash,
        keep=keep,
        cylinder=inner | outer,
        bottom_layer_height=bottom_height,
        wall_layer_thickness=max(t_in, t_out),
    )
