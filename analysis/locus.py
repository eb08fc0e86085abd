"""The yield locus |tau|(p) of the sheared bins and its fits (docs/PHYSICS.md §0.1, §6.4, §7).

Points are the bulk bins (:func:`analysis.selection.bulk_mask`) with strain rate
gamma_dot >= gamma_dot_c and p > 0. Fits (ordinary least squares, unweighted):

* through the origin, tau = mu_macro p;
* with an intercept, tau = c + m p;
* quadratic through the origin, tau = mu_0 p + b p^2 — the non-linear form for adhesive
  runs: the adhesive force grows with the contact overlap, which grows with p, so
  tau ~ mu p + O(p^2) (docs/PHYSICS.md §7.2); b > 0 means the locus bends upward;
* power law, tau = A (p / 1 Pa)^n, as a second non-linear description.

Neighbouring bins are correlated by the coarse-graining kernel, so the OLS standard errors
are multiplied by :func:`kernel_correlation_factor` (the ``*_err`` values); the plain OLS
errors are kept as ``*_err_ols``.
"""

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from .selection import bulk_mask, default_gamma_dot_c, NU_SURFACE

#: the paper's reference macroscopic friction, Fig. 2 solid line [1].
MU_REFERENCE = 0.15
#: Fig. 2-like strain-rate classes as multiples of gamma_dot_c.
CLASS_FACTORS = (0.5, 1.0, 2.0, 4.0)
#: inertial number above which a bin is not quasi-static (docs/PHYSICS.md §3.6).
INERTIAL_LIMIT = 1e-2


def kernel_correlation_factor(width, dr, dz=None, kernel=""):
    """Factor by which OLS errors of fits over coarse-grained bins are inflated [1].

    A Gaussian kernel of width w makes the noise of neighbouring bins correlated; the
    autocorrelation of Gaussian-smoothed white noise is exp(-d^2 / 4w^2), whose integral is
    4 pi w^2 in (r, z) and 2 sqrt(pi) w along one line. The number of independent points is
    then n * (bin area) / (correlation area), so errors grow by
    sqrt(correlation area / bin area) (never below 1). For a binning kernel (name containing
    'bin') the bins are independent and the factor is 1.

    Args:
        width: kernel width w [m]; dr, dz: grid spacings [m] (dz None: 1-D, along r).
        kernel: kernel name from the run directory.
    """
    if "bin" in str(kernel).lower() or not width or width <= 0:
        return 1.0
    if dz is None:
        return math.sqrt(max(1.0, 2.0 * math.sqrt(math.pi) * width / dr))
    return math.sqrt(max(1.0, 4.0 * math.pi * width**2 / (dr * dz)))


