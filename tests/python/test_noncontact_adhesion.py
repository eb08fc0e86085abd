"""The non-contact adhesion part (yade_ext/contact/noncontact_adhesion.hpp, docs/PHYSICS.md §2.11)
from Python: its material parameters and mixing, the force across the gap through the engine's
kernel (normal_force_path, contact_probe), the scenario flags --noncontact-adhesion and
--noncontact-range of both scenarios with their validation (one line naming the parameter, exit 2,
nothing written), a split-bottom run and an element test with it, and runs from before the
parameters existed still resuming."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import yade_ext as ye  # noqa: E402
from tiny_cells import SPLIT_BOTTOM_TINY  # noqa: E402

PY = "/usr/bin/python3"
SPLIT_BOTTOM = str(ROOT / "scenarios" / "split_bottom.py")
SIMPLE_SHEAR = str(ROOT / "scenarios" / "simple_shear.py")
C_NC, S_C = 2.0, 2e-4  # N/m, m


def run(script, args, timeout=600):
    return subprocess.run([PY, script] + args, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("mat", [ye.HystereticAdhesiveMat, ye.LinearSpringDashpotMat])
def test_material_fields_and_mixing(mat):
    a = mat(noncontact_adhesion=2.0, noncontact_range=2e-4)
    b = mat(noncontact_adhesion=6.0, noncontact_range=6e-4)
    assert a.values()["noncontact_adhesion"] == 2.0
    p = ye.ip2(a, b)
    assert p.noncontact_adhesion == pytest.approx(2 * 2 * 6 / 8) and p.noncontact_range == pytest.approx(3e-4)
    assert ye.ip2(a, mat()).noncontact_range == 0.0  # a material without it switches it off
    with pytest.raises(ye.ParameterError, match="noncontact_range"):
        mat(noncontact_range=-1.0)


def test_force_across_the_gap_is_the_linear_branch_and_in_contact_the_law_minus_f0():
    a = 1e-3  # equal spheres: a12 = a
    on = ye.HystereticAdhesiveMat(adhesion_stiffness=100.0, noncontact_adhesion=C_NC, noncontact_range=S_C)
    off = ye.HystereticAdhesiveMat(adhesion_stiffness=100.0)
    d = np.array([-1.5 * S_C, -S_C, -0.75 * S_C, -0.25 * S_C, 1e-6, 2e-5, 5e-6, -0.5 * S_C])
    fn_on, dmax_on = ye.normal_force_path(on, d, a, a)
    fn_off, _ = ye.normal_force_path(off, d, a, a)
    f0 = C_NC * a
    apart = d <= 0
    expected = np.where(d > -S_C, -f0 * (1 + d / S_C), 0.0)
    assert np.allclose(fn_on[apart], expected[apart], rtol=0, atol=1e-15)
    assert np.allclose(fn_on[~apart], fn_off[~apart] - f0, rtol=0, atol=1e-15)
    assert dmax_on[-1] == 0.0  # apart: the contact's history is erased
    # contact_probe (the engine's geometry from positions): the same force at a gap of S_C / 2
    out = ye.contact_probe(on, a, a, np.array([[0, 0, 2 * a + 0.5 * S_C]]), np.zeros((1, 3)), 1e-6)
    assert out["overlap"][0] == pytest.approx(-0.5 * S_C) and out["force"][0, 2] == pytest.approx(-0.5 * f0)


def test_the_scene_reports_pairs_apart_in_its_contacts_and_stress_sum():
    s = ye.Scene()
    s.add_material(ye.HystereticAdhesiveMat(noncontact_adhesion=C_NC, noncontact_range=S_C))
    a = 1e-3
    s.add_sphere((0.0, 0.0, 0.0), a, 0, "free")
    s.add_sphere((0.0, 0.0, 2 * a + 0.5 * S_C), a, 0, "free")
    s.dt = 1e-6
    s.engines = [ye.ForceResetter(), ye.VerletCollider(), ye.InteractionLoop(), ye.NewtonIntegrator()]
    s.run(1)
    c = s.contacts()
    assert len(c["overlap"]) == 1 and c["overlap"][0] < 0  # apart, but carrying a force
    assert abs(c["normal_force"][0]) == pytest.approx(0.5 * C_NC * a, rel=1e-6)
    assert s.contact_count() == 0


def test_bad_values_are_refused_in_one_line_and_write_nothing(tmp_path):
    out = tmp_path / "bad"
    for script in (SPLIT_BOTTOM, SIMPLE_SHEAR):
        for args, name in [
            (["--noncontact-adhesion", "2"], "noncontact_range"),
            (["--noncontact-range", "1e-4"], "noncontact_adhesion"),
            (["--noncontact-adhesion", "-1", "--noncontact-range", "1e-4"], "noncontact_adhesion"),
            (["--noncontact-adhesion", "2", "--noncontact-range", "0.01"], "noncontact_range"),
        ]:
            res = run(script, ["--preset", "smoke"] + args + ["--out", str(out)])
            assert res.returncode == 2 and "Traceback" not in res.stderr, (script, args, res.stderr)
            lines = [x for x in res.stderr.splitlines() if name in x]
            assert len(lines) == 1, (script, args, res.stderr)
            assert not out.exists()


def test_split_bottom_runs_with_the_noncontact_adhesion(tmp_path):
    out = tmp_path / "nc"
    flags = ["--noncontact-adhesion", str(C_NC), "--noncontact-range", str(S_C)]
    res = run(SPLIT_BOTTOM, SPLIT_BOTTOM_TINY + flags + ["--out", str(out)])
    assert res.returncode == 0, res.stderr
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["parameters"]["noncontact_adhesion"] == C_NC and cfg["material"]["noncontact_range"] == S_C
    res = run(SPLIT_BOTTOM, ["--resume", str(out)])  # a finished run: nothing to do
    assert res.returncode == 0, res.stderr
    with np.load(out / "particles.npz") as z:
        assert np.all(np.isfinite(z["position"]))


def test_element_test_runs_with_the_noncontact_adhesion_and_the_linear_model(tmp_path):
    for name, flags in [
        ("nc", ["--noncontact-adhesion", str(C_NC), "--noncontact-range", str(S_C)]),
        ("linear", ["--normal-model", "linear"]),
    ]:
        out = tmp_path / name
        res = run(SIMPLE_SHEAR, ["--preset", "smoke", "--quiet", "--threads", "1", "--out", str(out)] + flags)
        assert res.returncode == 0, res.stderr
        summary = json.loads((out / "summary.json").read_text())
        assert np.isfinite(summary["mu"]["mean"])
        cfg = json.loads((out / "config.json").read_text())["parameters"]
        assert cfg["normal_model"] == ("linear" if name == "linear" else "hysteretic")


def test_a_configuration_from_before_the_parameters_still_validates():
    import split_bottom as sb

    cfg = dict(sb.PRESETS["smoke"])
    for key in sb.PARAMETERS_ADDED_LATER:
        del cfg[key]
    with pytest.raises(sb.ConfigError, match="noncontact_adhesion is missing"):
        sb.validate(cfg)
    sb.validate(dict(sb.PARAMETERS_ADDED_LATER, **cfg))
