#!/usr/bin/python3
"""The plasticity-depth test of docs/RESULTS.md: does the pull-off cap set the curvature of the
adhesive yield locus?

The pull-off force of a contact grows with its largest overlap δ_max until δ_max reaches the
plastic limit δ* ∝ φ_f, and stays at kc kp φ_f a12/(kp + kc) beyond (Luding 2008; docs/PHYSICS.md
§2.4). If the deep contacts are at that cap, the adhesive strength stops growing with p and the
locus bends downward; with a larger φ_f the contacts stay below the cap and the prediction is a
strength excess that grows with p. This script runs, for each φ_f, the preset at kc = 0 and at
the chosen kc/kp (two runs at a time on one thread each), and writes OUT/phi_f_cap_test.md and
.json: per φ_f the kc = 0 slope μ_0, the adhesive run's fits (origin μ, linear c + m p, quadratic
μ p + b p²) and its mean excess |τ| − μ_0 p by pressure class at γ̇_c × 1, 0.5 and 0.25 (μ_0 from
the kc = 0 run with the same φ_f), the surface band, and the contacts' pull-off forces against
their cap by depth (`analysis.contact_history`, from each run's last checkpoint).

Usage: scripts/phi_f_cap_test.py OUT_DIR [--kc-ratio 0.4] [--phi-f 0.05,0.2] [--preset quick]
       [--analyse-only]   (≈ 6–7 min per pair of quick runs on this machine)
"""
import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis import contact_history, results  # noqa: E402
from analysis.errors import AnalysisInputError  # noqa: E402
from analysis.pipeline import AnalysisOptions, analyse  # noqa: E402
from analysis.report import _table  # noqa: E402
from analysis.rundir import load_run  # noqa: E402

FACTORS = (1.0, 0.5, 0.25)  # γ̇_c factors
PY = "/usr/bin/python3"


def run_name(kc, phi_f):
    return f"kc{kc:g}_phif{phi_f:g}"


def run_all(out, kc, phi_fs, preset):
    """Run kc = 0 and kc for every φ_f, two processes at a time (one thread each)."""
    jobs = [(k, f) for f in phi_fs for k in (0.0, kc)]
    for i in range(0, len(jobs), 2):
        procs = []
        for k, f in jobs[i : i + 2]:
            d = out / run_name(k, f)
            if (d / "run_stats.json").is_file():
                continue  # finished before
            log = open(out / f"{run_name(k, f)}.log", "w")
            procs.append(
                (
                    subprocess.Popen(
                        [
                            PY,
                            str(ROOT / "scenarios" / "split_bottom.py"),
                            "--preset",
                            preset,
                            "--kc-ratio",
                            f"{k:g}",
                            "--phi-f",
                            f"{f:g}",
                            "--threads",
                            "1",
                            "--quiet",
                            "--out",
                            str(d),
                        ],
                        stdout=log,
                        stderr=subprocess.STDOUT,
                    ),
                    log,
                    d,
                )
            )
        for p, log, d in procs:
            if p.wait() != 0:
                raise SystemExit(f"phi_f_cap_test: the run {d} failed (exit {p.returncode}); see {log.name}")
            log.close()


def _fits(locus):
    fo, fl, fq = locus.origin, locus.linear, locus.nonlinear
    return {
        "n": int(locus.used("p").size),
        "mu": fo.params.get("mu") if fo.ok else None,
        "m": fl.params.get("slope") if fl.ok else None,
        "c": fl.params.get("intercept") if fl.ok else None,
        "c_err": fl.errors.get("intercept") if fl.ok else None,
        "b": fq.params.get("b") if fq.ok else None,
        "b_err": fq.errors.get("b") if fq.ok else None,
    }


def summarise(out, kc, phi_fs):
    """Numbers of the test (a dict, also written as JSON)."""
    rows, all_points = [], []
    for f in phi_fs:
        ref = load_run(out / run_name(0.0, f))
        a0 = analyse(ref, AnalysisOptions(figures=False))
        mu0 = a0.summary["mu_macro"]
        if mu0 is None or not math.isfinite(mu0):
            raise AnalysisInputError(f"{ref.path}: no kc = 0 locus (μ_0) to compare with")
        run = load_run(out / run_name(kc, f))
        a = analyse(run, AnalysisOptions(figures=False))
        g0 = a.summary["gamma_dot_c"]
        row = {
            "phi_f": f,
            "mu0": mu0,
            "mu0_err": a0.summary["mu_macro_err"],
            "R_c_surface": a.summary["R_c_surface"],
            "W_surface": a.summary["W_surface"],
            "R_c_surface_kc0": a0.summary["R_c_surface"],
            "W_surface_kc0": a0.summary["W_surface"],
            "fits": {},
            "classes": None,
            "contacts": None,
        }
        points = []
        for factor in FACTORS:
            af = a if factor == 1.0 else analyse(run, AnalysisOptions(gamma_dot_c=factor * g0, figures=False))
            row["fits"][f"{factor:g}"] = _fits(af.locus)
            points.append((kc, factor, af.locus.used("p"), af.locus.used("tau")))
        all_points.append(points)
        try:
            row["contacts"] = contact_history.adhesion_profile(run.path)
        except (AnalysisInputError, OSError) as e:  # no checkpoint (e.g. a run from another host)
            row["contacts_missing"] = str(e)
        rows.append(row)
    # The same pressure classes for every φ_f (up to the largest p of all runs).
    edges = results.pressure_edges(
        max((float(p.max()) for pts in all_points for _, _, p, _ in pts if p.size), default=0.0)
    )
    for row, points in zip(rows, all_points):
        row["classes"] = results.pressure_classes(points, [{"kc_ratio": 0.0, "mu_macro": row["mu0"]}], edges)
    return {"kc_ratio": kc, "factors": list(FACTORS), "runs": rows}


