"""The element test in real YADE (scenarios/yade/simple_shear_yade.py): the smoke preset writes the
run directory of scenarios/simple_shear.py (same files, columns and summary keys), bad input is
refused as ours refuses it, the deterministic checks of the shear cell (--check), and the same smoke
packing sheared by both engines.

YADE is a dependency (scripts/bootstrap.sh installs it): without it these tests fail, not skip. All
runs use one thread (YADE -j 1, ours --threads 1) and fixed seeds, so each is deterministic.
"""
import csv
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scenarios"))
import simple_shear as ss  # noqa: E402

PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scenarios" / "yade" / "simple_shear_yade.py")
YADE = shutil.which("yade")
assert YADE, "the `yade` command (Debian package yade, installed by scripts/bootstrap.sh) is not on PATH"
#: YADE's own start-up lines on stderr (not ours).
YADE_BANNER = ("TCP python prompt", "Running script", "Welcome to Yade", "XMLRPC", "Using python")


def run_yade(args, timeout=300):
    return subprocess.run(
        [YADE, "-j", "1", "-x", "-n", SCRIPT] + args, cwd=ROOT, capture_output=True, text=True, timeout=timeout
    )


def our_lines(stderr: str) -> list[str]:
    return [x for x in stderr.strip().splitlines() if x.strip() and not x.startswith(YADE_BANNER)]


