"""Which grid points are bulk material: walls, free surface, fill height, gamma_dot_c.

Conventions follow docs/PHYSICS.md §6.4: keep bins at least ``wall_margin`` (default 2w, w the
coarse-graining width) from the inner and outer cylinder and from the bottom z = 0, with
volume fraction >= ``nu_surface`` (default 0.3) and below the local free-surface height.
"""

import math

import numpy as np

#: the paper's strain-rate threshold at f_o = 0.01 1/s [1/s] (docs/PHYSICS.md §7.1).
PAPER_GAMMA_DOT_C = 0.12
#: volume fraction below which a bin counts as above the free surface (docs/PHYSICS.md §6.4).
NU_SURFACE = 0.3


def default_gamma_dot_c(run):
    """Strain-rate threshold gamma_dot_c [1/s] for ``run``.

    0.12 1/s at the paper's drive, scaled by omega_drive / (2 pi 0.01 1/s); doubled when
    the strain_rate field lacks the 1/2 of docs/PHYSICS.md §5 (``strain_rate_half`` false).
    """
    g = PAPER_GAMMA_DOT_C * run.drive_ratio
    if not run.strain_rate_half:
        g *= 2.0
    return g


def surface_height(r, z, volume_fraction, nu_surface=NU_SURFACE):
    """Height of the free surface h(r) [m] in each radial column.

    Scanning each column downward from the top, h is where ``volume_fraction`` first
    reaches ``nu_surface`` (linear interpolation between grid points). A column that never
    reaches it gets NaN; a column that is dense up to the top gets z[-1].

    Args:
        r: (nr,) [m]; z: (nz,) [m]; volume_fraction: (nr, nz) [1].
        nu_surface: threshold [1], default 0.3.
    """
    nu = np.asarray(volume_fraction, dtype=float)
    h = np.full(len(r), np.nan)
    for i in range(len(r)):
        col = nu[i]
        dense = np.nonzero(col >= nu_surface)[0]
        if dense.size == 0:
            continue
        k = dense[-1]
        if k == len(z) - 1:
            h[i] = z[-1]
            continue
        a, b = col[k], col[k + 1]
        frac = (a - nu_surface) / (a - b) if a != b else 0.0
        h[i] = z[k] + frac * (z[k + 1] - z[k])
    return h


def wall_layer(run):
    """Thickness [m] of the rough wall layer (fixed wall particles) on each wall, from
    config.json ``geometry.wall_layer_thickness`` (0 when absent: smooth walls)."""
    try:
        return float(run.geometry.get("wall_layer_thickness", 0.0) or 0.0)
    except (TypeError, ValueError):
        return 0.0


def bottom_layer(run):
    """Height [m] of the top of the rough bottom layer, from config.json
    ``geometry.bottom_layer_height`` (0 when absent: smooth bottom at z = 0)."""
    try:
        return float(run.geometry.get("bottom_layer_height", 0.0) or 0.0)
    except (TypeError, ValueError):
        return 0.0


def interior_r_mask(run, wall_margin):
    """(nr,) bool: columns at least ``wall_margin`` [m] from both cylinders (measured from the
    inside of the rough wall layer)."""
    g = run.geometry
    r = run.r
    m = wall_margin + wall_layer(run)
    return (r - float(g["r_inner"]) >= m) & (float(g["r_outer"]) - r >= m)


def estimate_fill_height(run, nu_surface=NU_SURFACE, wall_margin=None):
    """Mean free-surface height H [m] from the volume-fraction field.

    The r-weighted (area) mean of :func:`surface_height` over the columns away from the
    cylinders. With nu_surface ~ half the bulk volume fraction this is the height of the
    equivalent sharp interface of the coarse-grained step. NaN when no column has material.
    """
    if wall_margin is None:
        wall_margin = 2.0 * run.width
    h = surface_height(run.r, run.z, run.fields["volume_fraction"], nu_surface)
    ok = interior_r_mask(run, wall_margin) & np.isfinite(h)
    if not np.any(ok):
        return float("nan")
    return float(np.sum(h[ok] * run.r[ok]) / np.sum(run.r[ok]))


def fill_height(run, nu_surface=NU_SURFACE):
    """Fill height H [m] and its source.

    Returns (H, source): run_stats.json ``fill_height`` when present, finite and > 0
    (source 'run_stats.json'), else :func:`estimate_fill_height` (source
    'volume_fraction field').
    """
    stats = run.run_stats or {}
    val = stats.get("fill_height")
    try:
        val = float(val)
    except (TypeError, ValueError):
        val = float("nan")
    if math.isfinite(val) and val > 0:
        return val, "run_stats.json"
    return estimate_fill_height(run, nu_surface), "volume_fraction field"


def bulk_mask(run, wall_margin=None, nu_surface=NU_SURFACE):
    """(nr, nz) bool: bins inside the material and away from walls (docs/PHYSICS.md §6.4).

    True where r - r_inner >= margin, r_outer - r >= margin, z >= margin (margins counted from
    the inside of the rough wall layers, :func:`wall_layer`, :func:`bottom_layer`),
    volume_fraction >= nu_surface and z <= h(r) (:func:`surface_height`).

    Args:
        run: :class:`analysis.rundir.Run`.
        wall_margin: distance from the walls [m], default 2w.
        nu_surface: free-surface threshold of the volume fraction [1], default 0.3.
    """
    if wall_margin is None:
        wall_margin = 2.0 * run.width
    r, z = run.r, run.z
    nu = run.fields["volume_fraction"]
    h = surface_height(r, z, nu, nu_surface)
    col = interior_r_mask(run, wall_margin)
    below = z[None, :] <= np.where(np.isfinite(h), h, -np.inf)[:, None]
    return col[:, None] & (z[None, :] >= wall_margin + bottom_layer(run)) & (nu >= nu_surface) & below
