"""Analysis of split-bottom ring-shear run directories (docs/RUN_DIRECTORY.md).

Typical use::

    import analysis
    run = analysis.load_run("results/quick")
    locus = analysis.yield_locus(run)            # points + fits, mu_macro = locus.origin
    band = analysis.fit_shear_band(run)          # R_c(z), W(z), surface, Fenistein
    a = analysis.analyse(run)                    # everything, then
    analysis.write_run_outputs(a)                # report.md, summary.json, csv, PNGs

Pure Mohr-circle functions live in :mod:`analysis.mohr` (re-exported below).
"""

from .band import ErfFit, ShearBand, erf_profile, fenistein_R_c, fit_erf_profile, fit_shear_band
from .compare import compare_runs, difference, write_comparison
from .consolidation import consolidation_levels, locus_from_fits
from .errors import AnalysisInputError
from .locus import (
    Fit,
    YieldLocus,
    fit_linear,
    fit_origin,
    fit_power_law,
    fit_quadratic,
    inertial_number,
    kernel_correlation_factor,
    yield_locus,
)
from .mohr import (
    MohrCircle,
    PolynomialLocus,
    effective_friction_angle,
    flow_function,
    flowability_class,
    linearised_locus,
    ring_shear_tester,
    steady_state_circle,
    tensile_strength,
    unconfined_yield_strength,
)
from .pipeline import Analysis, AnalysisOptions, analyse, locus_csv, summary_dict
from .report import report_markdown, run_outputs, write_run_outputs
from .rundir import Run, load_run
from .selection import bulk_mask, default_gamma_dot_c, estimate_fill_height, fill_height, surface_height

__all__ = [
    "AnalysisInputError",
    "Run",
    "load_run",
    "bulk_mask",
    "default_gamma_dot_c",
    "estimate_fill_height",
    "fill_height",
    "surface_height",
    "Fit",
    "YieldLocus",
    "yield_locus",
    "fit_origin",
    "fit_linear",
    "fit_quadratic",
    "fit_power_law",
    "inertial_number",
    "kernel_correlation_factor",
    "ErfFit",
    "ShearBand",
    "erf_profile",
    "fit_erf_profile",
    "fit_shear_band",
    "fenistein_R_c",
    "MohrCircle",
    "PolynomialLocus",
    "steady_state_circle",
    "unconfined_yield_strength",
    "effective_friction_angle",
    "linearised_locus",
    "tensile_strength",
    "flow_function",
    "flowability_class",
    "ring_shear_tester",
    "consolidation_levels",
    "locus_from_fits",
    "Analysis",
    "AnalysisOptions",
    "analyse",
    "summary_dict",
    "locus_csv",
    "report_markdown",
    "run_outputs",
    "write_run_outputs",
    "compare_runs",
    "difference",
    "write_comparison",
]
