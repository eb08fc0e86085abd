"""analysis.contact_history: pull-off forces from δ_max (against the engine's own law) and the
height profile of a checkpoint's contacts (synthetic states with known answers)."""
import json
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
import yade_ext as ye  # noqa: E402
from analysis import contact_history as ch  # noqa: E402

K1, KP, KC, PHI_F = 100.0, 500.0, 100.0, 0.05
A = 1e-3
D_STAR = KP / (KP - K1) * PHI_F * A  # 6.25e-5 m for a12 = 1 mm
CAP = KC * KP * PHI_F * A / (KP + KC)  # 4.1667e-3 N


def test_pull_off_closed_forms():
    f, dstar, cap = ch.pull_off_force(np.array([0.5 * D_STAR, D_STAR, 2 * D_STAR]), A, K1, KP, KC, PHI_F)
    np.testing.assert_allclose(dstar, D_STAR, rtol=1e-15)
    np.testing.assert_allclose(cap, CAP, rtol=1e-15)
    # δ_max = δ*/2: k2 = 300 N/m, f = kc (k2 − k1) δ̂ / (k2 + kc) = 100·200·3.125e-5/400
    assert f[0] == pytest.approx(1.5625e-3, rel=1e-12)
    assert f[1] == pytest.approx(CAP, rel=1e-12) and f[2] == pytest.approx(CAP, rel=1e-12)


def test_no_adhesion_or_no_plasticity_gives_no_pull_off():
    f, dstar, cap = ch.pull_off_force(np.array([1e-5, 1e-4]), A, K1, KP, 0.0, PHI_F)
    assert np.all(f == 0) and np.all(cap == 0)
    np.testing.assert_allclose(dstar, D_STAR, rtol=1e-15)  # plastic without adhesion: δ* exists
    f, dstar, cap = ch.pull_off_force(np.array([1e-5, 1e-4]), A, KP, KP, KC, PHI_F)
    assert np.all(f == 0) and np.all(cap == 0) and np.all(np.isinf(dstar))


