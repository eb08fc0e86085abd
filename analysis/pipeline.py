"""One run: analyse it, build summary.json, yield_locus.csv and the figures."""

import csv
import io
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .band import fit_shear_band
from .consolidation import DEPTH_FRACTIONS, consolidation_levels
from .locus import CLASS_FACTORS, INERTIAL_LIMIT, MU_REFERENCE, yield_locus
from .rundir import KIND_MOBILE
from .selection import NU_SURFACE, bulk_mask

SCHEMA_VERSION = 1

#: figure file -> caption, in report order.
FIGURES = {
    "yield_locus.png": "Yield locus |τ|(p) of the sheared bins, coloured by strain-rate " "class (cf. paper Fig. 2)",
    "field_maps.png": "Maps in (r, z) of ω/Ω_o, γ̇, p and μ = |τ|/p",
    "surface_profile.png": "Surface angular-velocity profile with its erf fit",
    "band_profile.png": "Band centre R_c(z) and width W(z)",
    "particles_top.png": "Top view coloured by displacement per second (cf. paper Fig. 1)",
    "particles_front.png": "Front view coloured by displacement per second " "(cf. paper Fig. 1)",
}


@dataclass
class AnalysisOptions:
    """Choices of the analysis; None means the documented default.

    gamma_dot_c [1/s] (default 0.12 x f_rotation / 0.01 1/s, doubled without the 1/2 in
    gamma_dot); wall_margin [m] (default 2w); nu_surface [1] (0.3); mu_reference [1]
    (0.15, paper Fig. 2); class_factors (gamma_dot classes as multiples of gamma_dot_c);
    inertial_limit [1] (1e-2); depth_fractions (consolidation levels as depth / H);
    rst_locus ('linear', 'origin' or 'quadratic'); figures (render PNGs).
    """

    gamma_dot_c: Optional[float] = None
    wall_margin: Optional[float] = None
    nu_surface: float = NU_SURFACE
    mu_reference: float = MU_REFERENCE
    class_factors: tuple = CLASS_FACTORS
    inertial_limit: float = INERTIAL_LIMIT
    depth_fractions: tuple = DEPTH_FRACTIONS
    rst_locus: str = "linear"
    figures: bool = True


@dataclass
class Analysis:
    """Everything derived from one run (see :func:`analyse`)."""

    run: object
    options: AnalysisOptions
    mask: np.ndarray
    locus: object
    band: object
    rst: dict
    notes: list = field(default_factory=list)

    @property
    def summary(self):
        """summary.json content (before NaN/inf -> null), see :func:`summary_dict`."""
        return summary_dict(self)


def analyse(run, options=None):
    """Yield locus, shear band and ring-shear-tester numbers of ``run``.

    Args:
        run: :class:`analysis.rundir.Run` (from :func:`analysis.load_run`).
        options: :class:`AnalysisOptions` or None for the defaults.

    Returns:
        :class:`Analysis`.
    """
    opt = options or AnalysisOptions()
    margin = opt.wall_margin if opt.wall_margin is not None else 2.0 * run.width
    loc = yield_locus(run, opt.gamma_dot_c, margin, opt.nu_surface, opt.class_factors, opt.inertial_limit)
    band = fit_shear_band(run, margin, opt.nu_surface)
    rst = consolidation_levels(run, band, loc, opt.depth_fractions, opt.rst_locus)
    notes = list(run.notes) + loc.notes + band.notes + rst["notes"]
    if band.fill_height_source != "run_stats.json":
        notes.append(
            "fill height estimated from the volume-fraction field (run_stats.json " "has no usable fill_height)."
        )
    return Analysis(
        run=run, options=opt, mask=bulk_mask(run, margin, opt.nu_surface), locus=loc, band=band, rst=rst, notes=notes
    )


