"""Publish a kc sweep: ``/usr/bin/python3 -m analysis.results SWEEP_DIR --out docs/results/NAME``.

SWEEP_DIR is what ``scenarios/split_bottom.py --kc-ratios ...`` writes: one run directory per kc
value (``kc_*``), each possibly with ``sensitivity/<variant>/`` (``--sensitivity 1``). Only
finished runs are published: a run is finished when it has ``run_stats.json`` (both hosts write it
last). A run that is still going (or was stopped) already has a ``fields.npz`` from its last
checkpoint, averaged over part of the window only; it is listed under ``unfinished`` in sweep.json
and skipped, unless ``--include-unfinished`` asks for a preliminary look (then labelled as such).
Written to ``--out`` (small files only, no particle dumps):

* ``kc_<x>/``: summary.json, yield_locus.csv, report.md and the figures of each run;
* ``comparison/``: comparison.md/json and the overlay of all loci and bands;
* ``sweep.json`` and ``tables.md``: the headline numbers of every run side by side, the
  sensitivity tables — coarse-graining width (w/2, w, 2w), strain-rate threshold (γ̇_c × 0.25,
  0.5, 1, 2, 4, with the shear length t_av·γ̇_c) and averaging window (each half against the
  whole) — and the locus by pressure class (median |τ|/p and the mean excess strength
  |τ| − μ_0 p over the kc = 0 locus, at γ̇_c, γ̇_c/2 and γ̇_c/4, the same classes for every run):
  where in p the adhesive strength sits;
* ``loci_by_threshold.png``: all loci at γ̇_c and at γ̇_c/4 with their class means.

Everything is computed by the same :func:`analysis.analyse` as ``python3 -m analysis``; the tables
are machine-written so that docs/RESULTS.md can quote them without copying numbers by hand.
"""

import argparse
import glob
import json
import math
import os
import shutil
import sys

import numpy as np

from .band import COROTATING_THRESHOLD
from .mohr import ffc_text
from .compare import write_comparison
from .errors import AnalysisInputError
from .output import dumps_json, write_files
from .pipeline import AnalysisOptions, analyse
from .published import load_published
from .report import run_outputs
from .rundir import load_run

VARIANTS = ("w0.5", "w2", "first_half", "second_half")
# γ̇_c factors of the threshold table; 0.25 for the strongly adhesive runs, whose wide bands reach
# γ̇_c only near the split (the shear length t_av·γ̇ is then ≈ 1 on the reduced preset's window)
THRESHOLD_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
PRESSURE_FACTORS = (0.25, 0.5, 1.0)  # γ̇_c factors of the pressure-class table
LOCI_FIGURE = "loci_by_threshold.png"  # all loci at γ̇_c and at γ̇_c/4, with the class means
LOCI_FIGURE_FACTORS = (1.0, 0.25)
PRESSURE_CLASSES = 5  # equal classes over (0, p_max] of the sweep, widths rounded up to 10 Pa
KEEP = (
    "summary.json",
    "yield_locus.csv",
    "report.md",
    "yield_locus.png",
    "band_profile.png",
    "field_maps.png",
    "surface_profile.png",
    "particles_front.png",
)


