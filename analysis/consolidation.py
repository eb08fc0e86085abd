"""Ring-shear-tester numbers of a run at stated consolidation levels.

A consolidation level is a depth below the free surface, d = f H for the depth fractions f
(default 0.25, 0.5, 0.75). At height z = H - d the steady-state point is taken in the shear
band, at r = R_c(z) from the slab fits: sigma_pre = p(R_c, z) interpolated from the p field
and the bulk density rho(R_c, z) from the density field. The Mohr constructions
(:mod:`analysis.mohr`) use a fitted critical-state locus: the linear fit with intercept
(default, Schulze's linearised locus), the fit through the origin or the quadratic fit.
"""

import math

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from .mohr import PolynomialLocus, flow_function, flowability_class, ring_shear_tester, unconfined_yield_strength

DEPTH_FRACTIONS = (0.25, 0.5, 0.75)
#: the cohesion c of the linear locus must exceed this many standard errors for ffc to be a number
COHESION_SIGMAS = 2.0
LOCUS_CHOICES = ("linear", "origin", "quadratic")

LABEL = (
    "Ring-shear-tester quantities from the critical-state locus: the steady-state "
    "locus |tau|(p) of the split-bottom run is used as the yield locus, with the mean "
    "pressure p standing in for the normal stress on the shear plane."
)


def locus_from_fits(yield_locus, choice="linear"):
    """:class:`analysis.mohr.PolynomialLocus` from a :class:`analysis.locus.YieldLocus`.

    choice: 'linear' (tau = c + m p), 'origin' (tau = mu p) or 'quadratic'
    (tau = mu p + b p^2). Returns None when that fit failed.
    """
    if choice == "linear":
        f = yield_locus.linear
        loc = PolynomialLocus.linear(f.params["intercept"], f.params["slope"])
    elif choice == "origin":
        f = yield_locus.origin
        loc = PolynomialLocus.through_origin(f.params["mu"])
    elif choice == "quadratic":
        f = yield_locus.quadratic
        loc = PolynomialLocus.quadratic(f.params["mu"], f.params["b"])
    else:
        raise ValueError(f"locus choice {choice!r} is invalid: must be one of " f"{', '.join(LOCUS_CHOICES)}")
    if not f.ok or not all(math.isfinite(c) for c in loc.coefficients):
        return None
    return loc


def ffc_range(yield_locus, locus_choice, sigma1, ffc):
    """ffc from the linear locus within ± COHESION_SIGMAS standard errors of its intercept c
    (the slope kept): σ_c grows with c, so ffc runs from σ1/σ_c(c + kσ) to σ1/σ_c(c − kσ), the
    upper end infinite when c − kσ ≤ 0. When c − kσ ≤ 0 the Mohr construction cannot tell the
    powder from a cohesionless one: ``ffc_determined`` is False, ffc is only bounded below, and
    the Jenike class is reported only if the bound already decides it (ffc > 10, free-flowing).

    Returns dict: ffc_lower, ffc_upper [1], ffc_determined (bool), and for an undetermined ffc
    the class replaced by 'undetermined (ffc > X)'. Other locus choices: {} (no error model).
    """
    f = yield_locus.linear
    if locus_choice != "linear" or not f.ok or not math.isfinite(sigma1):
        return {}
    c, err, m = f.params["intercept"], f.errors["intercept"], f.params["slope"]
    if not (math.isfinite(err) and err >= 0):
        return {}

    def ffc_at(cohesion):
        if cohesion <= 0:
            return math.inf
        sigma_c, _ = unconfined_yield_strength(PolynomialLocus.linear(cohesion, m))
        return flow_function(sigma1, sigma_c)

    lower, upper = ffc_at(c + COHESION_SIGMAS * err), ffc_at(c - COHESION_SIGMAS * err)
    out = {"ffc_lower": lower, "ffc_upper": upper, "ffc_determined": bool(c - COHESION_SIGMAS * err > 0)}
    if not out["ffc_determined"] and math.isfinite(ffc):
        lower_class = flowability_class(lower)
        out["flowability"] = lower_class if lower_class == "free-flowing" else f"undetermined (ffc > {lower:.3g})"
    return out


