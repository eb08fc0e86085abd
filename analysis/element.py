"""``python3 -m analysis.element RUN_DIR [RUN_DIR ...] --out DIR [--split-bottom DIR]``.

Element tests (``scenarios/simple_shear.py`` run directories, ours or YADE's) into μ(I) and φ(I)
(``analysis/rheology.py``): element_test.md (every run, the fits, and the split-bottom band at the
same inertial number), element_test.json, mu_I.png and phi_I.png in --out. Bad input: one line on
stderr, exit status 2, nothing written.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402
import numpy as np  # noqa: E402

from .errors import AnalysisInputError  # noqa: E402
from .output import dumps_json, write_files  # noqa: E402
from .plots import png_bytes  # noqa: E402
from .rheology import MODELS, group_runs, load_element_run, load_split_bottom  # noqa: E402

EXIT_BAD_INPUT = 2
COLOURS = (
    "tab:blue",
    "tab:red",
    "tab:green",
    "tab:purple",
    "tab:orange",
    "tab:brown",
    "tab:olive",
    "tab:cyan",
    "tab:pink",
    "0.4",
)


def _pm(v, e, digits=4):
    if v is None or not math.isfinite(v):
        return "–"
    if e is None or not math.isfinite(e):
        return f"{v:.{digits}g}"
    return f"{v:.{digits}g} ± {e:.2g}"


def matched(series, bands) -> list[dict]:
    """Each series against the split-bottom band of the same kc/kp and contact friction (when the band
    records it): the bins of its pressure (within √2, at least two) and their median I; the series'
    fit at that I (jop, else power) or, without a fit, the run nearest in log I when it is within a
    factor 1.5, against the bins' mean μ_local."""
    rows = []
    for s in series:
        kc = float(s.params.get("kc_ratio", 0.0))
        mu_p = s.params.get("friction")
        band = next(
            (
                b
                for b in bands
                if abs(b.kc_ratio - kc) < 1e-9
                and (b.friction is None or mu_p is None or abs(b.friction - mu_p) < 1e-12)
            ),
            None,
        )
        if band is None:
            continue
        near = band.near_pressure(float(s.params.get("pressure", math.nan)))
        if near["n"] < 2:
            continue
        fit = s.fits.get("jop") or s.fits.get("power")
        mu_e = mu_e_err = math.nan
        source = None
        if math.isfinite(near["inertial"]):
            if fit is not None:
                (mu_e, mu_e_err), source = fit.at(near["inertial"]), f"fit ({fit.model})"
            else:
                r = min(s.runs, key=lambda r: abs(math.log(r.inertial_number / near["inertial"])))
                if abs(math.log(r.inertial_number / near["inertial"])) <= math.log(1.5):
                    mu_e, mu_e_err, source = r.mu, r.mu_err, f"run {r.name} (I = {r.inertial_number:.3g})"
        rows.append(
            dict(
                series=s.label,
                split_bottom=band.path.name,
                kc_ratio=kc,
                pressure=s.params.get("pressure"),
                n_bins=near["n"],
                inertial_eng=near["inertial"],
                mu_split_bottom=near["mu"],
                mu_split_bottom_err=near["mu_err"],
                mu_element=mu_e,
                mu_element_err=mu_e_err,
                element_source=source,
            )
        )
    return rows


