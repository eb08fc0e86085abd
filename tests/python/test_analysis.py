"""Tests of analysis/: yield locus, shear band, report, comparison, command line.

The run directories are synthetic (analysis.testing.make_synthetic_run), written in the
format of docs/RUN_DIRECTORY.md from closed-form fields with known mu, R_c(z), W(z), H.
"""

import csv
import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, REPO)

import analysis  # noqa: E402
from analysis.testing import make_synthetic_run  # noqa: E402

PYTHON = "/usr/bin/python3"


def cli(*args):
    """Run `python3 -m analysis ARGS` from the repository root."""
    return subprocess.run(
        [PYTHON, "-m", "analysis", *map(str, args)], cwd=REPO, capture_output=True, text=True, timeout=120
    )


def rewrite_fields(path, **changes):
    """Replace (or with value None, delete) keys of path/fields.npz."""
    f = os.path.join(path, "fields.npz")
    with np.load(f) as npz:
        data = {k: npz[k] for k in npz.files}
    for k, v in changes.items():
        if v is None:
            data.pop(k)
        else:
            data[k] = v
    np.savez(f, **data)


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """The default synthetic run: mu = 0.15, H = 40 mm, R_c(top) = 72 mm, W(top) = 10 mm."""
    return make_synthetic_run(str(tmp_path_factory.mktemp("runs") / "kc0"))


@pytest.fixture(scope="module")
def synthetic_run(synthetic):
    return analysis.load_run(synthetic.path)


# ---------------------------------------------------------------- yield locus
@pytest.mark.parametrize("mu", [0.15, 0.3])
def test_linear_locus_mu_recovered_within_one_percent(tmp_path, mu):
    truth = make_synthetic_run(str(tmp_path / "run"), mu=mu, noise=0.02, seed=3)
    loc = analysis.yield_locus(analysis.load_run(truth.path))
    assert loc.n_used > 50
    assert abs(loc.origin.params["mu"] - mu) < 0.01 * mu
    assert loc.origin.r2 > 0.99
    assert abs(loc.linear.params["slope"] - mu) < 0.01 * mu
    # intercept consistent with zero, uncertainties positive and finite
    assert abs(loc.linear.params["intercept"]) < 3 * loc.linear.errors["intercept"]
    assert 0 < loc.origin.errors_ols["mu"] <= loc.origin.errors["mu"] < 0.01 * mu
    assert abs(loc.mu_median - mu) < 0.01 * mu


def test_locus_keeps_only_sheared_bulk_bins(tmp_path):
    """Bins near the walls, below 2w from the bottom and above the surface carry a wrong
    locus (tau = p); the selection must not see them."""
    truth = make_synthetic_run(str(tmp_path / "run"), noise=0.0)
    run = analysis.load_run(truth.path)
    R, Z = np.meshgrid(run.r, run.z, indexing="ij")
    g, m = run.geometry, 2 * truth.width
    bad = (R - g["r_inner"] < m) | (g["r_outer"] - R < m) | (Z < m) | (Z > truth.fill_height)
    tau = run.fields["tau"].copy()
    tau[bad] = run.fields["p"][bad]
    rewrite_fields(truth.path, tau=tau)
    loc = analysis.yield_locus(analysis.load_run(truth.path))
    assert abs(loc.origin.params["mu"] - 0.15) < 1e-6
    r, z = loc.used("r"), loc.used("z")
    assert np.all(r - g["r_inner"] >= m) and np.all(g["r_outer"] - r >= m)
    assert np.all(z >= m) and np.all(z <= truth.fill_height + 1e-12)
    assert np.all(loc.used("strain_rate") >= loc.gamma_dot_c)
    # the Fig. 2-like classes: the class lower bound never exceeds the bin's strain rate
    th = np.asarray(loc.class_thresholds)
    assert np.all(th[loc.points["class_index"]] <= loc.points["strain_rate"])
    assert set(np.unique(loc.points["class_index"][loc.points["used"]])) <= {1, 2, 3}


