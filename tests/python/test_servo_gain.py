"""The element test's stress servo gain (scenarios/simple_shear.py servo_gain, docs/PHYSICS.md §11):
the same for every contact stiffness (a stiffer material needs the same box strain rate for the
same relative stress error, so a gain falling as 1/k1 let sigma_yy swing by +-150 % at k1 x 50:
docs/results/servo/), r_s/p0 in 1/(Pa s), the legacy servo_time of runs configured before
servo_rate with its old gain (so they resume bit for bit), and the validation of both."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scenarios"))
import simple_shear as ss  # noqa: E402


def test_gain_is_rate_over_pressure_and_independent_of_the_stiffness():
    base = dict(ss.PRESETS["standard"])
    stiff = dict(base, k1=5000.0, kp=5000.0)
    assert ss.servo_gain(base) == pytest.approx(base["servo_rate"] / base["pressure"], rel=1e-15)
    assert ss.servo_gain(stiff) == ss.servo_gain(base)
    # the relaxation time 1/(g K), K = k1/(2<a>), falls as 1/k1: the servo is as fast as it needs to be
    assert ss.servo_relaxation_time(stiff) == pytest.approx(ss.servo_relaxation_time(base) / 50, rel=1e-12)
    # the default reproduces the earlier preset's gain for the paper material at 100 Pa
    legacy = {k: v for k, v in base.items() if k != "servo_rate"}
    legacy["servo_time"] = 0.01
    assert ss.servo_gain(base) == pytest.approx(ss.servo_gain(legacy), rel=1e-12)
    assert ss.servo_gain(dict(legacy, k1=5000.0, kp=5000.0)) == pytest.approx(ss.servo_gain(legacy) / 50)


def test_legacy_servo_time_validates_and_bad_values_are_named():
    base = dict(ss.PRESETS["standard"], mean_radius=1.1e-3)
    legacy = {k: v for k, v in base.items() if k != "servo_rate"}
    ss.validate(dict(legacy, servo_time=0.01))  # a run configured before servo_rate
    with pytest.raises(ss.ConfigError, match="servo_time"):
        ss.validate(dict(legacy, servo_time=-1.0))
    with pytest.raises(ss.ConfigError, match="servo_rate"):
        ss.validate(dict(base, servo_rate=0.0))
    with pytest.raises(ss.ConfigError, match="servo_rate is missing"):
        ss.validate(legacy)


def test_servo_table_reads_published_runs_and_refuses_unfinished_ones(tmp_path, capsys):
    import csv
    import json

    sys.path.insert(0, str(ROOT / "scripts"))
    import servo_table

    run = ROOT / "docs" / "results" / "element_test" / "mu0_I1e-2"
    out = tmp_path / "t.md"
    assert servo_table.main([str(run), "--out", str(out)]) == 0
    rows = json.loads(out.with_suffix(".json").read_text())
    with open(run / "timeseries.csv") as f:
        samples = [r for r in csv.DictReader(f) if float(r["strain"]) >= 0.5]
    syy = [float(r["sigma_yy"]) for r in samples]
    assert rows[0]["syy_mean"] == pytest.approx(sum(syy) / len(syy), rel=1e-12)
    assert rows[0]["gain"] == pytest.approx(1 / (100 / 2.2e-3 * 0.01))  # its servo_time of 0.01 s
    assert "| mu0_I1e-2 |" in out.read_text()
    assert servo_table.main([str(tmp_path)]) == 2
    assert "runs = " in capsys.readouterr().err
