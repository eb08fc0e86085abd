"""The shear band: erf fits of omega/Omega_o against r per height slab (docs/PHYSICS.md §4).

omega_hat(r) = omega / Omega_o = 1/2 + 1/2 erf((r - R_c) / W)        [Fenistein & van Hecke]

Each grid row z_k of the bulk (:func:`analysis.selection.bulk_mask`) is one slab. The
surface slab is the highest row in which at least ``surface_coverage`` (default 80 %) of
the columns away from the cylinders are still below the free surface — the slab just below
the surface. Its R_c is compared with the Fenistein–van Hecke scaling
1 - R_c / R_s = (H / R_s)^(5/2) for the fill height H.

When the fit puts R_c outside the fitted r range the slab has no step inside the cell (band
at a wall, or no band); :func:`corotating_fraction` then says how much of the bed above the
static inner bottom turns with the outer cylinder (strong adhesion: nearly all of it, the
shear sits on the static bottom and at the inner cylinder).
"""

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, special

from .locus import kernel_correlation_factor
from .selection import NU_SURFACE, bulk_mask, fill_height, interior_r_mask


def erf_profile(r, R_c, W):
    """omega_hat(r) = 1/2 + 1/2 erf((r - R_c) / W) [1]; r, R_c, W in [m]."""
    return 0.5 + 0.5 * special.erf((np.asarray(r, dtype=float) - R_c) / W)


def fenistein_R_c(fill_height, r_split):
    """Surface band centre R_c [m] of Fenistein & van Hecke: R_s (1 - (H / R_s)^(5/2)).

    Args:
        fill_height: H [m]; r_split: R_s [m]. NaN when H is not finite or H > R_s (the
            law is for H < R_s; the band closes into a dome well before that).
    """
    if not (math.isfinite(fill_height) and 0 <= fill_height <= r_split):
        return float("nan")
    return r_split * (1.0 - (fill_height / r_split) ** 2.5)


@dataclass
class ErfFit:
    """erf fit of one slab: R_c, W [m] with standard errors (kernel-correlation factor
    included), RMS residual of omega_hat [1], number of points, fitted r range [m]."""

    z: float
    R_c: float
    R_c_err: float
    W: float
    W_err: float
    rms: float
    n: int
    r_min: float
    r_max: float
    ok: bool = True
    message: str = ""

    @property
    def centre_inside(self):
        """True when R_c lies inside the fitted r range."""
        return self.ok and self.r_min <= self.R_c <= self.r_max


COROTATING_THRESHOLD = 0.9


def corotating_fraction(run, mask, threshold=COROTATING_THRESHOLD):
    """Share of the bulk above the static inner bottom (r < R_s) that turns with the outer
    cylinder: the r-weighted (volume) fraction of the ``mask`` bins with r < R_s and
    omega/Omega_o >= ``threshold`` [1]; NaN when there is no such bin.

    A band that rises from the split to R_c at the surface leaves only the wedge between it
    and R_s co-rotating; a bed that slides as one block over the static bottom gives ~1.
    """
    R_s = float(run.geometry["r_split"])
    omega_hat = run.fields["omega"] / run.omega_drive
    sel = mask & (run.r[:, None] < R_s) & np.isfinite(omega_hat)
    if not np.any(sel):
        return float("nan")
    w = np.broadcast_to(run.r[:, None], sel.shape)[sel]
    return float(np.sum(w * (omega_hat[sel] >= threshold)) / np.sum(w))


def _failed(z, n, rmin, rmax, msg):
    nan = float("nan")
    return ErfFit(z, nan, nan, nan, nan, nan, n, rmin, rmax, ok=False, message=msg)


def fit_erf_profile(r, omega_hat, z=float("nan"), factor=1.0, r_bounds=None, min_points=6):
    """Fit omega_hat(r) = 1/2 + 1/2 erf((r - R_c)/W) with scipy.optimize.curve_fit.

    Args:
        r: radii [m]; omega_hat: omega/Omega_o [1] at r (NaNs are dropped).
        z: height of the slab [m], stored in the result.
        factor: multiplier of the curve_fit standard errors (kernel correlation).
        r_bounds: (low, high) bounds of R_c [m]; default the data range widened by its
            length on both sides.
        min_points: fewer finite points give a failed fit.

    Returns:
        :class:`ErfFit` (``ok`` False with a message when the fit fails).
    """
    r = np.asarray(r, dtype=float)
    y = np.asarray(omega_hat, dtype=float)
    ok = np.isfinite(r) & np.isfinite(y)
    r, y = r[ok], y[ok]
    if r.size < min_points:
        lo = float(r.min()) if r.size else float("nan")
        hi = float(r.max()) if r.size else float("nan")
        return _failed(z, int(r.size), lo, hi, f"only {r.size} points (< {min_points})")
    order = np.argsort(r)
    r, y = r[order], y[order]
    lo, hi = float(r[0]), float(r[-1])
    length = hi - lo
    if r_bounds is None:
        r_bounds = (lo - length, hi + length)
    cross = np.nonzero((y[:-1] - 0.5) * (y[1:] - 0.5) <= 0)[0]
    if cross.size:
        k = cross[0]
        dy = y[k + 1] - y[k]
        R0 = r[k] + ((0.5 - y[k]) / dy if dy != 0 else 0.0) * (r[k + 1] - r[k])
    else:
        R0 = lo if np.mean(y) > 0.5 else hi
    R0 = min(max(R0, r_bounds[0]), r_bounds[1])
    dr = float(np.median(np.diff(r))) if r.size > 1 else length
    W0 = max(2.0 * dr, 0.1 * length)
    bounds = ([r_bounds[0], 1e-3 * dr], [r_bounds[1], 2.0 * length])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optimize.OptimizeWarning)
            popt, pcov = optimize.curve_fit(erf_profile, r, y, p0=(R0, W0), bounds=bounds, maxfev=20000)
    except (RuntimeError, ValueError) as exc:
        return _failed(z, int(r.size), lo, hi, f"curve_fit failed: {exc}")
    err = np.sqrt(np.clip(np.diag(pcov), 0, None)) * factor
    rms = float(np.sqrt(np.mean((erf_profile(r, *popt) - y) ** 2)))
    if not np.all(np.isfinite(err)):
        msg = "parameter errors undefined (band outside the data?)"
    else:
        msg = ""
    return ErfFit(
        float(z),
        float(popt[0]),
        float(err[0]),
        float(popt[1]),
        float(err[1]),
        rms,
        int(r.size),
        lo,
        hi,
        ok=True,
        message=msg,
    )