def consolidation_levels(run, band, yield_locus, depth_fractions=DEPTH_FRACTIONS, locus_choice="linear"):
    """Ring-shear-tester quantities at the depths ``depth_fractions`` x H.

    Args:
        run: :class:`analysis.rundir.Run`; band: :class:`analysis.band.ShearBand`;
        yield_locus: :class:`analysis.locus.YieldLocus`.
        depth_fractions: depths below the surface as fractions of H [1].
        locus_choice: see :func:`locus_from_fits`.

    Returns:
        dict with 'label', 'locus' (choice), 'locus_form', 'coefficients', 'levels' (list
        of dicts: depth_fraction, depth, z, r [m], p_field, tau_field [Pa] at that point and
        the keys of :func:`analysis.mohr.ring_shear_tester`) and 'notes'.
    """
    loc = locus_from_fits(yield_locus, locus_choice)
    out = {
        "label": LABEL,
        "locus": locus_choice,
        "notes": [],
        "locus_form": {"linear": "tau = c + m p", "origin": "tau = mu p", "quadratic": "tau = mu p + b p^2"}[
            locus_choice
        ],
        "coefficients": list(loc.coefficients) if loc else None,
        "levels": [],
    }
    if loc is None:
        out["notes"].append(f"the {locus_choice} locus fit failed: no ring-shear-tester " "numbers.")
    H = band.fill_height
    pts = (run.r, run.z)
    interp = {
        k: RegularGridInterpolator(pts, run.fields[k], bounds_error=False, fill_value=np.nan)
        for k in ("p", "tau", "density")
    }
    r_lo = float(run.geometry["r_inner"])
    r_hi = float(run.geometry["r_outer"])
    for frac in depth_fractions:
        z = H * (1.0 - float(frac)) if math.isfinite(H) else float("nan")
        r = band.R_c_at(z) if math.isfinite(z) else float("nan")
        if math.isfinite(r):
            r = min(max(r, r_lo), r_hi)
        vals = {
            k: float(f([[r, z]])[0]) if math.isfinite(r) and math.isfinite(z) else float("nan")
            for k, f in interp.items()
        }
        level = {
            "depth_fraction": float(frac),
            "depth": H * float(frac),
            "z": z,
            "r": r,
            "p_field": vals["p"],
            "tau_field": abs(vals["tau"]),
        }
        rst = None
        if loc is not None and math.isfinite(vals["p"]) and vals["p"] > 0:
            try:
                rst = ring_shear_tester(loc, vals["p"], vals["density"])
            except ValueError as exc:
                out["notes"].append(f"depth {frac:g} H: {exc}")
        if rst is None:
            rst = {
                k: float("nan")
                for k in (
                    "sigma_pre",
                    "tau_pre",
                    "sigma1",
                    "sigma2",
                    "sigma_c",
                    "ffc",
                    "phi_e_deg",
                    "phi_lin_deg",
                    "cohesion",
                    "tensile_strength",
                )
            }
            rst["flowability"] = "undefined"
            rst["bulk_density"] = vals["density"]
        level.update(rst)
        level.update(ffc_range(yield_locus, locus_choice, level["sigma1"], level["ffc"]))
        level["ffc_infinite"] = bool(math.isinf(level["ffc"]))
        out["levels"].append(level)
    if any(lv["ffc_infinite"] for lv in out["levels"]):
        out["notes"].append(
            "sigma_c = 0 (the locus passes through or below the origin): "
            "ffc is infinite, written as null in summary.json with "
            "ffc_infinite = true; Jenike class 'free-flowing'."
        )
    return out