def test_gamma_dot_c_scales_with_drive_and_convention(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "fast"), f_rotation=0.02)
    run = analysis.load_run(truth.path)
    assert analysis.default_gamma_dot_c(run) == pytest.approx(0.24)
    loc = analysis.yield_locus(run)
    assert loc.gamma_dot_c == pytest.approx(0.24)
    assert loc.class_thresholds == pytest.approx((0.12, 0.24, 0.48, 0.96))
    rewrite_fields(truth.path, strain_rate_half=np.array(False))
    assert analysis.default_gamma_dot_c(analysis.load_run(truth.path)) == pytest.approx(0.48)


def test_quadratic_locus_of_adhesive_run(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "kc04"), mu=0.15, b=2e-4, kc_ratio=0.4, noise=0.01)
    loc = analysis.yield_locus(analysis.load_run(truth.path))
    q = loc.nonlinear
    assert q.form == "tau = mu p + b p^2"
    assert q.params["mu"] == pytest.approx(0.15, rel=0.02)
    assert q.params["b"] == pytest.approx(2e-4, rel=0.05)
    assert q.r2 > loc.origin.r2
    assert loc.power_law.params["n"] > 1.05  # upward bending


def test_inertial_number_and_flags(tmp_path):
    # I = gamma_dot * 2a * sqrt(rho/p) = 0.5 * 2e-3 * sqrt(2000/200) = 3.1623e-3
    assert analysis.inertial_number(0.5, 200.0, 1e-3, 2000.0) == pytest.approx(3.16228e-3, rel=1e-5)
    assert np.isinf(analysis.inertial_number(0.5, 0.0, 1e-3, 2000.0))
    truth = make_synthetic_run(str(tmp_path / "run"))
    run = analysis.load_run(truth.path)
    base = analysis.yield_locus(run)
    assert base.n_high_inertia == 0
    # make 5 of the used bins very fast: gamma_dot = 50 1/s -> I ~ 0.1 at p ~ 400 Pa
    sr = run.fields["strain_rate"].copy()
    ir = np.searchsorted(run.r, base.used("r")[:5])
    iz = np.searchsorted(run.z, base.used("z")[:5])
    sr[ir, iz] = 50.0
    rewrite_fields(truth.path, strain_rate=sr)
    loc = analysis.yield_locus(analysis.load_run(truth.path))
    assert loc.n_high_inertia == 5
    assert loc.inertial_max > 1e-2


# ---------------------------------------------------------------- shear band
def test_erf_fit_recovers_band_in_every_slab(synthetic, synthetic_run):
    band = analysis.fit_shear_band(synthetic_run)
    assert len(band.slabs) > 20
    for s in band.slabs:
        assert s.ok, s.message
        assert s.R_c == pytest.approx(float(synthetic.R_c(s.z)), abs=1e-5)
        assert s.W == pytest.approx(float(synthetic.W(s.z)), rel=1e-3)
    surf = band.surface
    assert surf.z == pytest.approx(synthetic.fill_height, abs=synthetic.width)
    assert surf.R_c == pytest.approx(synthetic.R_c_top, abs=0.5e-3)
    assert surf.W == pytest.approx(synthetic.W_top, abs=0.2e-3)
    assert band.fill_height == synthetic.fill_height
    assert band.fill_height_source == "run_stats.json"


def test_erf_fit_with_noise_has_honest_errors():
    rng = np.random.default_rng(7)
    r = np.arange(0.02, 0.107, 0.0011)
    y = analysis.erf_profile(r, 0.070, 0.008) + 0.02 * rng.standard_normal(r.size)
    fit = analysis.fit_erf_profile(r, y)
    assert fit.ok
    assert abs(fit.R_c - 0.070) < 4 * fit.R_c_err
    assert abs(fit.W - 0.008) < 4 * fit.W_err
    assert fit.R_c_err < 1e-3 and fit.W_err < 1e-3
    assert fit.rms == pytest.approx(0.02, rel=0.3)
    assert not analysis.fit_erf_profile(r[:3], y[:3]).ok