@dataclass
class ShearBand:
    """Per-slab erf fits and the surface result.

    ``slabs`` are the fits of each bulk grid row from the bottom up; ``surface`` is the fit
    of the surface slab; ``fill_height`` [m] with its ``fill_height_source``;
    ``R_c_fenistein`` [m] the Fenistein–van Hecke prediction for that H; ``corotating``
    the share of the bed at r < R_s that turns with the outer cylinder
    (:func:`corotating_fraction`).
    """

    slabs: list
    surface: ErfFit
    surface_index: int
    fill_height: float
    fill_height_source: str
    R_c_fenistein: float
    omega_drive: float
    correlation_factor: float
    corotating: float = float("nan")
    notes: list = field(default_factory=list)

    @property
    def R_c_fenistein_rel_diff(self):
        """(R_c_surface - R_c_fenistein) / R_c_fenistein [1]."""
        if not (self.surface.ok and math.isfinite(self.R_c_fenistein)):
            return float("nan")
        return (self.surface.R_c - self.R_c_fenistein) / self.R_c_fenistein

    def R_c_at(self, z):
        """Band centre [m] at height z [m], interpolated between successful slab fits."""
        good = [s for s in self.slabs if s.ok]
        if not good:
            return float("nan")
        zs = np.array([s.z for s in good])
        return float(np.interp(z, zs, [s.R_c for s in good]))


def fit_shear_band(run, wall_margin=None, nu_surface=NU_SURFACE, surface_coverage=0.8, min_points=6):
    """Fit the erf profile of omega/Omega_o in every height slab of ``run``.

    Args:
        run: :class:`analysis.rundir.Run`.
        wall_margin: exclusion distance from the walls and the bottom [m], default 2w.
        nu_surface: free-surface volume fraction [1], default 0.3.
        surface_coverage: fraction of the interior columns that must still be inside the
            material for a row to count as the surface slab [1], default 0.8.
        min_points: minimum number of bins per slab fit.

    Returns:
        :class:`ShearBand`.
    """
    if wall_margin is None:
        wall_margin = 2.0 * run.width
    mask = bulk_mask(run, wall_margin, nu_surface)
    omega_hat = run.fields["omega"] / run.omega_drive
    dr = float(np.median(np.diff(run.r)))
    factor = kernel_correlation_factor(run.width, dr, None, run.kernel)
    n_cols = int(np.count_nonzero(interior_r_mask(run, wall_margin)))
    slabs, rows = [], []
    for k, zk in enumerate(run.z):
        sel = mask[:, k] & np.isfinite(omega_hat[:, k])
        if not np.any(sel):
            continue
        slabs.append(fit_erf_profile(run.r[sel], omega_hat[sel, k], z=zk, factor=factor, min_points=min_points))
        rows.append((k, int(np.count_nonzero(sel))))
    notes = []
    surf_idx = -1
    for j in range(len(rows) - 1, -1, -1):
        if rows[j][1] >= surface_coverage * n_cols and slabs[j].ok:
            surf_idx = j
            break
    if surf_idx < 0:
        surface = _failed(float("nan"), 0, float("nan"), float("nan"), "no slab covers the cell below the free surface")
        notes.append("no surface slab found: R_c_surface and W_surface are undefined.")
    elif not slabs[surf_idx].centre_inside:
        notes.append(
            "the surface R_c lies outside the fitted r range: the band centre is "
            "extrapolated (band at a wall, or no band)."
        )
    failed = [s for s in slabs if not s.ok]
    if failed:
        notes.append(
            f"{len(failed)} of {len(slabs)} slab fits failed "
            f"(e.g. z = {failed[0].z * 1e3:.2f} mm: {failed[0].message})."
        )
    if surf_idx >= 0:
        surface = slabs[surf_idx]
    outside = [s for s in slabs if s.ok and not s.centre_inside]
    if outside:
        notes.append(f"{len(outside)} slab fits put R_c outside the fitted r range " "(extrapolated band centre).")
    corot = corotating_fraction(run, mask)
    if surface.ok and not surface.centre_inside and corot >= 0.5:
        notes.append(
            f"{100 * corot:.0f} % of the bed above the static bottom (r < R_s) turns "
            f"with the outer cylinder (omega/Omega_o >= {COROTATING_THRESHOLD:g}): the "
            "shear sits on the static bottom and at the inner cylinder, not in a band "
            "that the erf fits can place."
        )
    H, source = fill_height(run, nu_surface)
    R_s = float(run.geometry["r_split"])
    return ShearBand(
        slabs=slabs,
        surface=surface,
        surface_index=surf_idx,
        fill_height=H,
        fill_height_source=source,
        R_c_fenistein=fenistein_R_c(H, R_s),
        omega_drive=run.omega_drive,
        correlation_factor=factor,
        corotating=corot,
        notes=notes,
    )
