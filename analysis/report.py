"""report.md of one run, and writing all of its outputs."""

import math

from .band import COROTATING_THRESHOLD
from .mohr import ffc_text
from .output import dumps_json, write_files
from .pipeline import FIGURES, locus_csv, render_figures, summary_dict

MM = 1e3


def fmt(x, digits=4, scale=1.0):
    """Number for a table: '—' for None/NaN, 'inf' for infinity."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, str):
        return x
    try:
        f = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(f):
        return "—"
    if math.isinf(f):
        return "∞" if f > 0 else "−∞"
    if isinstance(x, int):
        return str(x)
    return f"{f * scale:.{digits}g}"


def pm(x, e, digits=4, scale=1.0):
    """'x ± e' with '—' for missing parts."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{fmt(x, digits, scale)} ± {fmt(e, 2, scale)}"


def _table(header, rows):
    header = [str(h).replace("|", "\\|") for h in header]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _flatten(d, prefix=""):
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _flatten(v, key + ".")
        else:
            yield key, v


def _slab_remark(b):
    """The fit's message, and 'extrapolated' for a successful fit with R_c outside its r range."""
    extra = ["extrapolated"] if b.ok and not b.centre_inside else []
    return "; ".join([b.message] * bool(b.message) + extra)


def report_markdown(a, figure_names, left_out=()):
    """Markdown of the report of :class:`analysis.pipeline.Analysis` ``a``.

    ``figure_names`` are the PNG files written beside it (a subset of FIGURES).
    """
    run, loc, band, s = a.run, a.locus, a.band, a.band.surface
    S = summary_dict(a)
    out = [f"# Split-bottom ring-shear run `{run.name}`", ""]
    out.append(
        f"Host `{run.host or '?'}`, preset `{run.config.get('preset', '?')}`, "
        f"kc/kp = {fmt(run.kc_ratio)}, f_rotation = "
        f"{fmt(float(run.config['f_rotation']))} 1/s (Ω_o = "
        f"{fmt(run.omega_drive)} rad/s). Run directory: `{run.name}`. "
        "All numbers SI unless a unit says otherwise; lengths in tables in mm."
    )
    out += ["", "## Headline results", ""]
    out.append(
        _table(
            ["quantity", "value", "unit"],
            [
                ["μ_macro (fit τ = μp)", pm(S["mu_macro"], S["mu_macro_err"]), "1"],
                ["median |τ|/p", fmt(S["mu_median"]), "1"],
                ["R_c at the surface", pm(S["R_c_surface"], S["R_c_surface_err"], 4, MM), "mm"],
                ["W at the surface", pm(S["W_surface"], S["W_surface_err"], 4, MM), "mm"],
                ["fill height H", f"{fmt(S['fill_height'], 4, MM)} ({S['fill_height_source']})", "mm"],
                ["R_c Fenistein–van Hecke", fmt(S["R_c_fenistein"], 4, MM), "mm"],
                ["(R_c − R_c,FvH)/R_c,FvH", fmt(S["R_c_fenistein_rel_diff"], 3), "1"],
                ["locus points (γ̇ ≥ γ̇_c)", fmt(S["n_locus_points"]), ""],
                ["bins with I > " + fmt(a.options.inertial_limit), fmt(S["n_high_inertia"]), ""],
                ["mobile particles", fmt(S["n_particles"]), ""],
                ["particle-steps per second", fmt(S["particle_steps_per_s"]), "1/s"],
            ],
        )
    )

    out += ["", "## Parameters (config.json)", ""]
    out.append(_table(["key", "value"], [[f"`{k}`", fmt(v, 6)] for k, v in _flatten(run.config)]))

    out += ["", "## Run statistics (run_stats.json)", ""]
    if run.run_stats is None:
        out.append("run_stats.json is absent.")
    else:
        st = run.run_stats
        out.append(
            _table(
                [
                    "mobile particles",
                    "wall particles",
                    "steps",
                    "wall time [s]",
                    "particle-steps/s",
                    "threads",
                    "fill height [mm]",
                    "host",
                ],
                [
                    [
                        fmt(st.get("n_particles")),
                        fmt(st.get("n_wall_particles")),
                        fmt(st.get("steps")),
                        fmt(st.get("wall_time_s")),
                        fmt(st.get("particle_steps_per_s")),
                        fmt(st.get("threads")),
                        fmt(st.get("fill_height"), 4, MM),
                        fmt(st.get("host")),
                    ]
                ],
            )
        )

    out += ["", "## Averaged fields (fields.npz)", ""]
    md = run.metadata
    out.append(
        _table(
            [
                "grid (nr × nz)",
                "Δr [mm]",
                "Δz [mm]",
                "kernel",
                "width w [mm]",
                "window [s]",
                "snapshots",
                "blocks",
                "stress forces",
                "γ̇ with ½",
            ],
            [
                [
                    f"{run.r.size} × {run.z.size}",
                    fmt(float(run.r[1] - run.r[0]), 3, MM),
                    fmt(float(run.z[1] - run.z[0]), 3, MM),
                    run.kernel or "?",
                    fmt(run.width, 3, MM),
                    f"{fmt(md.get('t_start'))} – {fmt(md.get('t_end'))}",
                    fmt(md.get("n_snapshots")),
                    fmt(md.get("n_blocks")),
                    fmt(md.get("stress_forces")),
                    fmt(run.strain_rate_half),
                ]
            ],
        )
    )

    out += ["", "## Yield locus", ""]
    out.append(
        f"Bins with γ̇ ≥ γ̇_c = {fmt(loc.gamma_dot_c)} 1/s (0.12 1/s scaled by "
        f"f_rotation / 0.01 1/s{'' if run.strain_rate_half else ', doubled: no ½ in γ̇'}), "
        f"at least {fmt(loc.wall_margin, 3, MM)} mm (2w) from the cylinders and the "
        f"bottom, with ν ≥ {fmt(loc.nu_surface)} and below the free surface, p > 0. "
        "Unweighted least squares; errors are OLS standard errors × "
        f"{fmt(loc.correlation_factor, 3)} for the kernel correlation of neighbouring "
        "bins (plain OLS error of μ_macro: "
        f"{fmt(S['mu_macro_err_ols'], 2)})."
    )
    out += ["", "Strain-rate classes (cf. paper Fig. 2):", ""]
    rows = []
    for k, g in enumerate(loc.class_thresholds):
        n = int((loc.points["class_index"] == k).sum())
        upper = fmt(loc.class_thresholds[k + 1]) if k + 1 < len(loc.class_thresholds) else "∞"
        rows.append([f"{fmt(g)} ≤ γ̇ < {upper}", n, "yes" if g >= loc.gamma_dot_c * (1 - 1e-12) else "no (shown only)"])
    out.append(_table(["class [1/s]", "bins", "fitted"], rows))
    out += ["", "Fits:", ""]
    fits = []
    for f in (loc.origin, loc.linear, loc.quadratic, loc.power_law):
        par = ", ".join(f"{k} = {pm(f.params[k], f.errors[k])}" for k in f.params)
        fits.append([f.form, par, fmt(f.r2), f.n, f.message or ""])
    out.append(_table(["form", "parameters (SI; b in 1/Pa, A in Pa, c in Pa)", "R²", "n", "remark"], fits))
    out += [
        "",
        "The non-linear form for adhesive runs is τ = μp + bp² (adhesion grows with "
        "the contact overlap and so with p, docs/PHYSICS.md §7.2); b > 0 means the locus "
        "bends upward. The power law is a second description.",
        "",
    ]
    out.append(
        f"Local inertial number I = γ̇ · 2⟨a⟩ · √(ρ_p/p) with ⟨a⟩ = "
        f"{fmt(run.mean_radius, 3, MM)} mm, ρ_p = {fmt(run.material_density)} "
        f"kg/m³: max I = {fmt(loc.inertial_max, 3)}; {loc.n_high_inertia} of "
        f"{loc.n_used} locus bins have I > {fmt(a.options.inertial_limit)} "
        "(flagged in yield_locus.csv)."
    )

    out += ["", "## Shear band", ""]
    out.append(
        "erf fits ω/Ω_o = ½ + ½ erf((r − R_c)/W) in each grid row (slab) of the "
        "bulk; errors from curve_fit × "
        f"{fmt(band.correlation_factor, 3)} (kernel correlation along r)."
    )
    out += [
        "",
        _table(
            ["", "z [mm]", "R_c [mm]", "W [mm]", "RMS residual", "points"],
            [
                [
                    "surface slab",
                    fmt(s.z, 4, MM),
                    pm(s.R_c, s.R_c_err, 4, MM),
                    pm(s.W, s.W_err, 4, MM),
                    fmt(s.rms, 3),
                    s.n,
                ]
            ],
        ),
    ]
    out += [
        "",
        f"Fenistein–van Hecke 1 − R_c/R_s = (H/R_s)^(5/2) with H = "
        f"{fmt(band.fill_height, 4, MM)} mm ({band.fill_height_source}) and R_s = "
        f"{fmt(float(run.geometry['r_split']), 4, MM)} mm gives R_c = "
        f"{fmt(band.R_c_fenistein, 4, MM)} mm; measured/predicted − 1 = "
        f"{fmt(band.R_c_fenistein_rel_diff, 3)}.",
        "",
        f"Share of the bed above the static bottom (r < R_s) that turns with the outer "
        f"cylinder (ω/Ω_o ≥ {COROTATING_THRESHOLD:g}, volume-weighted over the bulk): "
        f"{fmt(band.corotating, 3)}.",
        "",
        "Per slab (remark 'extrapolated': R_c outside the fitted r range, no step " "inside the cell):",
        "",
    ]
    out.append(
        _table(
            ["z [mm]", "R_c [mm]", "W [mm]", "RMS residual", "points", "remark"],
            [
                [
                    fmt(b.z, 4, MM),
                    pm(b.R_c, b.R_c_err, 4, MM),
                    pm(b.W, b.W_err, 4, MM),
                    fmt(b.rms, 3),
                    b.n,
                    _slab_remark(b),
                ]
                for b in band.slabs
            ],
        )
    )

    rst = a.rst
    out += ["", "## Ring-shear-tester quantities (from the critical-state locus)", ""]
    coef = rst["coefficients"]
    out.append(
        rst["label"]
        + f" Locus used: {rst['locus']} fit, {rst['locus_form']}"
        + (f", coefficients (Pa, 1, 1/Pa…) = {', '.join(fmt(c) for c in coef)}." if coef else " (failed).")
    )
    out += [
        "",
        "Consolidation levels are depths d = f·H below the surface; the steady-"
        "state point is taken in the band (r = R_c(z)), σ_pre = p there. σ1, σ2: "
        "Mohr circle through the steady-state point tangent to the locus; σ_c: Mohr "
        "circle through the origin tangent to the locus; ffc = σ1/σ_c (in brackets: its range for "
        "the locus intercept c ± 2 standard errors; '> x' when c − 2σ_c ≤ 0, i.e. the cohesion is "
        "not significant and ffc only bounded below) with Jenike's "
        "classes (<1 not flowing, 1–2 very cohesive, 2–4 cohesive, 4–10 easy-flowing, "
        ">10 free-flowing); φ_e: line through the origin tangent to the steady-state "
        "circle; φ_lin, τ_c: angle and intercept of the locus linearised at σ_pre; "
        "σ_t: its intercept with τ = 0 on the tensile side; bulk density from the "
        "density field.",
        "",
    ]
    out.append(
        _table(
            [
                "depth/H",
                "z [mm]",
                "r [mm]",
                "σ_pre [Pa]",
                "σ1 [Pa]",
                "σ2 [Pa]",
                "σ_c [Pa]",
                "ffc",
                "flowability",
                "φ_e [°]",
                "φ_lin [°]",
                "τ_c [Pa]",
                "σ_t [Pa]",
                "ρ_b [kg/m³]",
            ],
            [
                [
                    fmt(lv["depth_fraction"]),
                    fmt(lv["z"], 4, MM),
                    fmt(lv["r"], 4, MM),
                    fmt(lv["sigma_pre"]),
                    fmt(lv["sigma1"]),
                    fmt(lv["sigma2"]),
                    fmt(lv["sigma_c"]),
                    ffc_text(lv["ffc"], lv.get("ffc_lower"), lv.get("ffc_upper"), lv.get("ffc_determined")),
                    lv["flowability"],
                    fmt(lv["phi_e_deg"]),
                    fmt(lv["phi_lin_deg"]),
                    fmt(lv["cohesion"]),
                    fmt(lv["tensile_strength"]),
                    fmt(lv["bulk_density"]),
                ]
                for lv in rst["levels"]
            ],
        )
    )

    out += ["", "## Figures", ""]
    for name, caption in FIGURES.items():
        if name in figure_names:
            out += [f"### {caption}", "", f"![{caption}]({name})", ""]
    if left_out:
        out += [
            "Not published with this report (rerun `python3 -m analysis RUN_DIR` on the run "
            "directory for them): " + ", ".join(f"`{n}`" for n in left_out) + ".",
            "",
        ]
    elif "particles_top.png" not in figure_names:
        out += [
            "Particle views skipped: "
            + ("particles.npz is absent." if run.particles is None else "figures disabled or no mobile particles."),
            "",
        ]

    out += ["## Notes", ""]
    out += [f"- {n}" for n in a.notes] or ["- none"]
    out += [
        "",
        "## Files",
        "",
        "- `summary.json`: headline numbers (null = undefined or infinite, see notes)",
        "- `yield_locus.csv`: the bins used in the fits",
    ] + [f"- `{n}`" for n in figure_names]
    return "\n".join(out) + "\n"


def run_outputs(a, keep=None):
    """All outputs of one analysis as name -> bytes/str (nothing written). With ``keep`` (names),
    only those files; the report then links only the figures kept and names the ones left out."""
    figs = render_figures(a) if a.options.figures else {}
    if keep is not None:
        left_out = [n for n in figs if n not in keep]
        figs = {n: v for n, v in figs.items() if n in keep}
    else:
        left_out = []
    files = dict(figs)
    files["yield_locus.csv"] = locus_csv(a)
    files["summary.json"] = dumps_json(summary_dict(a))
    files["report.md"] = report_markdown(a, list(figs), left_out)
    if keep is not None:
        files = {n: v for n, v in files.items() if n in keep}
    return files


def write_run_outputs(a, out_dir=None):
    """Render and write report.md, summary.json, yield_locus.csv and PNGs (all or
    nothing) into ``out_dir`` (default: the run directory). Returns the paths."""
    return write_files(out_dir or a.run.path, run_outputs(a))
