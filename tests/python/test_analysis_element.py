"""python3 -m analysis.element: element-test runs into μ(I), φ(I), fits, and the split-bottom band at
the same I (analysis/rheology.py, analysis/element.py). Synthetic run directories with known laws."""
from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from analysis import rheology  # noqa: E402

MU_S, MU_2, I_0 = 0.10, 0.40, 0.05


def jop(i):
    return MU_S + (MU_2 - MU_S) / (1 + I_0 / i)


def write_run(d: Path, inertial, mu, mu_err=0.002, phi=None, friction=0.0, pressure=100.0, host="yade_ext"):
    d.mkdir(parents=True)
    params = dict(
        friction=friction,
        pressure=pressure,
        k1=100.0,
        kp=500.0,
        n_particles=1000,
        dt=4e-6,
        inertial_number=inertial,
        shear_rate=0.0,
        strain=1.5,
        steady_strain=0.5,
        seed=1,
        threads=0,
    )
    (d / "config.json").write_text(json.dumps(dict(scenario="simple_shear", host=host, parameters=params)))
    phi = 0.66 - 0.3 * inertial if phi is None else phi

    def s(v, e):
        return dict(mean=v, stderr=e)

    summary = dict(
        mu=s(mu, mu_err),
        mu_yy=s(mu, mu_err),
        phi=s(phi, 1e-4),
        p=s(pressure, 1.0),
        coordination=s(5.0, 0.01),
        inertial_number=inertial,
        strain_end=1.5,
    )
    (d / "summary.json").write_text(json.dumps(summary))
    return d


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "analysis.element", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture
def sweep(tmp_path):
    rates = [1e-3, 3e-3, 1e-2, 3e-2, 1e-1]
    return [write_run(tmp_path / f"I{i:g}", i, jop(i)) for i in rates]


def test_jop_fit_recovers_the_law(sweep):
    series = rheology.group_runs([rheology.load_element_run(d) for d in sweep])
    assert len(series) == 1
    fit = series[0].fits["jop"]
    assert fit.params["mu_s"] == pytest.approx(MU_S, abs=1e-6)
    assert fit.params["mu_2"] == pytest.approx(MU_2, rel=1e-4)
    assert fit.params["I_0"] == pytest.approx(I_0, rel=1e-4)
    assert fit.chi2_dof == pytest.approx(0.0, abs=1e-6)
    v, e = fit.at(2e-3)
    assert v == pytest.approx(jop(2e-3), abs=1e-8) and e > 0
    phi = series[0].fits["phi_linear"]
    assert phi.params["phi_0"] == pytest.approx(0.66, abs=1e-8) and phi.params["b"] == pytest.approx(0.3, rel=1e-6)


def test_fit_errors_scale_with_the_run_errors(tmp_path):
    rates = [1e-3, 3e-3, 1e-2, 3e-2]
    fits = []
    for k, err in enumerate((0.001, 0.004)):
        runs = [rheology.load_element_run(write_run(tmp_path / f"{k}_{i:g}", i, jop(i), mu_err=err)) for i in rates]
        fits.append(rheology.group_runs(runs)[0].fits["power"])
    # absolute sigma: four times the run errors give four times the parameter errors
    assert fits[1].errors["mu_0"] == pytest.approx(4 * fits[0].errors["mu_0"], rel=1e-3)


def test_series_split_by_material_and_host(tmp_path):
    runs = [
        write_run(tmp_path / "a", 1e-2, 0.17),
        write_run(tmp_path / "b", 3e-3, 0.15),
        write_run(tmp_path / "c", 1e-2, 0.19, friction=0.01),
        write_run(tmp_path / "d", 1e-2, 0.18, host="yade"),
    ]
    series = rheology.group_runs([rheology.load_element_run(d) for d in runs])
    assert sorted(len(s.runs) for s in series) == [1, 1, 2]
    labels = {s.label for s in series}
    assert any("yade" in lab for lab in labels) and any("μp = 0.01" in lab for lab in labels)
    assert all(not s.fits for s in series)  # fewer than four rates: nothing fitted


