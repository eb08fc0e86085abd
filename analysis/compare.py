"""Several runs side by side: a kc sweep, or our engine against YADE.

The first run is the reference. For every other run the differences of mu_macro, the
linear-fit slope, R_c and W at the surface are given with the combined standard
uncertainty sqrt(err_ref^2 + err_run^2), the z-score difference / combined and whether
|z| <= 2 ("consistent"); fill height and speed are compared without uncertainty.
"""

import math
import os

from .output import dumps_json, write_files
from .report import _table, fmt, pm

MM = 1e3
#: (summary key, error key or None, unit, scale for the table) of compared quantities.
COMPARED = (
    ("mu_macro", "mu_macro_err", "1", 1.0),
    ("linear_slope", "linear_slope_err", "1", 1.0),
    ("linear_intercept", "linear_intercept_err", "Pa", 1.0),
    ("nonlinear_b", "nonlinear_b_err", "1/Pa", 1.0),
    ("R_c_surface", "R_c_surface_err", "m", MM),
    ("W_surface", "W_surface_err", "m", MM),
    ("fill_height", None, "m", MM),
    ("R_c_fenistein", None, "m", MM),
)
ROW_KEYS = (
    "run_dir",
    "host",
    "preset",
    "kc_ratio",
    "mu_macro",
    "mu_macro_err",
    "mu_median",
    "linear_slope",
    "linear_slope_err",
    "linear_intercept",
    "linear_intercept_err",
    "nonlinear_b",
    "nonlinear_b_err",
    "R_c_surface",
    "R_c_surface_err",
    "W_surface",
    "W_surface_err",
    "fill_height",
    "R_c_fenistein",
    "n_locus_points",
    "n_high_inertia",
    "n_particles",
    "particle_steps_per_s",
    "rst_ffc",
    "rst_flowability",
)


