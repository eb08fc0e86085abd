"""scripts/dt_study.py: one packing sheared at several dt, and the verdict of its report."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT / "scenarios"))
sys.path.insert(0, str(ROOT))
import dt_study  # noqa: E402
import split_bottom as sb  # noqa: E402
from analysis.testing import make_synthetic_run  # noqa: E402

SCRIPT = str(ROOT / "scripts" / "dt_study.py")
TINY = dict(n_particles=250, t_end=0.3, t_avg_start=0.04, avg_interval=0.02, settle_max_time=0.3)


def run(args):
    return subprocess.run(["/usr/bin/python3", SCRIPT] + args, cwd=ROOT, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    d = tmp_path_factory.mktemp("dt")
    (d / "tiny.json").write_text(json.dumps(TINY))
    out = d / "study"
    res = run(
        [
            "run",
            str(out),
            "--preset",
            "smoke",
            "--kc-ratios",
            "0",
            "--dts",
            "5e-6,4e-6",
            "--config",
            str(d / "tiny.json"),
        ]
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return out


def test_every_dt_starts_from_the_one_packing_and_records_energy(study):
    packing = sb.load_npz(study / "packing.npz")
    key = json.loads(str(packing["packing_key"]))
    assert key["dt"] == 5e-6  # settled once, with the preset's dt
    for dt in (5e-6, 4e-6):
        d = study / dt_study.run_name(0.0, dt)
        cfg = json.loads((d / "config.json").read_text())
        assert cfg["parameters"]["dt"] == dt and cfg["parameters"]["n_particles"] == 250
        stats = json.loads((d / "run_stats.json").read_text())
        assert stats["dt"] == dt and stats["steps"] == round(0.3 / dt)
        rows = np.genfromtxt(d / "energy.csv", delimiter=",", names=True)
        assert list(rows["time_s"]) == pytest.approx([0.25, 0.3])  # one row per 0.25 s checkpoint + the end
        assert np.all(rows["kinetic_J"] > 0) and np.all(rows["elastic_J"] > 0)
        assert np.all(rows["contacts"] > 100)
        # m g z of the mobile particles: 250 particles of ~1.1 mm at a few mm height.
        assert np.all((rows["potential_J"] > 1e-5) & (rows["potential_J"] < 1e-2))
        assert np.all(np.isfinite(rows["drive_power_W"]))
    # Both shear runs start from the study's packing (no settling of their own).
    for dt in (5e-6, 4e-6):
        log = (study / dt_study.run_name(0.0, dt) / "log.txt").read_text()
        assert "settling" not in log and f"{len(packing['radius'])} particles, dt = {dt:g} s" in log
    st = json.loads((study / dt_study.STUDY_FILE).read_text())
    assert st["dts"] == [4e-6, 5e-6] and st["kc_ratios"] == [0.0]


def test_report_tables_every_dt(study):
    res = run(["report", str(study)])
    assert res.returncode == 0, res.stderr[-3000:]
    s = json.loads((study / "dt_study.json").read_text())
    assert [(r["kc_ratio"], r["dt"], r["finished"]) for r in s["rows"]] == [(0.0, 4e-6, True), (0.0, 5e-6, True)]
    assert s["verdict"]["0"]["reference_dt"] == 4e-6
    md = (study / "dt_study.md").read_text()
    assert "## Results against dt" in md and "| 0 | 5 |" in md and "| 0 | 4 |" in md
    # The report leaves the study's own file alone: the study can be continued and reported again.
    st = json.loads((study / dt_study.STUDY_FILE).read_text())
    assert st["dts"] == [4e-6, 5e-6] and st["kc_ratios"] == [0.0]
    assert run(["report", str(study)]).returncode == 0
    # Published (no checkpoints, fields compressed): a study directory that reports the same.
    pub = study.parent / "published"
    assert run(["report", str(study), "--publish", str(pub)]).returncode == 0
    assert not list(pub.rglob("checkpoint")) and (pub / dt_study.run_name(0.0, 4e-6) / "energy.csv").is_file()
    assert run(["report", str(pub)]).returncode == 0
    again = json.loads((pub / "dt_study.json").read_text())
    assert [r["mu_macro"] for r in again["rows"]] == [r["mu_macro"] for r in s["rows"]]


def synthetic(tmp_path, mus, power=None):
    tmp_path.mkdir(parents=True, exist_ok=True)
    """A study directory of synthetic runs: μ per dt, the same energy record unless `power` says."""
    cfg = sb.resolve("quick", {})
    dts = sorted(mus)
    (tmp_path / dt_study.STUDY_FILE).write_text(
        json.dumps(dict(preset="quick", parameters=cfg, kc_ratios=[0.0], dts=dts))
    )
    for dt in dts:
        d = tmp_path / dt_study.run_name(0.0, dt)
        make_synthetic_run(str(d), mu=mus[dt], kc_ratio=0.0, noise=0.02, seed=3)
        rng = np.random.default_rng(5)  # the same record for every dt
        p = (power or {}).get(dt, 5e-5)
        lines = [sb.ENERGY_HEADER] + [
            f"{t:g},{1e-6 * (1 + 0.01 * rng.standard_normal())},2e-6,1e-3,"
            f"{p * (1 + 0.02 * rng.standard_normal())},{3000 + int(rng.integers(20))},0,0"
            for t in np.arange(3.0, 8.01, 0.25)
        ]
        (d / sb.ENERGY_FILE).write_text("\n".join(lines) + "\n")
    return tmp_path


def test_verdict_names_the_largest_dt_that_agrees_with_the_smallest(tmp_path):
    out = synthetic(tmp_path, {1e-6: 0.20, 2e-6: 0.20, 4e-6: 0.20, 6e-6: 0.26})
    s = dt_study.summarise(out)
    v = s["verdict"]["0"]
    assert (v["reference_dt"], v["largest_agreeing_dt"]) == (1e-6, 4e-6)
    six = next(r for r in s["rows"] if r["dt"] == 6e-6)
    assert not six["agrees"]["mu_macro"] and six["agrees"]["drive_power_W"]
    assert "✗" in dt_study.markdown(s).split("\n| 0 | 6 |")[1].split("\n")[0]


def test_a_changed_energy_balance_also_fails_the_agreement(tmp_path):
    out = synthetic(tmp_path, {1e-6: 0.2, 2e-6: 0.2, 4e-6: 0.2}, power={4e-6: 8e-5})
    s = dt_study.summarise(out)
    assert s["verdict"]["0"]["largest_agreeing_dt"] == 2e-6
    four = next(r for r in s["rows"] if r["dt"] == 4e-6)
    assert four["agrees"]["mu_macro"] and not four["agrees"]["drive_power_W"]


@pytest.mark.parametrize(
    "args,says",
    [
        (["--dts", "0,4e-6"], "--dts = '0,4e-6' is invalid: must be a comma-separated list of numbers > 0"),
        (["--dts", "1e-3"], "dt = 0.001 s is invalid: must be <="),
        (["--kc-ratios", "-1"], "--kc-ratios = '-1' is invalid"),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, args, says):
    out = tmp_path / "study"
    res = run(["run", str(out), "--preset", "smoke"] + args)
    assert res.returncode != 0 and says in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_report_of_a_directory_without_a_study_says_so(tmp_path):
    res = run(["report", str(tmp_path)])
    assert res.returncode != 0 and "holds no study.json" in res.stderr


def test_replicas_at_one_dt_give_the_run_to_run_spread_that_the_agreement_allows_for(tmp_path):
    """dt = 4 and 4.01 µs are one dt and two trajectories: their μ scatter (0.20 against 0.26) is
    the spread of a single run, so 0.23 at 2 µs agrees with 0.20 at 1 µs; without the replica it
    does not (the fit errors alone are ~0.001)."""
    with_replica = synthetic(tmp_path / "a", {1e-6: 0.20, 2e-6: 0.23, 4e-6: 0.20, 4.01e-6: 0.26})
    s = dt_study.summarise(with_replica)
    spread = s["verdict"]["0"]["realisation_spread"]
    assert spread["mu_macro"] == pytest.approx(0.06 / 2**0.5, rel=0.05)  # std of two values, ddof 1
    assert s["verdict"]["0"]["largest_agreeing_dt"] == 4.01e-6
    without = synthetic(tmp_path / "b", {1e-6: 0.20, 2e-6: 0.23, 4e-6: 0.20})
    s = dt_study.summarise(without)
    assert s["verdict"]["0"]["realisation_spread"]["mu_macro"] is None
    assert s["verdict"]["0"]["largest_agreeing_dt"] == 1e-6


def test_the_smallest_dt_with_a_replica_is_compared_as_the_mean_of_both(tmp_path):
    """The reference is the mean of the smallest dt's replica group (0.20 and 0.26: 0.23), with the
    error of a mean."""
    out = synthetic(tmp_path, {1e-6: 0.20, 1.005e-6: 0.26, 2e-6: 0.23})
    v = dt_study.summarise(out)["verdict"]["0"]
    assert v["reference_runs"] == [1e-6, 1.005e-6]
    mu, err = v["reference"]["mu_macro"]
    assert mu == pytest.approx(0.23, abs=0.005) and 0 < err < 0.01


def test_a_run_outside_the_grid_is_added_to_the_study_and_reported(tmp_path):
    """`one OUT KC DT` with a dt that is not in the study's list (a replica of one kc/kp only):
    study.json records it, and the report lists it with the grid's runs."""
    out = synthetic(tmp_path, {1e-6: 0.20, 2e-6: 0.20})
    make_synthetic_run(str(out / dt_study.run_name(0.0, 1.01e-6)), mu=0.21, kc_ratio=0.0, noise=0.02, seed=4)
    (out / dt_study.run_name(0.0, 1.01e-6) / sb.ENERGY_FILE).write_bytes(
        (out / dt_study.run_name(0.0, 1e-6) / sb.ENERGY_FILE).read_bytes()
    )
    dt_study.one(out, 0.0, 1.01e-6)  # finished: registered, nothing run
    st = json.loads((out / dt_study.STUDY_FILE).read_text())
    assert st["dts"] == [1e-6, 2e-6] and st["extra_runs"] == [[0.0, 1.01e-6]]
    dt_study.one(out, 0.0, 1.01e-6)  # registered once
    assert json.loads((out / dt_study.STUDY_FILE).read_text())["extra_runs"] == [[0.0, 1.01e-6]]
    s = dt_study.summarise(out)
    assert [r["dt"] for r in s["rows"]] == [1e-6, 1.01e-6, 2e-6]
    assert "| 0 | 1.01 |" in dt_study.markdown(s)
    assert s["verdict"]["0"]["reference_runs"] == [1e-6, 1.01e-6]  # 1 % exactly is still a replica