def markdown(s):
    kc, num = s["kc_ratio"], results._num
    fits = [
        [
            f"{r['phi_f']:g}",
            num(r["mu0"], ".3f"),
            fac,
            ft["n"],
            num(ft["mu"], ".3f"),
            num(ft["m"], ".3f"),
            f"{num(ft['c'], '.1f')} ± {num(ft['c_err'], '.1f')}",
            f"{num(ft['b'], '.2e')} ± {num(ft['b_err'], '.1e')}",
        ]
        for r in s["runs"]
        for fac, ft in r["fits"].items()
    ]
    classes = [
        [
            f"{r['phi_f']:g}",
            f"{c['factor']:g}",
            f"{c['p_lo']:g}–{c['p_hi']:g}",
            c["n"],
            num(c["median_mu"], ".3f"),
            num(c["mean_excess"], ".1f"),
        ]
        for r in s["runs"]
        for c in r["classes"]["rows"]
    ]
    bands = [
        [f"{r['phi_f']:g}"]
        + [num(results._mm(r[k]), ".1f") for k in ("R_c_surface_kc0", "W_surface_kc0", "R_c_surface", "W_surface")]
        for r in s["runs"]
    ]
    L = [
        f"# Plasticity depth φ_f against the curvature of the kc/kp = {kc:g} locus",
        "",
        "Written by `scripts/phi_f_cap_test.py`. μ_0: origin fit of the kc = 0 run with the same φ_f; "
        "excess = mean |τ| − μ_0 p per pressure class; fits over the bins with γ̇ ≥ γ̇_c × factor "
        "(c, m: |τ| = c + m p; b: |τ| = μ p + b p²; errors × the coarse-graining kernel's correlation factor, "
        "as in `python3 -m analysis`).",
        "",
        "## Fits",
        "",
        _table(["φ_f", "μ_0 (kc = 0)", "factor", "bins", "μ (origin)", "m", "c [Pa]", "b [1/Pa]"], fits),
        "",
        "## Excess strength by pressure class",
        "",
        _table(["φ_f", "factor", "p [Pa]", "bins", "median |τ|/p", "excess [Pa]"], classes),
        "",
        "## Surface band",
        "",
        _table(["φ_f", "R_c kc = 0 [mm]", "W kc = 0 [mm]", "R_c [mm]", "W [mm]"], bands),
        "",
        f"## Contacts of the kc/kp = {kc:g} runs at their last checkpoint",
        "",
    ]
    for r in s["runs"]:
        L += [f"φ_f = {r['phi_f']:g}:", ""]
        L.append(
            contact_history.format_table(r["contacts"])
            if r.get("contacts")
            else f"(not available: {r.get('contacts_missing', 'no contacts')})"
        )
        L.append("")
    return "\n".join(L) + "\n"


def _phi_list(text):
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--phi-f = {text!r}: must be comma-separated numbers in (0, 1]")
    if not vals or any(not (0.0 < v <= 1.0) for v in vals):
        raise argparse.ArgumentTypeError(f"--phi-f = {text!r}: every plasticity depth must be in (0, 1]")
    return vals


def _kc(text):
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"--kc-ratio = {text!r}: must be a number > 0")
    return v


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("out", metavar="OUT_DIR")
    ap.add_argument("--kc-ratio", type=_kc, default=0.4, help="kc/kp of the adhesive runs (> 0; default 0.4)")
    ap.add_argument(
        "--phi-f",
        type=_phi_list,
        default=[0.05, 0.2],
        help="plasticity depths, comma-separated, each in (0, 1] (default 0.05,0.2)",
    )
    ap.add_argument("--preset", default="quick", help="split_bottom preset (default quick)")
    ap.add_argument("--analyse-only", action="store_true", help="do not run; analyse the runs in OUT_DIR")
    ns = ap.parse_args(argv)
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    if not ns.analyse_only:
        run_all(out, ns.kc_ratio, ns.phi_f, ns.preset)
    try:
        s = summarise(out, ns.kc_ratio, ns.phi_f)
    except AnalysisInputError as e:
        print(f"phi_f_cap_test: {e}", file=sys.stderr)
        return 2
    (out / "phi_f_cap_test.json").write_text(json.dumps(s, indent=1, default=float))
    (out / "phi_f_cap_test.md").write_text(markdown(s))
    print(markdown(s))
    return 0


if __name__ == "__main__":
    sys.exit(main())