def read_series(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return rows, {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("yade_ss") / "run"
    res = run_yade(["--preset", "smoke", "--threads", "1", "--quiet", "--out", str(out)])
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return out


def test_smoke_preset_writes_the_run_directory_of_ours(smoke):
    for name in ("config.json", "packing.npz", "preparation.json", "timeseries.csv", "summary.json", "log.txt"):
        assert (smoke / name).is_file(), name
    cfg = json.loads((smoke / "config.json").read_text())
    assert cfg["host"] == "yade" and cfg["scenario"] == "simple_shear" and cfg["preset"] == "smoke"
    p = cfg["parameters"]
    assert p == dict(ss.PRESETS["smoke"], preset="smoke", threads=1)  # the presets are ours
    mp = cfg["yade_mapping"]
    assert (mp["k1"], mp["kp"], mp["ks"], mp["PhiF"], mp["G0"]) == (p["k1"], p["kp"], p["kt"], p["phi_f"], p["gamma_n"])
    assert mp["kc"] == pytest.approx(p["kc_ratio"] * p["kp"])
    assert mp["frictionAngle"] == pytest.approx(math.atan(p["friction"]))
    assert cfg["derived"]["servo_gain"] == pytest.approx(ss.servo_gain(p))
    rows, ts = read_series(smoke / "timeseries.csv")
    assert tuple(rows[0].keys()) == ss.COLUMNS
    assert ts["strain"][-1] == pytest.approx(0.3, abs=0.01) and np.all(np.diff(ts["strain"]) > 0)
    assert np.all(ts["sigma_xy"] < 0)  # compression positive: sigma_xy < 0 for gamma_dot > 0
    assert np.all(ts["coordination"] > 3)
    summary = json.loads((smoke / "summary.json").read_text())
    # Our summary writer on the series gives the same keys and values.
    series = [{k: (int(r[k]) if k == "samples" else float(r[k])) for k in ss.COLUMNS} for r in rows]
    ours = ss.summarise(series, p, ss.shear_rate(p))
    for key, value in ours.items():
        assert summary[key] == (pytest.approx(value, rel=1e-12) if not isinstance(value, (dict, str)) else value), key
    assert 0.05 < summary["mu"]["mean"] < 0.6 and 0.55 < summary["phi"]["mean"] < 0.72
    assert summary["sigma_yy"]["mean"] == pytest.approx(100, rel=0.15)  # the servo holds p0
    assert summary["mu_normal"]["mean"] == pytest.approx(summary["mu"]["mean"], abs=0.02)
    prep = json.loads((smoke / "preparation.json").read_text())
    assert prep["settled"] and prep["p"] == pytest.approx(100, rel=0.02)  # our preparation


def test_the_checks_of_the_shear_cell_pass():
    """Two spheres across the sheared y face (cellDist, the image velocity gamma_dot L_y, the stress
    routine against f (x) l / V, compression positive, YADE's sign error of the image velocity in its
    law), the kinetic stress, the normal-only stress with friction, a dilute lattice started on the
    affine field (no stress, no fluctuation velocity)."""
    res = subprocess.run(
        [YADE, "-j", "1", "-x", "-n", SCRIPT, "--check"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    text = res.stdout[res.stdout.index("{") :]
    out = json.loads(text[: text.rindex("}") + 1])
    for case in ("face", "kinetic", "friction", "lattice"):
        assert out[case]["ok"], (case, out[case])
    face = out["face"]
    assert face["cell_dist"][1] in (1.0, -1.0)
    assert face["image_velocity"][0] == pytest.approx(face["cell_dist"][1] * face["gamma_dot_L_y"], rel=1e-9)
    assert face["sigma_yy"] > 0
    assert res.returncode == 0


@pytest.mark.parametrize(
    "args, name",
    [
        (["--pressure", "-1"], "pressure"),
        (["--strain", "0"], "strain"),
        (["--k1", "500"], "k1"),  # LudingMat needs k1 < kp (ours allows k1 = kp)
        (["--control", "pressure"], "control"),
        (["--steady-strain", "0.5"], "steady_strain"),
        (["--shear-rate", "1", "--inertial-number", "0.01"], "shear_rate"),
        (["--preset", "huge"], "preset"),
        (["--packing", "no_such_packing.npz"], "--packing"),
    ],
)
def test_bad_input_names_the_parameter_exits_2_and_writes_nothing(tmp_path, args, name):
    out = tmp_path / "run"
    res = run_yade(args + ["--out", str(out)], timeout=120)
    assert res.returncode == 2, res.stderr
    lines = our_lines(res.stderr)
    assert len(lines) == 1, res.stderr
    assert name in lines[0] and "invalid" in lines[0], lines[0]
    assert not out.exists()


def test_a_packing_of_another_size_is_refused(smoke, tmp_path):
    res = run_yade(
        ["--packing", str(smoke / "packing.npz"), "--n-particles", "200", "--out", str(tmp_path / "r")], timeout=120
    )
    assert res.returncode == 2 and "150 particles" in our_lines(res.stderr)[0]
    assert not (tmp_path / "r").exists()


def test_volume_control_keeps_the_box(smoke, tmp_path):
    out = tmp_path / "vol"
    res = run_yade(
        [
            "--packing",
            str(smoke / "packing.npz"),
            "--n-particles",
            "150",
            "--control",
            "volume",
            "--strain",
            "0.03",
            "--steady-strain",
            "0.01",
            "--sample-strain",
            "0.005",
            "--n-blocks",
            "2",
            "--threads",
            "1",
            "--quiet",
            "--out",
            str(out),
        ]
    )
    assert res.returncode == 0, res.stderr[-3000:]
    _, ts = read_series(out / "timeseries.csv")
    _, ts_stress = read_series(smoke / "timeseries.csv")
    assert np.all(ts["box_height"] == ts["box_height"][0])
    assert ts["box_height"][0] == pytest.approx(ts_stress["box_height"][0], rel=1e-4)  # the packing's height
    assert ts["phi"][-1] == pytest.approx(ts["phi"][0], rel=1e-12)


def test_both_engines_shear_the_same_smoke_packing_alike(smoke, tmp_path):
    """Ours from the packing YADE sheared. Deterministic (one thread each, fixed seed), but two
    engines: the trajectories part after a few per cent of strain (chaos), so only the steady means
    compare, with broad tolerances: the 150-particle smoke box has block errors of 0.005-0.01 in mu,
    YADE's damping differs (G0 tangentially) and its law's sign error at the sheared faces biases mu
    by about -0.02 here (summary.json "yade_shift_velocity_error"). Measured: mu 0.236 (YADE) vs
    0.221 (ours), phi 0.6455 vs 0.6457."""
    out = tmp_path / "ours"
    res = subprocess.run(
        [
            PY,
            str(ROOT / "scenarios" / "simple_shear.py"),
            "--preset",
            "smoke",
            "--threads",
            "1",
            "--quiet",
            "--packing",
            str(smoke / "packing.npz"),
            "--out",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    y = json.loads((smoke / "summary.json").read_text())
    o = json.loads((out / "summary.json").read_text())
    _, ty = read_series(smoke / "timeseries.csv")
    _, to = read_series(out / "timeseries.csv")
    # The first sample (strain 0.005) is the same state sheared alike: sigma_yy within 5 %.
    assert ty["sigma_yy"][0] == pytest.approx(to["sigma_yy"][0], rel=0.05)
    assert ty["box_height"][0] == pytest.approx(to["box_height"][0], rel=1e-5)
    assert abs(y["mu"]["mean"] - o["mu"]["mean"]) < 0.06
    assert abs(y["phi"]["mean"] - o["phi"]["mean"]) < 0.005
    assert y["sigma_yy"]["mean"] == pytest.approx(o["sigma_yy"]["mean"], rel=0.2)