def _stat(stats, key):
    v = (stats or {}).get(key)
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def summary_dict(a):
    """Headline numbers under stable keys, SI units (angles with _deg in degrees).

    NaN and infinity become null in summary.json; ``notes`` says why.
    """
    run, loc, band = a.run, a.locus, a.band
    o, lin, q, pw = loc.origin, loc.linear, loc.quadratic, loc.power_law
    s = band.surface
    stats = run.run_stats
    mid = a.rst["levels"][len(a.rst["levels"]) // 2] if a.rst["levels"] else {}
    out = {
        "schema_version": SCHEMA_VERSION,
        "run_dir": run.name,  # the directory name only: the file reads the same on any machine
        "run_name": run.name,
        "host": run.host,
        "preset": run.config.get("preset"),
        "kc_ratio": run.kc_ratio,
        "material": dict(run.config.get("material", {})),
        "f_rotation": float(run.config["f_rotation"]),
        "omega_drive": run.omega_drive,
        "mean_radius": run.mean_radius,
        "material_density": run.material_density,
        "coarse_graining_width": run.width,
        "gamma_dot_c": loc.gamma_dot_c,
        "strain_rate_half": run.strain_rate_half,
        "strain_rate_classes": list(loc.class_thresholds),
        "wall_margin": loc.wall_margin,
        "nu_surface": loc.nu_surface,
        "mu_reference": a.options.mu_reference,
        "mu_macro": o.params["mu"],
        "mu_macro_err": o.errors["mu"],
        "mu_macro_err_ols": o.errors_ols["mu"],
        "mu_macro_r2": o.r2,
        "mu_median": loc.mu_median,
        "linear_slope": lin.params["slope"],
        "linear_slope_err": lin.errors["slope"],
        "linear_intercept": lin.params["intercept"],
        "linear_intercept_err": lin.errors["intercept"],
        "linear_r2": lin.r2,
        "nonlinear_form": q.form,
        "nonlinear_mu": q.params["mu"],
        "nonlinear_mu_err": q.errors["mu"],
        "nonlinear_b": q.params["b"],
        "nonlinear_b_err": q.errors["b"],
        "nonlinear_r2": q.r2,
        "power_law_A": pw.params["A"],
        "power_law_A_err": pw.errors["A"],
        "power_law_n": pw.params["n"],
        "power_law_n_err": pw.errors["n"],
        "power_law_r2": pw.r2,
        "locus_correlation_factor": loc.correlation_factor,
        "n_locus_points": loc.n_used,
        "n_high_inertia": loc.n_high_inertia,
        "inertial_number_max": loc.inertial_max,
        "inertial_number_limit": a.options.inertial_limit,
        "R_c_surface": s.R_c,
        "R_c_surface_err": s.R_c_err,
        "W_surface": s.W,
        "W_surface_err": s.W_err,
        "R_c_surface_inside": s.centre_inside,
        "corotating_fraction": band.corotating,
        "z_surface_slab": s.z,
        "surface_fit_rms": s.rms,
        "band_correlation_factor": band.correlation_factor,
        "fill_height": band.fill_height,
        "fill_height_source": band.fill_height_source,
        "R_c_fenistein": band.R_c_fenistein,
        "R_c_fenistein_rel_diff": band.R_c_fenistein_rel_diff,
        "band_slabs": [
            {
                "z": b.z,
                "R_c": b.R_c,
                "R_c_err": b.R_c_err,
                "W": b.W,
                "W_err": b.W_err,
                "rms": b.rms,
                "n": b.n,
                "ok": b.ok,
                "inside": b.centre_inside,
            }
            for b in band.slabs
        ],
        "n_particles": _stat(stats, "n_particles"),
        "n_wall_particles": _stat(stats, "n_wall_particles"),
        "steps": _stat(stats, "steps"),
        "wall_time_s": _stat(stats, "wall_time_s"),
        "particle_steps_per_s": _stat(stats, "particle_steps_per_s"),
        "threads": _stat(stats, "threads"),
        "ring_shear_tester": a.rst,
    }
    for key in (
        "sigma1",
        "sigma2",
        "sigma_c",
        "ffc",
        "flowability",
        "phi_e_deg",
        "phi_lin_deg",
        "cohesion",
        "tensile_strength",
        "bulk_density",
        "sigma_pre",
        "ffc_infinite",
        "ffc_lower",
        "ffc_upper",
        "ffc_determined",
    ):
        out["rst_" + key] = mid.get(key)
    out["rst_depth_fraction"] = mid.get("depth_fraction")
    out["notes"] = list(a.notes)
    return out


def locus_csv(a):
    """yield_locus.csv text: one row per bin used in the fits.

    Columns: r, z [m]; p, tau [Pa]; strain_rate [1/s]; inertial_number [1]; class (lower
    bound gamma_dot_i of the bin's strain-rate class [1/s]); mu_local = tau/p [1];
    density [kg/m^3]; p_err, tau_err [Pa] (empty when not in fields.npz); high_inertia
    (1 when I > the limit).
    """
    loc = a.locus
    cols = [
        "r",
        "z",
        "p",
        "tau",
        "strain_rate",
        "inertial_number",
        "class",
        "mu_local",
        "density",
        "p_err",
        "tau_err",
        "high_inertia",
    ]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    th = np.asarray(loc.class_thresholds)
    used = loc.points["used"]
    pts = {k: np.asarray(v)[used] for k, v in loc.points.items()}
    for i in range(int(np.count_nonzero(used))):
        row = [
            pts["r"][i],
            pts["z"][i],
            pts["p"][i],
            pts["tau"][i],
            pts["strain_rate"][i],
            pts["inertial_number"][i],
            th[pts["class_index"][i]],
            pts["tau"][i] / pts["p"][i],
            pts["density"][i],
            pts["p_err"][i],
            pts["tau_err"][i],
        ]
        w.writerow(
            [("" if not math.isfinite(float(x)) else f"{float(x):.8g}") for x in row]
            + [int(pts["inertial_number"][i] > a.options.inertial_limit)]
        )
    return buf.getvalue()


def render_figures(a):
    """PNG bytes of every figure, name -> bytes (names as in :data:`FIGURES`)."""
    from . import plots

    run = a.run
    figs = {
        "yield_locus.png": plots.plot_yield_locus(
            a.locus,
            a.options.mu_reference,
            f"{run.name}: kc/kp = {run.kc_ratio:g}, γ̇_c = {a.locus.gamma_dot_c:.3g} 1/s",
        ),
        "field_maps.png": plots.plot_field_maps(run, a.band, a.mask, a.locus.gamma_dot_c, a.options.nu_surface),
        "surface_profile.png": plots.plot_surface_profile(run, a.band, a.mask),
        "band_profile.png": plots.plot_band(run, a.band),
    }
    if run.particles is not None and np.any(run.particles["kind"] == KIND_MOBILE):
        top, front = plots.plot_particle_views(run)
        figs["particles_top.png"] = top
        figs["particles_front.png"] = front
    return {name: plots.png_bytes(fig) for name, fig in figs.items()}
