"""The simple-shear element test (scenarios/simple_shear.py) and the periodic Lees–Edwards box from
Python: the smoke preset end to end, bad input, the box stress against the contact list, threads.
"""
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
sys.path.insert(0, str(ROOT / "scenarios"))
import simple_shear as ss  # noqa: E402
import split_bottom as sb  # noqa: E402
import yade_ext as ye  # noqa: E402

PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scenarios" / "simple_shear.py")


def run_cli(args, timeout=600):
    return subprocess.run([PY, SCRIPT] + args, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ss") / "run"
    res = run_cli(["--preset", "smoke", "--threads", "2", "--quiet", "--out", str(out)])
    assert res.returncode == 0, res.stderr
    return out


def read_series(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_smoke_run_writes_config_series_and_summary(smoke_run):
    cfg = json.loads((smoke_run / "config.json").read_text())
    assert cfg["scenario"] == "simple_shear"
    assert cfg["parameters"]["n_particles"] == 150
    assert cfg["parameters"]["friction"] == sb.PAPER["friction"]  # the split-bottom material flags
    gamma_dot = cfg["derived"]["shear_rate"]
    # I = γ̇ d / sqrt(p0/ρ), d = 2<a>
    assert gamma_dot * 2 * 1.1e-3 / math.sqrt(100 / 2000) == pytest.approx(0.05)
    ts = read_series(smoke_run / "timeseries.csv")
    for col in (
        "strain",
        "sigma_xy",
        "sigma_yy",
        "p",
        "sigma_xy_normal",
        "p_normal",
        "phi",
        "coordination",
        "kinetic_energy",
        "elastic_energy",
    ):
        assert np.all(np.isfinite(ts[col])), col
    assert ts["strain"][-1] == pytest.approx(0.3, abs=0.01)
    assert np.all(np.diff(ts["strain"]) > 0)
    # σ_xy < 0 for γ̇ > 0 (compression-positive stress), the packing stays jammed.
    assert np.mean(ts["sigma_xy"]) < 0
    assert np.all(ts["coordination"] > 3)
    summary = json.loads((smoke_run / "summary.json").read_text())
    assert summary["transient_cut_strain"] == 0.1
    for key in ("mu", "mu_yy", "mu_normal", "phi", "p", "sigma_yy"):
        assert math.isfinite(summary[key]["mean"]) and summary[key]["stderr"] > 0, key
    assert 0.05 < summary["mu"]["mean"] < 0.6
    assert 0.55 < summary["phi"]["mean"] < 0.72
    # The servo holds σ_yy at p0 (100 Pa) on average; the preparation ended at p0.
    assert summary["sigma_yy"]["mean"] == pytest.approx(100, rel=0.15)
    assert summary["preparation"]["p"] == pytest.approx(100, rel=0.02)
    # The summary's μ is |<σ_xy>|/<p> over the steady window of the series.
    keep = ts["strain"] >= 0.1 - 1e-12
    assert summary["mu"]["mean"] == pytest.approx(abs(ts["sigma_xy"][keep].mean()) / ts["p"][keep].mean(), rel=1e-12)
    assert (smoke_run / "packing.npz").is_file()


def test_one_and_two_threads_give_the_same_series(smoke_run, tmp_path):
    res = run_cli(["--preset", "smoke", "--threads", "1", "--quiet", "--out", str(tmp_path / "one")])
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "one" / "timeseries.csv").read_bytes() == (smoke_run / "timeseries.csv").read_bytes()


@pytest.mark.parametrize(
    "args, name",
    [
        (["--pressure", "-1"], "pressure"),
        (["--pressure", "nan"], "pressure"),
        (["--pressure", "abc"], "pressure"),
        (["--strain", "0"], "strain"),
        (["--n-particles", "10"], "n_particles"),
        (["--n-particles", "50", "--polydispersity", "0.99", "--dt", "1e-9"], "n_particles"),  # box too narrow
        (["--friction", "-0.1"], "friction"),
        (["--k1", "600"], "k1"),
        (["--shear-rate", "1", "--inertial-number", "0.01"], "shear_rate"),
        (["--shear-rate", "-1"], "shear_rate"),
        (["--control", "pressure"], "control"),
        (["--steady-strain", "0.5"], "steady_strain"),
        (["--dt", "1e-3"], "dt"),
        (["--preset", "huge"], "preset"),
    ],
)
def test_bad_input_names_the_parameter_exits_2_and_writes_nothing(tmp_path, args, name):
    out = tmp_path / "run"
    res = run_cli(args + ["--out", str(out)])
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert name in lines[0] and "invalid" in lines[0]
    assert not out.exists()


def test_resolve_takes_the_rate_from_the_flag_given():
    cfg = ss.resolve("smoke", dict(shear_rate=2.0))
    assert cfg["inertial_number"] == 0.0 and ss.shear_rate(cfg) == 2.0
    cfg = ss.resolve("smoke", dict(inertial_number=0.02))
    assert ss.shear_rate(cfg) == pytest.approx(0.02 * math.sqrt(100 / 2000) / 2.2e-3)


def test_box_stress_equals_sum_over_the_contact_list():
    """Contacts through the moving images included: Σ f ⊗ (x_i − x_j^image) / V from scene.contacts()."""
    rng = np.random.default_rng(3)
    s = ye.Scene()
    s.add_material(ye.HystereticAdhesiveMat(static_friction=0.3, dynamic_friction=0.3))
    L = np.array([0.012, 0.011, 0.013])
    s.set_periodic_box(tuple(L))
    s.gravity = (0, 0, 0)
    n = 5
    g = [(np.arange(n) + 0.5) * L[k] / n for k in range(3)]
    P = np.array(np.meshgrid(*g, indexing="ij")).reshape(3, -1).T + rng.normal(0, 1e-4, (n**3, 3))
    s.add_spheres(P, np.full(n**3, 0.53 * L.min() / n))
    box = s.periodic_box
    box.shear_rate = 20.0
    box.shear_offset = 0.3 * L[0]
    ye.add_streaming_velocity(s)
    s.dt = s.critical_dt()
    s.engines = [
        ye.ForceResetter(),
        ye.PeriodicBoxCollider(),
        ye.InteractionLoop(),
        ye.PeriodicBoxDeformation(measure=True),
        ye.NewtonIntegrator(),
    ]
    s.run(300)
    # One more step so short that nothing moves: its forces, the stress measured by the engine (before
    # the integrator) and the contact list all belong to the same positions.
    V = box.volume
    s.dt = 1e-30
    s.run(1)
    measured = s.engines[3].last_stress
    c = s.contacts()
    f, xi, xj = c["force"], c["position_i"], c["position_j"]
    assert len(f) > 100
    # position_j is the partner's image next to i (for pairs through the faces too).
    assert np.all(np.linalg.norm(xi - xj, axis=1) < 2 * 0.53 * L.min() / n)
    real_j = s.positions[c["id_j"]]
    through_y = np.abs(real_j[:, 1] - xj[:, 1]) > 0.5 * L[1]  # seen through the sheared faces
    assert through_y.sum() > 5
    expected = np.einsum("ci,cj->ij", f, xi - xj) / V
    tol = 1e-9 * np.abs(expected).max()
    assert np.allclose(measured["contact"], expected, rtol=1e-9, atol=tol)
    assert np.allclose(ye.box_stress(s)["contact"], expected, rtol=1e-9, atol=tol)
    assert abs(expected[0, 1]) > 0.01 * expected[1, 1]  # sheared: a real shear stress
    # Normal-only part: (f·n) n ⊗ l.
    branch = xi - xj
    nrm = branch / np.linalg.norm(branch, axis=1)[:, None]
    fn = np.einsum("ci,ci->c", f, nrm)[:, None] * nrm
    expected_n = np.einsum("ci,cj->ij", fn, branch) / V
    assert np.allclose(measured["contact_normal"], expected_n, rtol=1e-9, atol=tol)
    assert not np.allclose(expected_n, expected, rtol=1e-3, atol=1e-3 * np.abs(expected).max())


def test_resume_after_sigkill_is_bitwise_identical(smoke_run, tmp_path):
    """Killed after its first checkpoint, then resumed (on 1 thread): the same time series and
    summary as the uninterrupted smoke run (2 threads), byte for byte."""
    import os
    import signal
    import time

    out = tmp_path / "killed"
    # A longer shear than the smoke preset's, so that the kill lands mid-run; the series up to
    # strain 0.3 is the smoke run's (the same steps, the same checkpoints).
    args = ["--preset", "smoke", "--strain", "0.6", "--steady-strain", "0.1", "--quiet", "--out", str(out)]
    proc = subprocess.Popen(
        [PY, SCRIPT] + args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    ck = out / "checkpoint" / "state.npz"
    deadline = time.time() + 300
    while not ck.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "summary.json").exists()
    res = run_cli(["--resume", str(out), "--threads", "1", "--quiet"])
    assert res.returncode == 0, res.stderr
    full = tmp_path / "full"
    res = run_cli(args[:-1] + [str(full), "--threads", "2"])
    assert res.returncode == 0, res.stderr
    assert (out / "timeseries.csv").read_bytes() == (full / "timeseries.csv").read_bytes()
    a = json.loads((out / "summary.json").read_text())
    b = json.loads((full / "summary.json").read_text())
    for d in (a, b):
        d["preparation"].pop("wall_time_s")
    assert a == b
    # The first 0.3 of strain is the smoke run's series.
    smoke = (smoke_run / "timeseries.csv").read_text().splitlines()
    assert (full / "timeseries.csv").read_text().splitlines()[: len(smoke)] == smoke


def test_resume_refuses_other_flags_and_a_directory_without_a_run(smoke_run, tmp_path):
    res = run_cli(["--resume", str(smoke_run), "--pressure", "50"])
    assert res.returncode == 2 and "--resume" in res.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    res = run_cli(["--resume", str(empty)])
    assert res.returncode == 2 and "config.json" in res.stderr


def test_a_run_killed_in_its_preparation_is_finished_by_resume_with_the_same_bits(smoke_run, tmp_path):
    """SIGKILL while the box is prepared (config.json written, no checkpoint): --resume starts the
    run again and ends with the smoke run's series and summary, byte for byte; a second --resume
    of the finished run changes nothing."""
    import os
    import signal
    import time

    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [PY, SCRIPT, "--preset", "smoke", "--threads", "2", "--quiet", "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    deadline = time.time() + 300
    while not (out / "config.json").exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.005)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "checkpoint" / "state.npz").exists() and not (out / "summary.json").exists()
    res = run_cli(["--resume", str(out), "--quiet"])
    assert res.returncode == 0, res.stderr
    assert (out / "timeseries.csv").read_bytes() == (smoke_run / "timeseries.csv").read_bytes()
    a, b = (json.loads((d / "summary.json").read_text()) for d in (out, smoke_run))
    for d in (a, b):
        d["preparation"].pop("wall_time_s")
    assert a == b
    before = (out / "summary.json").read_bytes()
    res = run_cli(["--resume", str(out), "--quiet"])
    assert res.returncode == 0 and (out / "summary.json").read_bytes() == before
    assert "finished" in (out / "log.txt").read_text().splitlines()[-1]