def test_fenistein_law_hand_value():
    # 1 - R_c/R_s = (H/R_s)^(5/2): (40/85)^2.5 = 0.151916 -> R_c = 85 * 0.848084 mm
    assert analysis.fenistein_R_c(0.040, 0.085) == pytest.approx(0.0720871, rel=1e-5)
    assert math.isnan(analysis.fenistein_R_c(0.1, 0.085))


def test_fill_height_estimated_when_run_stats_lacks_it(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "run"), fill_height=0.035, run_stats_fill_height=False)
    run = analysis.load_run(truth.path)
    H, source = analysis.fill_height(run)
    assert source == "volume_fraction field"
    assert H == pytest.approx(0.035, abs=0.2e-3)
    band = analysis.fit_shear_band(run)
    assert band.R_c_fenistein == pytest.approx(analysis.fenistein_R_c(H, 0.085))


# ---------------------------------------------------------------- command line
REPORT_SECTIONS = (
    "## Headline results",
    "## Parameters (config.json)",
    "## Run statistics (run_stats.json)",
    "## Averaged fields (fields.npz)",
    "## Yield locus",
    "## Shear band",
    "## Ring-shear-tester quantities (from the critical-state locus)",
    "## Figures",
    "## Notes",
)
FIGURES = (
    "yield_locus.png",
    "field_maps.png",
    "surface_profile.png",
    "band_profile.png",
    "particles_top.png",
    "particles_front.png",
)
SUMMARY_KEYS = (
    "mu_macro",
    "mu_macro_err",
    "R_c_surface",
    "R_c_surface_err",
    "W_surface",
    "W_surface_err",
    "fill_height",
    "R_c_fenistein",
    "n_particles",
    "kc_ratio",
    "particle_steps_per_s",
    "n_locus_points",
    "n_high_inertia",
    "linear_slope",
    "linear_intercept",
    "linear_r2",
    "nonlinear_b",
    "rst_sigma1",
    "rst_sigma2",
    "rst_sigma_c",
    "rst_ffc",
    "rst_flowability",
    "rst_phi_e_deg",
    "rst_phi_lin_deg",
    "rst_cohesion",
    "rst_tensile_strength",
    "rst_bulk_density",
    "ring_shear_tester",
)