def write_band(d: Path, half, p, inertial, mu, mu_macro=0.2, kc_ratio=0.0, friction=0.0):
    d.mkdir()
    summary = dict(
        mu_macro=mu_macro,
        mu_macro_err=0.003,
        locus_correlation_factor=2.0,
        kc_ratio=kc_ratio,
        material=dict(static_friction=friction),
    )
    if half is not None:
        summary["strain_rate_half"] = half
    (d / "summary.json").write_text(json.dumps(summary))
    with open(d / "yield_locus.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["r", "z", "p", "tau", "strain_rate", "inertial_number", "class", "mu_local"])
        for pk, ik, mk in zip(p, inertial, mu):
            w.writerow([0.07, 0.01, pk, mk * pk, 0.3, ik, 0.24, mk])
    return d


def test_band_at_the_same_inertial_number_and_pressure(tmp_path, sweep):
    p = np.array([50, 90, 100, 110, 130, 400.0])
    mu = np.array([0.5, 0.20, 0.21, 0.22, 0.23, 0.9])
    band = rheology.load_split_bottom(write_band(tmp_path / "sb", True, p, np.full(6, 1.5e-3), mu))
    assert np.allclose(band.inertial_eng, 3e-3)  # ×2: the ½ of the split-bottom strain rate
    near = band.near_pressure(100.0)
    assert near["n"] == 4 and near["mu"] == pytest.approx(0.215)
    assert near["mu_err"] == pytest.approx(np.std(mu[1:5], ddof=1) / 2 * 2.0)
    no_half = rheology.load_split_bottom(write_band(tmp_path / "sb2", False, p, np.full(6, 1.5e-3), mu))
    assert np.allclose(no_half.inertial_eng, 1.5e-3) and not no_half.half_assumed

    out = tmp_path / "out"
    r = run_cli(*sweep, "--out", out, "--split-bottom", tmp_path / "sb")
    assert r.returncode == 0, r.stderr
    data = json.loads((out / "element_test.json").read_text())
    m = data["matched"][0]
    assert m["n_bins"] == 4 and m["inertial_eng"] == pytest.approx(3e-3)
    assert m["mu_element"] == pytest.approx(jop(3e-3), abs=1e-6) and m["mu_split_bottom"] == pytest.approx(0.215)
    assert {"element_test.md", "mu_I.png", "phi_I.png"} <= {f.name for f in out.iterdir()}
    assert "μ_s + (μ_2 − μ_s)/(1 + I_0/I)" in (out / "element_test.md").read_text()


@pytest.mark.parametrize("case", ["missing_dir", "not_element", "no_summary", "bad_band"])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, sweep, case):
    args = list(sweep)
    if case == "missing_dir":
        args.append(tmp_path / "nope")
    elif case == "not_element":
        d = write_run(tmp_path / "sb_run", 1e-2, 0.2)
        cfg = json.loads((d / "config.json").read_text())
        cfg["scenario"] = "split_bottom"
        (d / "config.json").write_text(json.dumps(cfg))
        args.append(d)
    elif case == "no_summary":
        d = write_run(tmp_path / "unfinished", 1e-2, 0.2)
        (d / "summary.json").unlink()
        args.append(d)
    else:
        (tmp_path / "empty").mkdir()
        args += ["--split-bottom", tmp_path / "empty"]
    out = tmp_path / "out"
    r = run_cli(*args, "--out", out)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("error: ")
    assert not out.exists()


def test_published_element_runs_are_read():
    """The committed element-test runs load and give the numbers their summaries hold."""
    d = ROOT / "docs/results/element_test/std_mu0"
    run = rheology.load_element_run(d)
    s = json.loads((d / "summary.json").read_text())
    assert run.mu == s["mu"]["mean"] and math.isclose(run.inertial_number, 0.01, rel_tol=0.01)


def test_each_series_meets_the_band_of_its_kc(tmp_path, sweep):
    """kc/kp = 0.1: one run, no fit, compared through its run nearest in I with the kc/kp = 0.1 band."""
    d = write_run(tmp_path / "kc01", 3.2e-3, 0.30, pressure=100.0)
    cfg = json.loads((d / "config.json").read_text())
    cfg["parameters"]["kc_ratio"] = 0.1
    (d / "config.json").write_text(json.dumps(cfg))
    p, mu = np.array([90, 100, 110.0]), np.array([0.33, 0.34, 0.35])
    write_band(tmp_path / "sb0", True, p, np.full(3, 1.5e-3), np.full(3, 0.2))
    write_band(tmp_path / "sb1", True, p, np.full(3, 1.5e-3), mu, kc_ratio=0.1)
    r = run_cli(
        *sweep, d, "--out", tmp_path / "out", "--split-bottom", tmp_path / "sb0", tmp_path / "sb1", "--no-figures"
    )
    assert r.returncode == 0, r.stderr
    match = {m["split_bottom"]: m for m in json.loads((tmp_path / "out" / "element_test.json").read_text())["matched"]}
    assert match["sb1"]["mu_element"] == pytest.approx(0.30) and "kc01" in match["sb1"]["element_source"]
    assert match["sb1"]["mu_split_bottom"] == pytest.approx(0.34)
    assert match["sb0"]["mu_element"] == pytest.approx(jop(3e-3), abs=1e-6)
    # a band of another contact friction meets no series of this sweep
    write_band(tmp_path / "sb_mu", True, p, np.full(3, 1.5e-3), np.full(3, 0.2), friction=0.5)
    r = run_cli(*sweep, "--out", tmp_path / "out2", "--split-bottom", tmp_path / "sb_mu", "--no-figures")
    assert r.returncode == 0 and json.loads((tmp_path / "out2" / "element_test.json").read_text())["matched"] == []


def test_runs_before_and_after_the_servo_rate_and_the_contact_parts_make_one_series():
    """A run configured with servo_time and without the later contact parameters is in the same
    series as one with servo_rate at the same gain and the parts off; another gain is another
    series. The later parameters' defaults are the scenarios' own."""
    sys.path.insert(0, str(ROOT / "scenarios"))
    import split_bottom as sb

    assert rheology.PARAMETERS_ADDED_LATER == sb.PARAMETERS_ADDED_LATER
    base = dict(friction=0.0, pressure=100.0, k1=100.0, mean_radius=1.1e-3, inertial_number=0.01)
    old = dict(base, servo_time=0.01)
    new = dict(base, servo_rate=0.22, normal_model="hysteretic", noncontact_adhesion=0.0, noncontact_range=0.0)
    assert rheology.series_parameters(old) == rheology.series_parameters(dict(new, inertial_number=3e-4))
    assert rheology.series_parameters(old)["servo_gain"] == pytest.approx(0.0022)
    assert rheology.series_parameters(dict(new, servo_rate=0.44)) != rheology.series_parameters(old)
    assert rheology.series_parameters(dict(new, noncontact_adhesion=2.0)) != rheology.series_parameters(old)