def test_bad_packing_is_refused_before_anything_is_written(smoke_run, tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an npz")
    for args in (
        ["--packing", str(bad)],
        ["--packing", str(tmp_path / "missing.npz")],
        ["--packing", str(smoke_run / "packing.npz"), "--n-particles", "200"],
    ):
        out = tmp_path / "run"
        res = run_cli(["--preset", "smoke"] + args + ["--out", str(out)])
        assert res.returncode == 2, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1 and "--packing" in res.stderr
        assert not out.exists()


def test_packing_is_reused_for_another_shear_rate(smoke_run, tmp_path):
    out = tmp_path / "faster"
    res = run_cli(
        [
            "--preset",
            "smoke",
            "--inertial-number",
            "0.08",
            "--packing",
            str(smoke_run / "packing.npz"),
            "--quiet",
            "--out",
            str(out),
        ]
    )
    assert res.returncode == 0, res.stderr
    a, b = np.load(smoke_run / "packing.npz"), np.load(out / "packing.npz")
    assert np.array_equal(a["position"], b["position"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["preparation"]["packing"].endswith("packing.npz")
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["derived"]["inertial_number_target_pressure"] == pytest.approx(0.08)


def test_a_packing_is_sheared_at_the_runs_own_time_step(smoke_run, tmp_path):
    """--dt with --packing: the shear runs at the given dt, not the packing's (it once kept the
    packing's and recorded the flag's in config.json). Half the dt: twice the steps for the same
    strain, and another trajectory."""
    ref_dt = json.loads((smoke_run / "config.json").read_text())["parameters"]["dt"]
    outs = {}
    for name, dt in (("same", ref_dt), ("half", ref_dt / 2)):
        outs[name] = tmp_path / name
        res = run_cli(
            [
                "--preset",
                "smoke",
                "--strain",
                "0.05",
                "--steady-strain",
                "0.02",
                "--dt",
                repr(dt),
                "--packing",
                str(smoke_run / "packing.npz"),
                "--quiet",
                "--out",
                str(outs[name]),
            ]
        )
        assert res.returncode == 0, res.stderr
    s = {k: json.loads((d / "summary.json").read_text()) for k, d in outs.items()}
    assert s["half"]["shear_steps"] == pytest.approx(2 * s["same"]["shear_steps"], rel=0.01)
    t = {k: read_series(d / "timeseries.csv") for k, d in outs.items()}
    assert t["half"]["time"][-1] == pytest.approx(t["same"]["time"][-1], rel=0.01)
    assert not np.array_equal(t["half"]["sigma_xy"], t["same"]["sigma_xy"])


def test_constant_volume_shear_from_a_config_file(smoke_run, tmp_path):
    """control = volume (from --config): the box keeps its size; σ_yy is free to move."""
    conf = tmp_path / "c.json"
    conf.write_text(json.dumps({"control": "volume", "strain": 0.1, "steady_strain": 0.05, "preset": "smoke"}))
    out = tmp_path / "vol"
    res = run_cli(["--config", str(conf), "--packing", str(smoke_run / "packing.npz"), "--quiet", "--out", str(out)])
    assert res.returncode == 0, res.stderr
    ts = read_series(out / "timeseries.csv")
    height = np.load(smoke_run / "packing.npz")["box_size"][1]
    assert np.all(ts["box_height"] == height)
    assert np.ptp(ts["sigma_yy"]) > 0
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["parameters"]["control"] == "volume"
    # An unknown key in a config file is refused.
    conf.write_text(json.dumps({"pressur": 100}))
    res = run_cli(["--config", str(conf), "--out", str(tmp_path / "no")])
    assert res.returncode == 2 and "pressur" in res.stderr and not (tmp_path / "no").exists()


@pytest.mark.parametrize("gamma_dot, steps", [(30.0, 4000), (100.0, 4000)])
def test_power_balance_checks_the_shear_stress(gamma_dot, steps):
    """An elastic, frictionless, undamped packing sheared at constant volume: the energy of the
    fluctuations grows by the work of the shear, dE'/dt = −γ̇ V σ_xy (compression positive; SLLOD's
    energy balance), E' = E_kin (relative to the mean flow) + E_el. Checks σ_xy of the box stress
    and the work done through the moving images against energies computed without it."""
    rng = np.random.default_rng(5)
    s = ye.Scene()
    s.add_material(
        ye.HystereticAdhesiveMat(
            loading_stiffness=1000,
            unloading_stiffness_max=1000,
            normal_viscosity=0,
            tangential_viscosity=0,
            static_friction=0,
            dynamic_friction=0,
        )
    )
    L = np.array([0.016, 0.014, 0.015])
    s.set_periodic_box(tuple(L))
    s.gravity = (0, 0, 0)
    n = 6
    g = [(np.arange(n) + 0.5) * L[k] / n for k in range(3)]
    P = np.array(np.meshgrid(*g, indexing="ij")).reshape(3, -1).T + rng.normal(0, 5e-5, (n**3, 3))
    s.add_spheres(P, 0.52 * L.min() / n * (1 + 0.05 * rng.uniform(-1, 1, n**3)))
    box = s.periodic_box
    box.shear_rate = gamma_dot
    ye.add_streaming_velocity(s)
    s.dt = s.critical_dt()
    d = ye.PeriodicBoxDeformation(measure=True)
    s.engines = [ye.ForceResetter(), ye.PeriodicBoxCollider(), ye.InteractionLoop(), d, ye.NewtonIntegrator()]
    s.run(1)
    d.take_average()
    e0 = ye.box_kinetic_energy(s) + s.elastic_energy()
    s.run(steps)
    av = d.take_average()
    S = av["stress"]
    work = -gamma_dot * box.volume * s.dt * av["samples"] * 0.5 * (S[0, 1] + S[1, 0])
    gain = ye.box_kinetic_energy(s) + s.elastic_energy() - e0
    assert work > 0.03 * e0  # the shear did real work
    assert gain == pytest.approx(work, rel=0.03)
    assert box.volume == pytest.approx(np.prod(L), rel=1e-12)