def test_cli_single_run_writes_complete_report(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "run"))
    res = cli(truth.path)
    assert res.returncode == 0, res.stderr
    report = open(os.path.join(truth.path, "report.md"), encoding="utf-8").read()
    for section in REPORT_SECTIONS:
        assert section in report
    for name in FIGURES:
        assert f"]({name})" in report
        with open(os.path.join(truth.path, name), "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    # every table has a header separator and the key tables are present
    for header in (
        "| quantity | value | unit |",
        "| key | value |",
        "| mobile particles |",
        "| class [1/s] | bins | fitted |",
        "| form |",
        "| z [mm] | R_c [mm] |",
        "| depth/H |",
    ):
        assert header in report, header
    assert report.count("|---|") >= 8
    with open(os.path.join(truth.path, "summary.json"), encoding="utf-8") as fh:
        summary = json.load(fh)
    for key in SUMMARY_KEYS:
        assert key in summary, key
    assert summary["mu_macro"] == pytest.approx(0.15, rel=0.01)
    assert summary["R_c_surface"] == pytest.approx(0.072, abs=0.5e-3)
    assert summary["R_c_fenistein"] == pytest.approx(0.0720871, rel=1e-5)
    assert summary["n_particles"] == 1500
    assert len(summary["ring_shear_tester"]["levels"]) == 3
    with open(os.path.join(truth.path, "yield_locus.csv"), encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == summary["n_locus_points"] > 0
    for col in ("r", "z", "p", "tau", "strain_rate", "inertial_number", "class"):
        assert col in rows[0]
    assert all(float(r_["strain_rate"]) >= summary["gamma_dot_c"] for r_ in rows)
    # nothing temporary is left behind
    assert not [n for n in os.listdir(truth.path) if n.endswith(".tmp")]


def test_cli_without_particles_skips_views_and_reports_infinite_ffc(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "run"), with_particles=False)
    res = cli(truth.path, "--rst-locus", "origin")
    assert res.returncode == 0, res.stderr
    report = open(os.path.join(truth.path, "report.md"), encoding="utf-8").read()
    assert "particles.npz is absent" in report
    assert not os.path.exists(os.path.join(truth.path, "particles_top.png"))
    summary = json.load(open(os.path.join(truth.path, "summary.json"), encoding="utf-8"))
    # a locus through the origin: sigma_c = 0, ffc infinite -> null + flag
    assert summary["rst_sigma_c"] == 0.0
    assert summary["rst_ffc"] is None and summary["rst_ffc_infinite"] is True
    assert summary["rst_flowability"] == "free-flowing"
    assert summary["rst_phi_e_deg"] == pytest.approx(math.degrees(math.atan(0.15)), rel=0.01)


def test_cli_compare_quantifies_differences(tmp_path):
    ours = make_synthetic_run(str(tmp_path / "ours"), mu=0.15, R_c_top=0.072, seed=1)
    yade = make_synthetic_run(
        str(tmp_path / "yade"), mu=0.165, R_c_top=0.070, seed=2, host="yade", particle_steps_per_s=1e6
    )
    out = tmp_path / "cmp"
    res = cli("--compare", ours.path, yade.path, "--out", out, "--no-per-run")
    assert res.returncode == 0, res.stderr
    comp = json.load(open(out / "comparison.json", encoding="utf-8"))
    assert comp["reference"].endswith("ours")
    assert [r["host"] for r in comp["runs"]] == ["yade_ext", "yade"]
    d = comp["differences"][0]["quantities"]
    mu = d["mu_macro"]
    rows = comp["runs"]
    assert mu["difference"] == pytest.approx(rows[1]["mu_macro"] - rows[0]["mu_macro"])
    assert mu["difference"] == pytest.approx(0.015, rel=0.1)
    assert mu["combined_err"] == pytest.approx(math.hypot(rows[0]["mu_macro_err"], rows[1]["mu_macro_err"]))
    assert mu["z_score"] == pytest.approx(mu["difference"] / mu["combined_err"])
    assert mu["consistent"] is False
    assert d["R_c_surface"]["difference"] == pytest.approx(-0.002, abs=0.3e-3)
    assert "W_surface" in d
    assert comp["differences"][0]["speed_ratio"] == pytest.approx(0.5)
    md = open(out / "comparison.md", encoding="utf-8").read()
    assert "## Differences to the reference" in md
    assert "](comparison_yield_locus.png)" in md
    assert (out / "comparison_yield_locus.png").stat().st_size > 1000
    assert not (tmp_path / "ours" / "report.md").exists()  # --no-per-run


def test_cli_several_runs_default_out_and_per_run_reports(tmp_path):
    a = make_synthetic_run(str(tmp_path / "kc0"), with_particles=False)
    b = make_synthetic_run(str(tmp_path / "kc04"), b=2e-4, kc_ratio=0.4, with_particles=False)
    res = cli(a.path, b.path, "--no-figures", "--labels", "kc=0", "kc=0.4")
    assert res.returncode == 0, res.stderr
    comp = json.load(open(tmp_path / "comparison" / "comparison.json", encoding="utf-8"))
    assert [r["label"] for r in comp["runs"]] == ["kc=0", "kc=0.4"]
    assert comp["differences"][0]["quantities"]["nonlinear_b"]["difference"] == pytest.approx(2e-4, rel=0.1)
    assert (tmp_path / "kc0" / "report.md").exists()
    assert (tmp_path / "kc04" / "summary.json").exists()


def _assert_clean_failure(res, *needles):
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    for needle in needles:
        assert needle in lines[0]


def test_cli_missing_run_directory(tmp_path):
    _assert_clean_failure(cli(tmp_path / "nope"), "run directory not found", str(tmp_path / "nope"))


def test_cli_missing_fields_file(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "run"), with_particles=False)
    os.remove(os.path.join(truth.path, "fields.npz"))
    _assert_clean_failure(cli(truth.path), "fields.npz", "not found")
    assert not os.path.exists(os.path.join(truth.path, "report.md"))


