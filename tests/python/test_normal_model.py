"""The second normal model (linear spring-dashpot, yade_ext/contact/linear_spring_dashpot/) from
Python: its material and Ip2, the probes, the per-pair choice of the model in a Scene (a pair of two
kinds refused), a checkpoint round trip, and the split-bottom flag --normal-model with its
validation (one line naming the parameter and its values, exit 2, nothing written)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
import yade_ext as ye  # noqa: E402


PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scenarios" / "split_bottom.py")
TINY = [
    "--preset",
    "smoke",
    "--n-particles",
    "250",
    "--t-end",
    "0.24",
    "--t-avg-start",
    "0.08",
    "--checkpoint-interval",
    "0.08",
    "--settle-max-time",
    "0.3",
    "--quiet",
    "--threads",
    "1",
]


def run_cli(args, timeout=600):
    return subprocess.run([PY, SCRIPT] + args, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def test_material_parameters_and_validation():
    m = ye.LinearSpringDashpotMat(normal_stiffness=800.0, normal_viscosity=1e-3)
    assert m.normal_stiffness == 800.0 and m.values()["normal_viscosity"] == 1e-3
    names = [p["name"] for p in ye.LinearSpringDashpotMat.parameters()]
    assert names[:3] == ["density", "normal_stiffness", "normal_viscosity"]
    with pytest.raises(ye.ParameterError, match="normal_stiffness"):
        ye.LinearSpringDashpotMat(normal_stiffness=-1.0)
    with pytest.raises(TypeError, match="adhesion_stiffness"):
        ye.LinearSpringDashpotMat(adhesion_stiffness=1.0)
    p = ye.ip2(ye.LinearSpringDashpotMat(normal_stiffness=500.0), ye.LinearSpringDashpotMat(normal_stiffness=300.0))
    assert isinstance(p, ye.LinearSpringDashpotPhys) and p.normal_stiffness == pytest.approx(375.0)


def test_normal_force_path_is_the_spring_line_plus_the_dashpot():
    m = ye.LinearSpringDashpotMat(normal_stiffness=500.0, normal_viscosity=2e-3)
    d = np.array([1e-5, 3e-5, 2e-5, -1e-6, 1e-5])
    rate = np.array([1e-3, 1e-3, -1e-3, 0.0, 0.0])
    fn, dmax = ye.normal_force_path(m, d, 1e-3, 1e-3, approach_velocities=rate)
    expected = np.where(d > 0, 500.0 * d + 2e-3 * rate, 0.0)
    assert np.allclose(fn, expected, rtol=1e-14, atol=0)
    assert list(dmax) == [1e-5, 3e-5, 3e-5, 0.0, 1e-5]  # recorded, erased when the contact opens


def test_scene_picks_the_model_per_pair_and_refuses_a_mixed_pair():
    s = ye.Scene()
    s.add_material(ye.LinearSpringDashpotMat())
    with pytest.raises(ye.ParameterError, match="'linear' and 'hysteretic'"):
        s.add_material(ye.HystereticAdhesiveMat())
    assert len(s.materials) == 1 and isinstance(s.materials[0], ye.LinearSpringDashpotMat)
    assert "Law2_ScGeom_LinearSpringDashpotPhys_Basic" in ye.InteractionLoop().name


def test_checkpoint_of_a_linear_scene_restarts_bitwise():
    def scene():
        s = ye.Scene()
        s.add_material(ye.LinearSpringDashpotMat(static_friction=0.3, dynamic_friction=0.3))
        s.add_wall(ye.Wall.plane_z(0.0, side=+1, material=0))
        rng = np.random.default_rng(2)
        for k in range(40):  # a jittered lattice 2.2 mm apart: no overlap at the start
            x = 2.2e-3 * np.array([k % 3, (k // 3) % 3, k // 9]) + [1.1e-3, 1.1e-3, 1.2e-3]
            s.add_sphere(x + rng.uniform(-5e-5, 5e-5, 3), 1e-3, 0, "free")
        s.dt = s.critical_dt()
        s.threads = 1
        s.engines = [
            ye.ForceResetter(),
            ye.VerletCollider(),
            ye.InteractionLoop(),
            ye.GravityEngine(),
            ye.NewtonIntegrator(),
        ]
        return s

    a = scene()
    a.run(3000)
    state = a.get_state()
    assert len(state["history_id_i"]) > 0 and np.any(state["history_tangential_spring"] != 0)
    a.run(2000)
    b = scene()
    b.set_state(state)
    b.run(2000)
    assert np.array_equal(a.get_state()["position"], b.get_state()["position"])


def test_bad_normal_model_is_refused_in_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "bad"
    res = run_cli(["--normal-model", "hertz", "--out", str(out)])
    assert res.returncode == 2 and "Traceback" not in res.stderr
    lines = [x for x in res.stderr.splitlines() if "normal_model" in x]
    assert len(lines) == 1 and "'hysteretic'" in lines[0] and "'linear'" in lines[0], res.stderr
    assert not out.exists()
    res = run_cli(["--normal-model", "linear", "--kc-ratio", "0.2", "--out", str(out)])
    assert res.returncode == 2 and "kc_ratio" in res.stderr and "normal_model = 'linear'" in res.stderr, res.stderr
    assert not out.exists()


def test_split_bottom_runs_with_the_linear_model(tmp_path):
    out = tmp_path / "linear"
    res = run_cli(TINY + ["--normal-model", "linear", "--out", str(out)])
    assert res.returncode == 0, res.stderr
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["parameters"]["normal_model"] == "linear"
    assert cfg["material"]["model"] == "linear" and cfg["material"]["normal_stiffness"] == 500.0
    with np.load(out / "particles.npz") as z:
        assert np.all(np.isfinite(z["position"]))