def report(series, bands, match) -> str:
    lines = [
        "# Element tests: μ(I) and φ(I)",
        "",
        "Periodic simple shear (`scenarios/simple_shear.py`), σ_yy held at p0. I = γ̇ d/√(p/ρ) with "
        "γ̇ = du_x/dy and d = 2⟨a⟩; μ = |σ_xy|/p; means over the steady window, ± one standard error "
        "from block means (the run's `n_blocks`).",
        "",
        "| series | run | I | μ | μ_yy | φ | Z | strain |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in series:
        for r in s.runs:
            lines.append(
                f"| {s.label} | `{r.name}` | {r.inertial_number:.4g} | {_pm(r.mu, r.mu_err)} | "
                f"{_pm(r.mu_yy, r.mu_yy_err)} | {_pm(r.phi, r.phi_err)} | {r.coordination:.3f} | "
                f"{r.strain_end:.2f} |"
            )
    lines += [
        "",
        "## Fits",
        "",
        "Weighted least squares with the runs' standard errors; parameter errors from the covariance. "
        f"μ(I) needs ≥ {len(MODELS['jop'][1]) + 1} inertial numbers, φ(I) ≥ {len(MODELS['phi_linear'][1]) + 1}.",
        "",
        "| series | model | parameters | χ²/dof |",
        "|---|---|---|---|",
    ]
    for s in series:
        if not s.fits:
            lines.append(f"| {s.label} | – | not fitted: {len(s.runs)} rate(s) | |")
        for name, fit in s.fits.items():
            if fit is None:
                lines.append(f"| {s.label} | {MODELS[name][2]} | did not converge | |")
                continue
            par = ", ".join(f"{k} = {_pm(v, fit.errors[k])}" for k, v in fit.params.items())
            lines.append(f"| {s.label} | {fit.form} | {par} | {fit.chi2_dof:.2f} |")
    if bands:
        lines += ["", "## The split-bottom band at the same I and p", ""]
        for band in bands:
            lines.append(
                f"- `{band.path.name}` (kc/kp = {band.kc_ratio:g}, μp = {band.friction}): {len(band.p)} "
                "locus bins, μ_macro = "
                f"{_pm(band.mu_macro, band.mu_macro_err)}, local I from {np.min(band.inertial_eng):.3g} to "
                f"{np.max(band.inertial_eng):.3g} (median {np.median(band.inertial_eng):.3g}), "
                f"{'assumed ' if band.half_assumed else ''}×2 for the ½ of docs/PHYSICS.md §5."
            )
        lines += [
            "",
            "For each series: the split-bottom bins of the same kc/kp and μp with p within a factor √2 of p0, "
            "their mean μ_local (error: standard error × the kernel correlation factor of the run) and "
            "median I, against the series' fit at that I, or its run nearest in I (within × 1.5).",
            "",
            "| series | split-bottom run | bins | I (median) | μ split-bottom | μ element test | from |",
            "|---|---|---|---|---|---|---|",
        ]
        for m in match:
            lines.append(
                f"| {m['series']} | `{m['split_bottom']}` | {m['n_bins']} | {m['inertial_eng']:.3g} | "
                f"{_pm(m['mu_split_bottom'], m['mu_split_bottom_err'])} | "
                f"{_pm(m['mu_element'], m['mu_element_err'])} | {m['element_source'] or '–'} |"
            )
    return "\n".join(lines) + "\n"


def _figure(series, band, quantity):
    fig = Figure(figsize=(6.6, 4.8))
    ax = fig.add_subplot()
    grid = None
    for k, s in enumerate(series):
        c = COLOURS[k % len(COLOURS)]
        x = s.inertial
        y = np.array([getattr(r, quantity) for r in s.runs])
        e = np.array([getattr(r, quantity + "_err") for r in s.runs])
        ax.errorbar(x, y, yerr=e, fmt="o", color=c, ms=4, capsize=2, label=s.label)
        grid = np.geomspace(x.min() / 1.5, x.max() * 1.5, 100)
        for name, style in (("jop", "-"), ("power", ":")) if quantity == "mu" else (("phi_linear", "-"),):
            fit = s.fits.get(name)
            if fit is not None:
                ax.plot(grid, MODELS[name][0](grid, *fit.params.values()), style, color=c, lw=1)
    if band is not None and quantity == "mu":
        sc = ax.scatter(
            band.inertial_eng,
            band.mu_local,
            c=band.p,
            s=6,
            cmap="Greys",
            alpha=0.6,
            lw=0,
            label=f"split-bottom bins ({band.path.name})",
        )
        fig.colorbar(sc, ax=ax, label="split-bottom p [Pa]")
        lo, hi = np.percentile(band.inertial_eng, [10, 90])
        ax.fill_between(
            [lo, hi],
            band.mu_macro - band.mu_macro_err,
            band.mu_macro + band.mu_macro_err,
            color="k",
            alpha=0.3,
            label=f"split-bottom μ_macro = {band.mu_macro:.3f}",
        )
    ax.set_xscale("log")
    ax.set_xlabel("inertial number I = γ̇ d / √(p/ρ), γ̇ = du_x/dy")
    ax.set_ylabel("μ = |σ_xy| / p" if quantity == "mu" else "packing fraction φ")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def build_parser():
    p = argparse.ArgumentParser(
        prog="python3 -m analysis.element",
        description="Element tests (scenarios/simple_shear.py run directories) "
        "into mu(I) and phi(I), with fits; optionally against a "
        "split-bottom analysis at the same I.",
    )
    p.add_argument("runs", nargs="+", metavar="RUN_DIR", help="finished element-test run directories")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--split-bottom",
        nargs="+",
        metavar="DIR",
        default=[],
        help="analysed split-bottom runs (yield_locus.csv, summary.json); each series is compared "
        "with the one of its kc/kp; the first is drawn over mu(I)",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        runs = [load_element_run(d) for d in args.runs]
        bands = [load_split_bottom(d) for d in args.split_bottom]
    except AnalysisInputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    series = group_runs(runs)
    match = matched(series, bands)
    data = dict(
        definition="I = gamma_dot d / sqrt(p/rho), gamma_dot = du_x/dy, d = 2<a>; mu = |sigma_xy|/p",
        series=[
            dict(
                label=s.label,
                host=s.host,
                parameters=s.params,
                runs=[
                    dict(
                        run=r.name,
                        inertial_number=r.inertial_number,
                        mu=r.mu,
                        mu_err=r.mu_err,
                        mu_yy=r.mu_yy,
                        mu_yy_err=r.mu_yy_err,
                        phi=r.phi,
                        phi_err=r.phi_err,
                        p=r.p,
                        coordination=r.coordination,
                        strain_end=r.strain_end,
                    )
                    for r in s.runs
                ],
                fits={
                    n: None if f is None else dict(form=f.form, params=f.params, errors=f.errors, chi2_dof=f.chi2_dof)
                    for n, f in s.fits.items()
                },
            )
            for s in series
        ],
        split_bottom=[
            dict(run=b.path.name, kc_ratio=b.kc_ratio, mu_macro=b.mu_macro, mu_macro_err=b.mu_macro_err) for b in bands
        ],
        matched=match,
    )
    files = {"element_test.md": report(series, bands, match), "element_test.json": dumps_json(data)}
    if not args.no_figures:
        files["mu_I.png"] = png_bytes(_figure(series, bands[0] if bands else None, "mu"))
        files["phi_I.png"] = png_bytes(_figure(series, None, "phi"))
    write_files(Path(args.out), files)
    print(f"[analysis.element] {len(runs)} runs in {len(series)} series -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