def test_pull_off_through_the_bindings_equals_the_closed_form_everywhere():
    """The engine's pull-off (its kernel's branch) against kc (k2 − k1) δ̂ / (k2 + kc), δ̂ = min(δ_max,
    δ*), k2 = k1 + (kp − k1) δ̂/δ* (docs/PHYSICS.md §2.4), over random δ_max, a12 and materials."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        k1 = rng.uniform(10, 200)
        kp, kc, phi = k1 * rng.uniform(1.1, 10), rng.uniform(0, 2) * k1, rng.uniform(0.01, 0.5)
        a12 = rng.uniform(0.3e-3, 2e-3, 50)
        dstar = kp / (kp - k1) * phi * a12
        dmax = dstar * rng.uniform(0, 2, 50)
        f, ds, cap = ch.pull_off_force(dmax, a12, k1, kp, kc, phi)
        dhat = np.minimum(dmax, dstar)
        k2 = k1 + (kp - k1) * dhat / dstar
        np.testing.assert_allclose(ds, dstar, rtol=1e-14)
        np.testing.assert_allclose(f, kc * (k2 - k1) * dhat / (k2 + kc), rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(cap, kc * kp * phi * a12 / (kp + kc), rtol=1e-12, atol=1e-300)


def test_pull_off_binding_refuses_bad_input():
    mat = ye.HystereticAdhesiveMat(adhesion_stiffness=KC)
    with pytest.raises(ye.ParameterError, match=r"max_overlap\[1\] = -1.* must be a finite number >= 0"):
        ye.pull_off_force(mat, np.array([0.0, -1.0]), np.array([A, A]))
    with pytest.raises(ye.ParameterError, match="same shape"):
        ye.pull_off_force(mat, np.array([0.0, 1e-5]), np.array([A]))
    with pytest.raises(ye.ParameterError, match="linear model has no adhesion"):
        ye.pull_off_force(ye.LinearSpringDashpotMat(), np.array([0.0]), np.array([A]))


@pytest.mark.parametrize("peak_fraction, a2", [(0.5, 1e-3), (0.8, 0.6e-3), (1.6, 1e-3)])
def test_pull_off_equals_the_engine_laws_minimum(peak_fraction, a2):
    """Load to δ_max, unload to 0 quasi-statically with the C++ law: the most negative normal
    force is −f_adh(δ_max) (for δ_max > δ* the force follows kp(δ − φ_f a12) and δ_max is capped)."""
    a12 = 2 * A * a2 / (A + a2)
    dstar = KP / (KP - K1) * PHI_F * a12
    peak = peak_fraction * dstar
    d = np.concatenate([np.linspace(0, peak, 20001), np.linspace(peak, 0, 200001)[1:]])
    mat = ye.HystereticAdhesiveMat(adhesion_stiffness=KC, normal_viscosity=0.0)
    fn, _ = ye.normal_force_path(mat, d, A, a2)
    f_adh, _, _ = ch.pull_off_force(
        peak, a12, mat.loading_stiffness, mat.unloading_stiffness_max, KC, mat.plasticity_depth
    )
    assert -fn.min() == pytest.approx(float(f_adh), rel=1e-3)


def write_run(root, positions, radii, kinds, pairs, dmax, material=None):
    root.mkdir(parents=True, exist_ok=True)
    mat = {"loading_stiffness": K1, "unloading_stiffness_max": KP, "adhesion_stiffness": KC, "plasticity_depth": PHI_F}
    if material:
        mat.update(material)
    (root / "config.json").write_text(json.dumps({"material": mat}))
    (root / "checkpoint").mkdir(exist_ok=True)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    np.savez(
        root / "checkpoint" / "state.npz",
        position=np.asarray(positions, float),
        radius=np.asarray(radii, float),
        kind=np.asarray(kinds, np.uint8),
        history_id_i=pairs[:, 0],
        history_id_j=pairs[:, 1],
        history_max_overlap=np.asarray(dmax, float),
    )
    return root


@pytest.fixture
def synthetic(tmp_path):
    # pairs (0,1) at z = 5 mm, (2,3) at z = 5 mm, (4,5) at z = 15 mm, (5,6) with the fixed
    # particle 6 (excluded), (3, −1) with analytic wall 0 (excluded); all radii 1 mm (a12 = 1 mm);
    # r of the midpoints 70 mm, except (2,3) at 40 mm.
    pos = [
        [0.070, 0, 0.005],
        [0.070, 0, 0.005],
        [0.040, 0, 0.005],
        [0.040, 0, 0.005],
        [0.070, 0, 0.015],
        [0.070, 0, 0.015],
        [0.070, 0, 0.015],
    ]
    return write_run(
        tmp_path / "run",
        pos,
        [A] * 7,
        [0, 0, 0, 0, 0, 0, 1],
        [(0, 1), (2, 3), (4, 5), (5, 6), (3, -1)],
        [2 * D_STAR, 0.5 * D_STAR, 0.5 * D_STAR, 3 * D_STAR, 3 * D_STAR],
    )


def test_profile_classes_and_excludes_wall_contacts(synthetic):
    rows = ch.adhesion_profile(str(synthetic), z_edges=(0.0, 0.01, 0.02, 0.03))
    assert [r["n_contacts"] for r in rows] == [2, 1, 0]
    assert rows[0]["fraction_at_limit"] == 0.5
    assert rows[0]["median_dmax_over_dstar"] == pytest.approx(1.25)
    assert rows[0]["mean_pull_off"] == pytest.approx(0.5 * (CAP + 1.5625e-3), rel=1e-12)
    assert rows[1]["fraction_at_limit"] == 0.0  # the 3 δ* contact is with a fixed particle
    assert rows[1]["mean_pull_off_over_cap"] == pytest.approx(1.5625e-3 / CAP, rel=1e-12)
    assert math.isnan(rows[2]["mean_pull_off"])
    banded = ch.adhesion_profile(str(synthetic), z_edges=(0.0, 0.01), r_range=(0.05, 0.095))
    assert banded[0]["n_contacts"] == 1 and banded[0]["fraction_at_limit"] == 1.0
    table = ch.format_table(rows)
    assert "| 0–10 | 2 | 1.250 | 50.0% | 2.865 | 0.688 |" in table


def test_cli_prints_the_table(synthetic, capsys):
    assert ch.main([str(synthetic), "--z-edges-mm", "0,10,20"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 4 and "| 10–20 | 1 |" in out


def test_cli_bad_input(tmp_path, synthetic, capsys):
    assert ch.main([str(tmp_path / "nowhere")]) == ch.EXIT_BAD_INPUT
    assert "config.json: not found" in capsys.readouterr().err
    (tmp_path / "nockpt").mkdir()
    (tmp_path / "nockpt" / "config.json").write_text((synthetic / "config.json").read_text())
    assert ch.main([str(tmp_path / "nockpt")]) == ch.EXIT_BAD_INPUT
    assert "checkpoint/state.npz: not found" in capsys.readouterr().err
    bad = write_run(
        tmp_path / "bad", [[0, 0, 0]] * 2, [A] * 2, [0, 0], [(0, 1)], [1e-5], material={"plasticity_depth": -0.1}
    )
    assert ch.main([str(bad)]) == ch.EXIT_BAD_INPUT
    assert "material.plasticity_depth = -0.1" in capsys.readouterr().err
    ids = write_run(tmp_path / "ids", [[0, 0, 0]] * 2, [A] * 2, [0, 0], [(0, 5)], [1e-5])
    assert ch.main([str(ids)]) == ch.EXIT_BAD_INPUT
    assert "history_id_j outside [0, 2)" in capsys.readouterr().err
    ids = write_run(tmp_path / "ids_i", [[0, 0, 0]] * 2, [A] * 2, [0, 0], [(-1, 1)], [1e-5])
    assert ch.main([str(ids)]) == ch.EXIT_BAD_INPUT
    assert "history_id_i outside [0, 2)" in capsys.readouterr().err
    for flag, value in (("--z-edges-mm", "10,5"), ("--z-edges-mm", "a,b"), ("--r-range-mm", "1,2,3")):
        with pytest.raises(SystemExit) as exc:
            ch.main([str(synthetic), flag, value])
        assert exc.value.code == 2
        assert flag in capsys.readouterr().err