@pytest.mark.parametrize("key", ["tau", "strain_rate", "r"])
def test_cli_missing_field_key(tmp_path, key):
    truth = make_synthetic_run(str(tmp_path / "run"), with_particles=False, omit_fields=(key,))
    _assert_clean_failure(cli(truth.path), "fields.npz", f"'{key}'")
    assert sorted(os.listdir(truth.path)) == ["config.json", "fields.npz", "run_stats.json"]


def test_cli_missing_config_key_and_bad_second_run(tmp_path):
    good = make_synthetic_run(str(tmp_path / "good"), with_particles=False)
    bad = make_synthetic_run(str(tmp_path / "bad"), with_particles=False)
    cfg = json.load(open(os.path.join(bad.path, "config.json")))
    del cfg["material"]["density"]
    json.dump(cfg, open(os.path.join(bad.path, "config.json"), "w"))
    _assert_clean_failure(cli("--compare", good.path, bad.path), "config.json", "'material.density'")
    # the good run was not written either: inputs are all checked first
    assert not os.path.exists(os.path.join(good.path, "report.md"))
    assert not (tmp_path / "comparison").exists()


def test_cli_wrong_shape_and_help(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "run"), with_particles=False)
    rewrite_fields(truth.path, p=np.zeros((3, 3)))
    _assert_clean_failure(cli(truth.path), "fields.npz", "'p'", "shape")
    res = cli("--help")
    assert res.returncode == 0
    for flag in (
        "--compare",
        "--out",
        "--gamma-dot-c",
        "--wall-margin",
        "--depths",
        "--rst-locus",
        "--no-figures",
        "--labels",
    ):
        assert flag in res.stdout


def test_load_run_api_errors_are_value_errors(tmp_path):
    with pytest.raises(analysis.AnalysisInputError, match="run directory not found"):
        analysis.load_run(tmp_path / "missing")
    assert issubclass(analysis.AnalysisInputError, ValueError)


def test_report_tables_are_well_formed(synthetic_run):
    a = analysis.analyse(synthetic_run, analysis.AnalysisOptions(figures=False))
    md = analysis.report_markdown(a, [])
    lines = md.splitlines()
    for i, line in enumerate(lines):
        if re.fullmatch(r"\|(---\|)+", line):
            ncol = line.count("---")
            header = lines[i - 1]
            j = i + 1
            while j < len(lines) and lines[j].startswith("|"):
                cells = re.split(r"(?<!\\)\|", lines[j])[1:-1]
                assert len(cells) == ncol, (header, lines[j])
                j += 1


def test_nan_above_surface_and_no_run_stats(tmp_path):
    """Real averaging output has NaN ratios where there is no material; run_stats.json may
    be missing while a run is still going."""
    truth = make_synthetic_run(str(tmp_path / "run"), with_run_stats=False, with_particles=False)
    run = analysis.load_run(truth.path)
    empty = run.fields["volume_fraction"] < 0.01
    assert np.any(empty)
    rewrite_fields(
        truth.path, **{k: np.where(empty, np.nan, run.fields[k]) for k in ("omega", "strain_rate", "p", "tau")}
    )
    a = analysis.analyse(analysis.load_run(truth.path), analysis.AnalysisOptions(figures=False))
    s = a.summary
    assert s["mu_macro"] == pytest.approx(0.15, rel=0.01)
    assert s["R_c_surface"] == pytest.approx(0.072, abs=0.5e-3)
    assert s["R_c_surface_inside"] is True
    assert s["fill_height_source"] == "volume_fraction field"
    assert s["n_particles"] is None
    assert any("run_stats.json is absent" in n for n in s["notes"])
    assert "run_stats.json is absent." in analysis.report_markdown(a, [])