def inertial_number(strain_rate, p, mean_radius, material_density):
    """Local inertial number I = gamma_dot * 2<a> * sqrt(rho_p / p) [1] (docs/PHYSICS.md §3.6).

    Args:
        strain_rate: gamma_dot [1/s]; p: pressure [Pa] (inf where p <= 0);
        mean_radius: <a> [m]; material_density: rho_p [kg/m^3].
    """
    sr = np.asarray(strain_rate, dtype=float)
    p = np.asarray(p, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = sr * 2.0 * mean_radius * np.sqrt(material_density / p)
    return np.where(p > 0, out, np.inf)


@dataclass
class Fit:
    """Result of a least-squares fit of tau(p).

    ``params`` / ``errors`` map parameter name -> value [SI] / standard error including the
    kernel-correlation factor; ``errors_ols`` the plain OLS errors; ``r2`` the coefficient
    of determination 1 - SS_res / SS_tot (SS_tot about the mean, also for fits through the
    origin); ``form`` a human-readable formula; ``n`` the number of points.
    """

    form: str
    params: dict
    errors: dict
    errors_ols: dict
    r2: float
    n: int
    ok: bool = True
    message: str = ""

    def predict(self, p):
        """tau [Pa] of the fitted form at pressures p [Pa]."""
        p = np.asarray(p, dtype=float)
        k = self.params
        if "mu" in k and "b" in k:
            return k["mu"] * p + k["b"] * p**2
        if "mu" in k:
            return k["mu"] * p
        if "slope" in k:
            return k["intercept"] + k["slope"] * p
        if "A" in k:
            return k["A"] * np.power(np.clip(p, 0, None), k["n"])
        raise ValueError("unknown fit form")


def _nan_fit(form, names, n, msg):
    nan = float("nan")
    return Fit(
        form, {k: nan for k in names}, {k: nan for k in names}, {k: nan for k in names}, nan, n, ok=False, message=msg
    )


def _r2(y, yhat):
    ss_res = float(np.sum((y - yhat) ** 2))
    ss_tot = float(np.sum((y - np.mean(y)) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else (1.0 if ss_res == 0 else float("nan"))


def _lstsq(design, y, names, form, factor):
    n, k = design.shape
    if n <= k:
        return _nan_fit(form, names, n, f"needs more than {k} points, got {n}")
    coef, _, rank, _ = np.linalg.lstsq(design, y, rcond=None)
    if rank < k:
        return _nan_fit(form, names, n, "degenerate design (all p equal?)")
    yhat = design @ coef
    dof = n - k
    s2 = float(np.sum((y - yhat) ** 2)) / dof
    cov = s2 * np.linalg.inv(design.T @ design)
    err = np.sqrt(np.clip(np.diag(cov), 0, None))
    return Fit(
        form,
        dict(zip(names, map(float, coef))),
        dict(zip(names, map(float, err * factor))),
        dict(zip(names, map(float, err))),
        _r2(y, yhat),
        n,
    )


def fit_origin(p, tau, factor=1.0):
    """Fit tau = mu p through the origin; params {'mu'} [1]."""
    p, tau = np.asarray(p, float), np.asarray(tau, float)
    return _lstsq(p[:, None], tau, ["mu"], "tau = mu p", factor)


def fit_linear(p, tau, factor=1.0):
    """Fit tau = intercept + slope p; params {'slope' [1], 'intercept' [Pa]}."""
    p, tau = np.asarray(p, float), np.asarray(tau, float)
    return _lstsq(np.column_stack([p, np.ones_like(p)]), tau, ["slope", "intercept"], "tau = c + m p", factor)


def fit_quadratic(p, tau, factor=1.0):
    """Fit tau = mu p + b p^2 through the origin; params {'mu' [1], 'b' [1/Pa]}."""
    p, tau = np.asarray(p, float), np.asarray(tau, float)
    return _lstsq(np.column_stack([p, p**2]), tau, ["mu", "b"], "tau = mu p + b p^2", factor)


def fit_power_law(p, tau, factor=1.0):
    """Fit tau = A (p / 1 Pa)^n by non-linear least squares; params {'A' [Pa], 'n' [1]}."""
    p, tau = np.asarray(p, float), np.asarray(tau, float)
    names, form = ["A", "n"], "tau = A (p / 1 Pa)^n"
    ok = (p > 0) & (tau > 0)
    if np.count_nonzero(ok) <= 2:
        return _nan_fit(form, names, int(np.count_nonzero(ok)), "needs > 2 points with " "p > 0 and tau > 0")
    lp, lt = np.log(p[ok]), np.log(tau[ok])
    n0, la0 = np.polyfit(lp, lt, 1)
    p, tau = p[ok], tau[ok]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optimize.OptimizeWarning)
            popt, pcov = optimize.curve_fit(
                lambda x, a, n: a * np.power(x, n), p, tau, p0=(math.exp(la0), n0), maxfev=10000
            )
    except (RuntimeError, ValueError) as exc:
        return _nan_fit(form, names, len(p), f"curve_fit failed: {exc}")
    err = np.sqrt(np.clip(np.diag(pcov), 0, None))
    yhat = popt[0] * np.power(p, popt[1])
    return Fit(
        form,
        {"A": float(popt[0]), "n": float(popt[1])},
        {"A": float(err[0] * factor), "n": float(err[1] * factor)},
        {"A": float(err[0]), "n": float(err[1])},
        _r2(tau, yhat),
        int(p.size),
    )


@dataclass
class YieldLocus:
    """Points and fits of the yield locus.

    ``points`` holds 1-D arrays over the candidate bins (gamma_dot >= the lowest class
    threshold): r, z [m], p, tau [Pa], strain_rate [1/s], inertial_number [1],
    class_index (index into ``class_thresholds``), used (bool: gamma_dot >= gamma_dot_c),
    density [kg/m^3], and p_err, tau_err [Pa] (NaN when not in fields.npz).
    """

    points: dict
    gamma_dot_c: float
    class_thresholds: tuple
    wall_margin: float
    nu_surface: float
    correlation_factor: float
    origin: Fit
    linear: Fit
    quadratic: Fit
    power_law: Fit
    mu_median: float
    n_used: int
    n_high_inertia: int
    inertial_max: float
    n_nonpositive_p: int
    notes: list = field(default_factory=list)

    def used(self, key):
        """1-D array ``points[key]`` restricted to the points used in the fits."""
        return self.points[key][self.points["used"]]

    @property
    def nonlinear(self):
        """The non-linear fit reported for adhesive runs (the quadratic form)."""
        return self.quadratic


def yield_locus(
    run,
    gamma_dot_c=None,
    wall_margin=None,
    nu_surface=NU_SURFACE,
    class_factors=CLASS_FACTORS,
    inertial_limit=INERTIAL_LIMIT,
    fit_mask=None,
):
    """Select the yield-locus points of ``run`` and fit them.

    Args:
        run: :class:`analysis.rundir.Run`.
        gamma_dot_c: strain-rate threshold [1/s]; default
            :func:`analysis.selection.default_gamma_dot_c` (0.12 1/s at f_o = 0.01 1/s).
        wall_margin: exclusion distance from walls and bottom [m], default 2w.
        nu_surface: free-surface volume fraction [1], default 0.3.
        class_factors: Fig. 2-like classes gamma_dot >= factor * gamma_dot_c; points of the
            classes below factor 1 are shown but not fitted.
        inertial_limit: bins with I above this are flagged (default 1e-2).
        fit_mask: optional extra (nr, nz) bool mask ANDed into the selection.

    Returns:
        :class:`YieldLocus`.
    """
    if gamma_dot_c is None:
        gamma_dot_c = default_gamma_dot_c(run)
    if wall_margin is None:
        wall_margin = 2.0 * run.width
    f = run.fields
    mask = bulk_mask(run, wall_margin, nu_surface)
    if fit_mask is not None:
        mask &= fit_mask
    sr, p, tau = f["strain_rate"], f["p"], f["tau"]
    finite = np.isfinite(sr) & np.isfinite(p) & np.isfinite(tau)
    thresholds = tuple(float(c) * gamma_dot_c for c in sorted(class_factors))
    lowest = min(thresholds[0], gamma_dot_c)
    sheared = mask & finite & (sr >= lowest)
    n_nonpos = int(np.count_nonzero(sheared & (sr >= gamma_dot_c) & (p <= 0)))
    cand = sheared & (p > 0)
    ii, kk = np.nonzero(cand)
    rr, zz = run.r[ii], run.z[kk]
    pts = {
        "r": rr,
        "z": zz,
        "p": p[cand],
        "tau": np.abs(tau[cand]),
        "strain_rate": sr[cand],
        "density": f["density"][cand],
    }
    for key in ("p_err", "tau_err"):
        pts[key] = f[key][cand] if key in f else np.full(rr.shape, np.nan)
    pts["inertial_number"] = inertial_number(pts["strain_rate"], pts["p"], run.mean_radius, run.material_density)
    pts["class_index"] = np.searchsorted(np.asarray(thresholds), pts["strain_rate"], side="right") - 1
    pts["used"] = pts["strain_rate"] >= gamma_dot_c
    dr = float(np.median(np.diff(run.r)))
    dz = float(np.median(np.diff(run.z)))
    factor = kernel_correlation_factor(run.width, dr, dz, run.kernel)
    pu, tu = pts["p"][pts["used"]], pts["tau"][pts["used"]]
    notes = []
    if n_nonpos:
        notes.append(f"{n_nonpos} sheared bulk bins with p <= 0 were left out of the locus.")
    n_used = int(pu.size)
    if n_used < 3:
        notes.append(f"only {n_used} bins pass gamma_dot >= {gamma_dot_c:.4g} 1/s: the " "locus fits are undefined.")
    iu = pts["inertial_number"][pts["used"]]
    n_high = int(np.count_nonzero(iu > inertial_limit))
    if n_high:
        notes.append(f"{n_high} of {n_used} locus bins have I > {inertial_limit:g} " "(not quasi-static).")
    with np.errstate(divide="ignore", invalid="ignore"):
        mu_med = float(np.median(tu / pu)) if n_used else float("nan")
    return YieldLocus(
        points=pts,
        gamma_dot_c=float(gamma_dot_c),
        class_thresholds=thresholds,
        wall_margin=float(wall_margin),
        nu_surface=float(nu_surface),
        correlation_factor=factor,
        origin=fit_origin(pu, tu, factor),
        linear=fit_linear(pu, tu, factor),
        quadratic=fit_quadratic(pu, tu, factor),
        power_law=fit_power_law(pu, tu, factor),
        mu_median=mu_med,
        n_used=n_used,
        n_high_inertia=n_high,
        inertial_max=float(np.max(iu)) if n_used else float("nan"),
        n_nonpositive_p=n_nonpos,
        notes=notes,
    )