def _f(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def difference(ref, other, err_ref=None, err_other=None):
    """other - ref with combined uncertainty.

    Returns dict: reference, value, difference, relative (difference / reference),
    combined_err (sqrt(err_ref^2 + err_other^2), NaN without errors), z_score and
    consistent (|z| <= 2; None without errors).
    """
    a, b = _f(ref), _f(other)
    d = b - a
    out = {
        "reference": a,
        "value": b,
        "difference": d,
        "relative": d / a if a not in (0.0,) and math.isfinite(a) else float("nan"),
    }
    if err_ref is None or err_other is None:
        out.update(combined_err=float("nan"), z_score=float("nan"), consistent=None)
        return out
    c = math.hypot(_f(err_ref), _f(err_other))
    z = d / c if c > 0 else float("nan")
    out.update(combined_err=c, z_score=z, consistent=(abs(z) <= 2.0) if math.isfinite(z) else None)
    return out


def compare_runs(analyses, labels=None):
    """Table and differences of several analyses (the first is the reference).

    Args:
        analyses: list of :class:`analysis.pipeline.Analysis` (or
            :class:`analysis.published.PublishedAnalysis`: anything with ``summary``).
        labels: names of the runs; default '<host>:<directory name>'.

    Returns:
        dict with 'reference' (label), 'runs' (one row of summary values per run) and
        'differences' (per non-reference run: label and, per compared quantity,
        :func:`difference`; plus 'speed_ratio' = particle_steps_per_s / reference's).
    """
    sums = [a.summary for a in analyses]
    if labels is None:
        labels = [f"{s['host'] or 'run'}:{s['run_name']}" for s in sums]
    rows = [dict(label=lab, **{k: s.get(k) for k in ROW_KEYS}) for lab, s in zip(labels, sums)]
    ref = sums[0]
    diffs = []
    for lab, s in zip(labels[1:], sums[1:]):
        q = {}
        for key, err, _, _ in COMPARED:
            q[key] = difference(ref.get(key), s.get(key), ref.get(err) if err else None, s.get(err) if err else None)
        speed = _f(s.get("particle_steps_per_s")) / _f(ref.get("particle_steps_per_s"))
        diffs.append({"label": lab, "reference": labels[0], "quantities": q, "speed_ratio": speed})
    return {"reference": labels[0], "runs": rows, "differences": diffs}


def comparison_markdown(comp, figure_names):
    """comparison.md text."""
    out = [
        "# Comparison of runs",
        "",
        f"Reference: `{comp['reference']}`. Differences are run − reference; the "
        "combined uncertainty is the root sum of squares of both standard errors; "
        "'consistent' means |difference| ≤ 2 combined uncertainties.",
        "",
        "## Runs",
        "",
    ]
    out.append(
        _table(
            [
                "run",
                "host",
                "kc/kp",
                "μ_macro",
                "median |τ|/p",
                "slope m",
                "intercept c [Pa]",
                "R_c surface [mm]",
                "W surface [mm]",
                "H [mm]",
                "R_c FvH [mm]",
                "locus points",
                "particles",
                "particle-steps/s",
                "ffc (mid level)",
            ],
            [
                [
                    r["label"],
                    fmt(r["host"]),
                    fmt(r["kc_ratio"]),
                    pm(r["mu_macro"], r["mu_macro_err"]),
                    fmt(r["mu_median"]),
                    pm(r["linear_slope"], r["linear_slope_err"]),
                    pm(r["linear_intercept"], r["linear_intercept_err"]),
                    pm(r["R_c_surface"], r["R_c_surface_err"], 4, MM),
                    pm(r["W_surface"], r["W_surface_err"], 4, MM),
                    fmt(r["fill_height"], 4, MM),
                    fmt(r["R_c_fenistein"], 4, MM),
                    fmt(r["n_locus_points"]),
                    fmt(r["n_particles"]),
                    fmt(r["particle_steps_per_s"]),
                    fmt(r["rst_ffc"]),
                ]
                for r in comp["runs"]
            ],
        )
    )
    out += ["", "## Differences to the reference", ""]
    rows = []
    for d in comp["differences"]:
        for key, _, unit, scale in COMPARED:
            q = d["quantities"][key]
            u = "mm" if unit == "m" else unit
            rows.append(
                [
                    d["label"],
                    key,
                    fmt(q["reference"], 4, scale),
                    fmt(q["value"], 4, scale),
                    fmt(q["difference"], 3, scale),
                    fmt(q["combined_err"], 2, scale),
                    fmt(q["z_score"], 3),
                    fmt(q["relative"], 3),
                    fmt(q["consistent"]),
                    u,
                ]
            )
        rows.append([d["label"], "particle_steps_per_s ratio", "1", fmt(d["speed_ratio"]), "", "", "", "", "", "1"])
    out.append(
        _table(
            [
                "run",
                "quantity",
                "reference",
                "run",
                "difference",
                "combined err",
                "z",
                "relative",
                "consistent",
                "unit",
            ],
            rows,
        )
    )
    out += ["", "## Figures", ""]
    for name in figure_names:
        out += [f"![{name}]({name})", ""]
    return "\n".join(out) + "\n"


def default_out_dir(run_dirs):
    """Default output folder of a comparison: '<parent of the first run>/comparison'."""
    first = os.path.abspath(os.fspath(run_dirs[0]))
    return os.path.join(os.path.dirname(first), "comparison")


def write_comparison(analyses, out_dir, labels=None, figures=True, mu_reference=0.15):
    """Write comparison.md, comparison.json and the overlay figures into ``out_dir``
    (all or nothing). Returns the written paths."""
    comp = compare_runs(analyses, labels)
    labs = [r["label"] for r in comp["runs"]]
    files = {}
    if figures:
        from . import plots

        files["comparison_yield_locus.png"] = plots.png_bytes(
            plots.plot_compare_loci([(lab, a.locus) for lab, a in zip(labs, analyses)], mu_reference)
        )
        files["comparison_band.png"] = plots.png_bytes(
            plots.plot_compare_band([(lab, a.band) for lab, a in zip(labs, analyses)])
        )
    files["comparison.json"] = dumps_json(comp)
    files["comparison.md"] = comparison_markdown(comp, [n for n in files if n.endswith(".png")])
    return write_files(out_dir, files)