def _num(x, fmt=".3g"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _pm(x, e, fmt=".3g"):
    if x is None or not math.isfinite(x):
        return "–"
    return f"{x:{fmt}} ± {e:.1g}" if e is not None and math.isfinite(e) else f"{x:{fmt}}"


def row_of(summary, stats=None):
    """The numbers of one analysed run that the tables show (SI)."""
    s = summary
    row = {
        k: s.get(k)
        for k in (
            "kc_ratio",
            "mu_macro",
            "mu_macro_err",
            "linear_slope",
            "linear_slope_err",
            "linear_intercept",
            "linear_intercept_err",
            "nonlinear_mu",
            "nonlinear_b",
            "nonlinear_b_err",
            "n_locus_points",
            "inertial_number_max",
            "R_c_surface",
            "R_c_surface_err",
            "W_surface",
            "W_surface_err",
            "R_c_fenistein",
            "R_c_fenistein_rel_diff",
            "fill_height",
            "gamma_dot_c",
            "coarse_graining_width",
            "rst_sigma1",
            "rst_sigma_c",
            "rst_ffc",
            "rst_ffc_lower",
            "rst_ffc_upper",
            "rst_ffc_determined",
            "rst_phi_e_deg",
            "rst_cohesion",
            "rst_bulk_density",
            "R_c_surface_inside",
            "corotating_fraction",
        )
    }
    slabs = [b for b in s.get("band_slabs", []) if b.get("ok")]
    if slabs:
        low = min(slabs, key=lambda b: b["z"])
        row.update(
            R_c_bottom=low["R_c"], W_bottom=low["W"], z_bottom_slab=low["z"], R_c_bottom_inside=low.get("inside")
        )
    if stats:
        row.update(
            wall_time_s=stats.get("wall_time_s"),
            cpu_time_s=stats.get("cpu_time_s"),
            cpu_time_from_step=stats.get("cpu_time_from_step"),
            particle_steps_per_s=stats.get("particle_steps_per_s"),
            threads=stats.get("threads"),
            n_particles=stats.get("n_particles"),
            n_wall_particles=stats.get("n_wall_particles"),
        )
    return row


def _load_variant(run_dir, name):
    d = os.path.join(run_dir, "sensitivity", name)
    if not os.path.isfile(os.path.join(d, "fields.npz")):
        return None
    # The variant has the main run's particles and statistics (same run, other averager): copy
    # run_stats.json so that the band analysis uses the same measured fill height.
    src = os.path.join(run_dir, "run_stats.json")
    if os.path.isfile(src) and not os.path.isfile(os.path.join(d, "run_stats.json")):
        shutil.copyfile(src, os.path.join(d, "run_stats.json"))
    return load_run(d)


def run_is_finished(run):
    """True when the run wrote run_stats.json, the last file of a finished run (either host);
    :func:`load_run` has read it into ``run.run_stats``."""
    return run.run_stats is not None


def _unfinished_entry(run):
    """What sweep.json says about a run that has fields but no run_stats.json."""
    md = run.metadata
    return {
        "run": os.path.basename(run.path.rstrip("/")),
        "kc_ratio": run.kc_ratio,
        "averaged_from": md.get("t_start"),
        "averaged_until": md.get("t_end"),
        "planned_t_end": float(run.config["t_end"]),
        "n_snapshots": md.get("n_snapshots"),
    }


def _kept_published(out_dir, kc_ratios, say):
    """The runs already published in ``out_dir`` (kc_*/summary.json + yield_locus.csv) whose kc/kp
    is not among ``kc_ratios``, with their rows of the earlier sweep.json (sensitivity tables)."""
    old = {}
    path = os.path.join(out_dir, "sweep.json")
    if os.path.isfile(path):
        try:
            with open(path) as f:
                old = json.load(f)
        except (OSError, ValueError) as e:
            raise AnalysisInputError(f"{path}: unreadable ({e}); --keep-published needs it or none")
    kept = []
    for d in sorted(glob.glob(os.path.join(out_dir, "kc_*"))):
        if not os.path.isfile(os.path.join(d, "summary.json")):
            continue
        pa = load_published(d)
        if any(math.isclose(pa.kc_ratio, k, rel_tol=1e-9, abs_tol=1e-12) for k in kc_ratios):
            continue  # analysed again from the sweep directory
        rows = {
            key: [
                r
                for r in old.get(key, [])
                if isinstance(r, dict)
                and r.get("kc_ratio") is not None
                and math.isclose(r["kc_ratio"], pa.kc_ratio, abs_tol=1e-12)
            ]
            for key in ("width", "threshold", "window")
        }
        say(f"kc/kp = {pa.kc_ratio:g}: kept from its published files in {d}")
        kept.append((pa, rows))
    return kept


def publish(
    sweep_dir,
    out_dir,
    figures=True,
    say=print,
    include_unfinished=False,
    keep_published=False,
    pressure_class_width=None,
):
    """Analyse every finished kc_* run of ``sweep_dir`` and write the published files to ``out_dir``.
    Unfinished runs (fields.npz but no run_stats.json) are skipped and listed in sweep.json under
    ``unfinished``; with ``include_unfinished`` they are analysed too, and ``preliminary`` in their
    row says so. With ``keep_published``, runs already published in ``out_dir`` that the sweep
    directory does not hold (their run directory is gone) stay in the tables and the comparison
    from their published files (``published_only`` in their row). ``pressure_class_width`` [Pa]
    fixes the width of the pressure classes (default: five equal classes up to the largest p,
    :func:`pressure_edges`). Returns the sweep dictionary (also written to sweep.json)."""
    lo, hi = PRESSURE_CLASS_WIDTH_RANGE
    if pressure_class_width is not None and not (lo <= pressure_class_width <= hi):  # NaN fails too
        raise AnalysisInputError(f"--pressure-class-width must be in [{lo:g}, {hi:g}] Pa, got {pressure_class_width}")
    loaded = sorted(
        (
            load_run(d)
            for d in glob.glob(os.path.join(sweep_dir, "kc_*"))
            if os.path.isfile(os.path.join(d, "fields.npz"))
        ),
        key=lambda r: r.kc_ratio,
    )
    unfinished = [r for r in loaded if not run_is_finished(r)]
    unfinished_entries = [_unfinished_entry(r) for r in unfinished]
    for u in unfinished_entries:
        say(
            f"kc/kp = {u['kc_ratio']:g}: not finished (no run_stats.json; averaged over "
            f"[{_num(u['averaged_from'])}, {_num(u['averaged_until'])}] s of the planned end "
            f"{_num(u['planned_t_end'])} s): " + ("included as preliminary" if include_unfinished else "skipped")
        )
    runs = loaded if include_unfinished else [r for r in loaded if run_is_finished(r)]
    kept = _kept_published(out_dir, [r.kc_ratio for r in runs], say) if keep_published else []
    if not runs and not kept:
        what = (
            f"; unfinished (no run_stats.json): {', '.join(u['run'] for u in unfinished_entries)}"
            " (--include-unfinished analyses them as preliminary)"
            if unfinished
            else ""
        )
        raise AnalysisInputError(
            f"{sweep_dir}: no finished kc_* run directory (with fields.npz and " f"run_stats.json) inside{what}"
        )
    opts = AnalysisOptions(figures=figures)
    analyses = [analyse(r, opts) for r in runs]
    # The sweep directory's name, not its path: the published files read the same on any machine.
    sweep = {
        "sweep_dir": os.path.basename(os.path.normpath(sweep_dir)),
        "runs": [],
        "width": [],
        "threshold": [],
        "window": [],
        "unfinished": unfinished_entries,
    }
    points = []  # (kc/kp, γ̇_c factor, p, |τ|) for the pressure-class table
    for r, a in zip(runs, analyses):
        files = run_outputs(a, keep=KEEP)  # its report links only the figures published
        sub = os.path.join(out_dir, os.path.basename(r.path.rstrip("/")))
        write_files(sub, files)
        base = row_of(a.summary, r.run_stats)
        base["preliminary"] = not run_is_finished(r)
        sweep["runs"].append(base)
        say(f"kc/kp = {r.kc_ratio:g}: mu_macro = {_num(base['mu_macro'], '.4g')}, R_c = {_num(base['R_c_surface'])} m")
        # Strain-rate threshold classes: the same fields, other γ̇_c.
        g0 = a.summary["gamma_dot_c"]
        t_av = float(r.metadata["t_end"]) - float(r.metadata["t_start"])  # the averaged window
        for f in THRESHOLD_FACTORS:
            af = analyse(r, AnalysisOptions(gamma_dot_c=f * g0, figures=False))
            sweep["threshold"].append(
                dict(row_of(af.summary), factor=f, shear_length=t_av * f * g0 if g0 is not None else None)
            )
            if f in PRESSURE_FACTORS:
                points.append((r.kc_ratio, f, af.locus.used("p"), af.locus.used("tau")))
        # Coarse-graining width and averaging window: the sensitivity averagers of the same run.
        for name in VARIANTS:
            vr = _load_variant(r.path, name)
            if vr is None:
                continue
            av = analyse(vr, AnalysisOptions(figures=False))
            row = dict(
                row_of(av.summary),
                variant=name,
                t_avg_start=float(vr.config["t_avg_start"]),
                t_end=float(vr.config["t_end"]),
            )
            row["kc_ratio"] = r.kc_ratio
            sweep["width" if name.startswith("w") else "window"].append(row)
    for pa, rows in kept:
        # yield_locus.csv holds the points at γ̇_c only: factor 1 of the pressure classes
        points.append((pa.kc_ratio, 1.0, pa.locus.used("p"), pa.locus.used("tau")))
        base = row_of(pa.summary, pa.summary)  # summary.json holds the run statistics too
        base.update(preliminary=False, published_only=True)
        sweep["runs"].append(base)
        for key in ("width", "threshold", "window"):
            sweep[key].extend(rows[key])
    order = sorted(
        range(len(runs) + len(kept)),
        key=lambda i: runs[i].kc_ratio if i < len(runs) else kept[i - len(runs)][0].kc_ratio,
    )
    sweep["runs"] = [sweep["runs"][i] for i in order]
    for key in ("width", "threshold", "window"):
        sweep[key].sort(key=lambda r: r["kc_ratio"])
    sweep["pressure"] = pressure_classes(points, sweep["runs"], width=pressure_class_width)
    items = [
        (a, f"kc/kp = {r.kc_ratio:g}" + ("" if run_is_finished(r) else " (preliminary)"))
        for r, a in zip(runs, analyses)
    ] + [(pa, f"kc/kp = {pa.kc_ratio:g}") for pa, _ in kept]
    items = [items[i] for i in order]
    write_comparison(
        [a for a, _ in items], os.path.join(out_dir, "comparison"), [lab for _, lab in items], figures=figures
    )
    files = {"sweep.json": dumps_json(sweep), "tables.md": tables_markdown(sweep)}
    if figures:
        from . import plots

        g0 = next((r["gamma_dot_c"] for r in sweep["runs"] if r.get("gamma_dot_c")), None)
        files[LOCI_FIGURE] = plots.png_bytes(
            plots.plot_loci_by_threshold(points, sweep["pressure"], LOCI_FIGURE_FACTORS, g0)
        )
    write_files(out_dir, files)
    return sweep


PRESSURE_CLASS_WIDTH_RANGE = (1.0, 1.0e6)  # Pa, allowed --pressure-class-width


def pressure_edges(p_max, n_classes=PRESSURE_CLASSES, width=None):
    """Class edges [Pa]: ``n_classes`` equal classes from 0, each 10 Pa × an integer wide,
    the last one reaching ``p_max``; with ``width`` [Pa], classes of that width from 0 up to
    the first that reaches ``p_max`` (at least one)."""
    if width is not None:
        return [i * width for i in range(max(1, math.ceil(p_max / width)) + 1)]
    if not (p_max > 0 and math.isfinite(p_max)):
        return []
    step = 10.0 * math.ceil(p_max / n_classes / 10.0)
    return [i * step for i in range(n_classes + 1)]


def pressure_classes(points, runs, edges=None, width=None):
    """Rows of the pressure-class table from (kc/kp, factor, p, |τ|) point sets.

    Per class [p_lo, p_hi): n, median |τ|/p, mean p, mean |τ| and the mean excess |τ| − μ_0 p,
    with μ_0 the origin-fit μ_macro of the kc = 0 run of ``runs`` (None without one). The same
    edges for every run: ``edges`` [Pa], or :func:`pressure_edges` of the largest p (with
    ``width`` [Pa], if given)."""
    mu0 = next((r["mu_macro"] for r in runs if r["kc_ratio"] == 0 and r.get("mu_macro") is not None), None)
    if edges is None:
        p_max = max((float(np.max(p)) for _, _, p, _ in points if len(p)), default=0.0)
        edges = pressure_edges(p_max, width=width)
    rows = []
    for kc, factor, p, tau in sorted(points, key=lambda x: (x[0], x[1])):
        p, tau = np.asarray(p, float), np.asarray(tau, float)
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (p >= lo) & (p < hi) if hi < edges[-1] else (p >= lo) & (p <= hi)
            n = int(np.count_nonzero(m))
            row = {
                "kc_ratio": kc,
                "factor": factor,
                "p_lo": lo,
                "p_hi": hi,
                "n": n,
                "median_mu": None,
                "mean_p": None,
                "mean_tau": None,
                "mean_excess": None,
            }
            if n:
                row.update(
                    median_mu=float(np.median(tau[m] / p[m])),
                    mean_p=float(np.mean(p[m])),
                    mean_tau=float(np.mean(tau[m])),
                )
                if mu0 is not None:
                    row["mean_excess"] = row["mean_tau"] - mu0 * row["mean_p"]
            rows.append(row)
    return {"mu0": mu0, "edges": edges, "rows": rows}


def _rel(x, ref):
    if x is None or ref is None or not math.isfinite(x) or not math.isfinite(ref) or ref == 0:
        return "–"
    return f"{100 * (x / ref - 1):+.1f} %"


def _mm(x):
    return None if x is None else 1e3 * x


def _mu_cells(r, ref):
    """μ_macro ± error | change against the main run of the same kc | number of bins."""
    return (
        f"{_pm(r['mu_macro'], r['mu_macro_err'], '.4f')} | {_rel(r['mu_macro'], ref[r['kc_ratio']])} | "
        f"{r['n_locus_points']}"
    )


def _extrapolated(r, key):
    """' (extrapolated)' when the fit put this band centre outside its r range."""
    return " (extrapolated)" if r.get(key) is False and r.get(key.replace("_inside", "")) is not None else ""


def _band_cells(r):
    return (
        f"{_num(_mm(r['R_c_surface']), '.1f')}{_extrapolated(r, 'R_c_surface_inside')} | "
        f"{_num(_mm(r['W_surface']), '.1f')}"
    )


def _unfinished_sentence(sweep):
    u = sweep.get("unfinished") or []
    if not u:
        return ""
    parts = [
        f"kc/kp = {x['kc_ratio']:g} (averaged until t = {_num(x['averaged_until'])} s of "
        f"{_num(x['planned_t_end'])} s)"
        for x in u
    ]
    return (
        "Not finished when these tables were written: " + ", ".join(parts) + "; rows marked "
        "'preliminary' are such runs, analysed on request. "
    )


def _kept_sentence(sweep):
    kept = [r for r in sweep["runs"] if r.get("published_only")]
    if not kept:
        return ""
    return (
        "Rows marked 'published' (kc/kp = " + ", ".join(f"{r['kc_ratio']:g}" for r in kept) + ") are "
        "kept from their earlier published files: their run directory is not in the source. "
    )


def tables_markdown(sweep):
    """tables.md: the sweep and the three sensitivity tables."""
    L = [
        "# Sweep tables (written by `python3 -m analysis.results`)",
        "",
        f"Source: sweep directory `{sweep['sweep_dir']}`. "
        + _unfinished_sentence(sweep)
        + _kept_sentence(sweep)
        + "μ_macro is the origin fit |τ| = μ p over the bins with "
        "γ̇ > γ̇_c (errors: least-squares standard errors from the residuals × the kernel's correlation factor, "
        "docs/PHYSICS.md §6.7); c and m are the linear fit |τ| = c + m p; "
        "b is the quadratic term of |τ| = μ p + b p²; R_c, W: erf fit of the surface band "
        "('extrapolated': R_c outside the fitted r range, no step inside the cell); "
        "FvH: Fenistein–van Hecke R_c at the measured filling height H; co-rotating: share of the bed above "
        f"the static bottom (r < R_s) with ω/Ω_o ≥ {COROTATING_THRESHOLD:g}.",
        "",
        "## Runs",
        "",
        "| kc/kp | μ_macro | m | c [Pa] | b [1/Pa] | points | I_max | R_c surface [mm] | W surface [mm] | "
        "R_c bottom [mm] | W bottom [mm] | co-rotating | FvH R_c [mm] | H [mm] | σ1 [Pa] | σc [Pa] | ffc | φe [°] | "
        "wall time [s] |",
        "|" + "---|" * 19,
    ]
    for r in sweep["runs"]:
        ffc = r.get("rst_ffc")
        L.append(
            f"| {r['kc_ratio']:g}{' (preliminary)' if r.get('preliminary') else ''}"
            f"{' (published)' if r.get('published_only') else ''} | {_pm(r['mu_macro'], r['mu_macro_err'], '.4f')} | "
            f"{_pm(r['linear_slope'], r['linear_slope_err'], '.4f')} | "
            f"{_pm(r['linear_intercept'], r['linear_intercept_err'])} | "
            f"{_pm(r['nonlinear_b'], r['nonlinear_b_err'])} | {r['n_locus_points']} | "
            f"{_num(r['inertial_number_max'])} | "
            f"{_pm(_mm(r['R_c_surface']), _mm(r['R_c_surface_err']), '.1f')}{_extrapolated(r, 'R_c_surface_inside')} | "
            f"{_pm(_mm(r['W_surface']), _mm(r['W_surface_err']), '.1f')} | "
            f"{_num(_mm(r.get('R_c_bottom')), '.1f')}{_extrapolated(r, 'R_c_bottom_inside')} | "
            f"{_num(_mm(r.get('W_bottom')), '.1f')} | "
            f"{_num(r.get('corotating_fraction'), '.2f')} | "
            f"{_num(_mm(r['R_c_fenistein']), '.1f')} | {_num(_mm(r['fill_height']), '.1f')} | "
            f"{_num(r['rst_sigma1'])} | {_num(r['rst_sigma_c'])} | "
            f"{ffc_text(ffc, r.get('rst_ffc_lower'), r.get('rst_ffc_upper'), r.get('rst_ffc_determined'))} | "
            f"{_num(r['rst_phi_e_deg'], '.1f')} | {_num(r.get('wall_time_s'), '.0f')} |"
        )
    ref = {r["kc_ratio"]: r["mu_macro"] for r in sweep["runs"]}
    L += [
        "",
        "## Coarse-graining width (same run, averagers with w/2 and 2w)",
        "",
        "| kc/kp | w [mm] | μ_macro | Δμ vs w = ⟨a⟩ | points | R_c surface [mm] | W surface [mm] |",
        "|" + "---|" * 7,
    ]
    for r in sorted(
        sweep["width"] + [dict(b, variant="w1") for b in sweep["runs"]],
        key=lambda x: (x["kc_ratio"], x["coarse_graining_width"]),
    ):
        L.append(
            f"| {r['kc_ratio']:g} | {_num(_mm(r['coarse_graining_width']), '.2f')} | {_mu_cells(r, ref)} | "
            f"{_band_cells(r)} |"
        )
    L += [
        "",
        "## Strain-rate threshold (same fields, γ̇_c × factor)",
        "",
        "Shear length: t_av·γ̇_c over the averaging window t_av (the paper: the critical state is established where it "
        "clearly exceeds 1).",
        "",
        "| kc/kp | factor | γ̇_c [1/s] | shear length | μ_macro | Δμ vs factor 1 | points | m | c [Pa] |",
        "|" + "---|" * 9,
    ]
    for r in sweep["threshold"]:
        L.append(
            f"| {r['kc_ratio']:g} | {r['factor']:g} | {_num(r['gamma_dot_c'])} | "
            f"{_num(r.get('shear_length'), '.2g')} | {_mu_cells(r, ref)} | "
            f"{_num(r['linear_slope'], '.4f')} | {_num(r['linear_intercept'])} |"
        )
    L += [
        "",
        "## Averaging window (same run, each half of [t_a, t_end])",
        "",
        "| kc/kp | window [s] | μ_macro | Δμ vs whole window | points | R_c surface [mm] | W surface [mm] |",
        "|" + "---|" * 7,
    ]
    for r in sweep["window"]:
        L.append(
            f"| {r['kc_ratio']:g} | [{r['t_avg_start']:.3g}, {r['t_end']:.3g}] | {_mu_cells(r, ref)} | "
            f"{_band_cells(r)} |"
        )
    pc = sweep.get("pressure") or {}
    if pc.get("rows"):
        mu0 = pc.get("mu0")
        L += [
            "",
            "## The locus by pressure class (same fields, γ̇ ≥ γ̇_c × factor)",
            "",
            "Median |τ|/p per class and the mean excess strength |τ| − μ_0 p over the kc = 0 locus "
            + (f"(μ_0 = {mu0:.4f}, its origin fit)" if mu0 is not None else "(no kc = 0 run: not given)")
            + ". Published-only runs have their γ̇_c points only. The shear length t_av·γ̇_c·factor "
            "(the paper's criterion: ≫ 1 for an established critical state) is in the threshold table.",
            "",
            "| kc/kp | factor | p [Pa] | points | median \\|τ\\|/p | mean p [Pa] | mean \\|τ\\| [Pa] | excess [Pa] |",
            "|" + "---|" * 8,
        ]
        for r in pc["rows"]:
            L.append(
                f"| {r['kc_ratio']:g} | {r['factor']:g} | {r['p_lo']:g}–{r['p_hi']:g} | {r['n']} | "
                f"{_num(r['median_mu'], '.3f')} | {_num(r['mean_p'], '.0f')} | {_num(r['mean_tau'], '.1f')} | "
                f"{_num(r['mean_excess'], '.1f')} |"
            )
    return "\n".join(L) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m analysis.results", description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir", help="directory with the kc_* run directories of one sweep")
    ap.add_argument("--out", required=True, help="where to write the published files (e.g. docs/results/quick)")
    ap.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    ap.add_argument(
        "--include-unfinished",
        action="store_true",
        help="also analyse runs without run_stats.json (still running or stopped), labelled preliminary",
    )
    ap.add_argument(
        "--keep-published",
        action="store_true",
        help="keep runs already published in --out whose run directory the sweep directory does "
        "not hold (from their summary.json and yield_locus.csv) in the tables and the comparison",
    )
    ap.add_argument(
        "--pressure-class-width",
        type=float,
        default=None,
        metavar="PA",
        help="width [Pa] of the pressure classes of the class table (1 to 1e6; default: five equal "
        "classes up to the sweep's largest p)",
    )
    ap.add_argument("-q", "--quiet", action="store_true")
    args = ap.parse_args(argv)
    try:
        publish(
            args.sweep_dir,
            args.out,
            figures=not args.no_figures,
            say=(lambda *a: None) if args.quiet else print,
            include_unfinished=args.include_unfinished,
            keep_published=args.keep_published,
            pressure_class_width=args.pressure_class_width,
        )
    except AnalysisInputError as exc:
        print(f"analysis.results: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
