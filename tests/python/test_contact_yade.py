"""Cross-check of our contact kernel against real YADE.

Reference: YADE 2023.02a (Debian ``yade``), built-in LudingMat /
Ip2_LudingMat_LudingMat_LudingPhys / Law2_ScGeom_LudingPhys_Basic, driven by
scenarios/yade/law_probe_yade.py (regenerate by running that script; nothing is stored). Our side:
``yade_ext.normal_force_path`` (the engine's kernel) driven through exactly the overlaps and
approach rates YADE recorded, step by step.

Tolerance: with ``--settle`` (extra steps that remove YADE's one-step lag of k2, see the law's
README) the normal forces agree at every step to |f_ours - f_yade| <= 1e-9 |f_yade| + 1e-12 N
(observed: <= 2e-14 N, i.e. ~1e-13 of the largest force). Without it they differ by YADE's lag,
bounded by (kp + kc) * max |delta_{k+1} - delta_k|. Differences by design (walls, damping G0 shared
with the tangential direction, Coulomb mu |f_n|) are documented in
yade_ext/contact/hysteretic_adhesive/README.md; here particle-particle contacts only.
Runs in about 20 s (five YADE runs of about 3 s).
"""
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, REPO)
import yade_ext as ye  # noqa: E402

SCRIPT = os.path.join(REPO, "scenarios", "yade", "law_probe_yade.py")
RTOL, ATOL = 1e-9, 1e-12  # [1], [N]

# YADE is a dependency (scripts/bootstrap.sh installs it): without it these tests fail, not skip.
assert shutil.which(
    "yade"
), "the `yade` command (Debian package yade, installed by scripts/bootstrap.sh) is not on PATH"

# name: (kp, k1, kc, phi_f, gamma_n, path in units of the radius)
SCENARIOS = {
    # the contact_loop example: loading, unloading into adhesion, separation, limit branch
    "loop_example": (500, 100, 200, 0.05, 0.0, "0,0.06,0.02,0,0.10,0.03,-0.01"),
    # reversals on the adhesive branch, reloads, limit branch, strong adhesion
    "adhesive_reversals": (500, 100, 500, 0.05, 0.0, "0,0.02,0.003,0.015,0.001,0.08,0.02,0.07,0.005,0.01,-0.01"),
    # no adhesion, another stiffness ratio and plasticity depth
    "plastic_only": (300, 100, 0, 0.2, 0.0, "0,0.05,0.2,0.08,0.23,0.01,0.02,0"),
    # normal viscosity: YADE's G0 and our gamma_n enter the normal force the same way
    "damped": (500, 100, 200, 0.05, 2e-3, "0,0.06,0.01,0.05,0"),
}


def run_yade(tmp_path, name, kp, k1, kc, phi_f, gamma_n, path, settle=True):
    out = tmp_path / f"{name}{'' if settle else '_plain'}.csv"
    cmd = [
        "yade",
        "-x",
        "-n",
        SCRIPT,
        "--kp",
        str(kp),
        "--k1",
        str(k1),
        "--kc",
        str(kc),
        "--phi-f",
        str(phi_f),
        "--gamma-n",
        str(gamma_n),
        "--radius",
        "1e-3",
        "--path",
        path,
        "--speed",
        "0.01",
        "--dt",
        "1e-6",
        "--out",
        str(out),
    ] + (["--settle"] if settle else [])
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"YADE failed:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    z = np.load(str(out).replace(".csv", ".npz"))
    mat = ye.HystereticAdhesiveMat(
        unloading_stiffness_max=kp,
        loading_stiffness=k1,
        adhesion_stiffness=kc,
        plasticity_depth=phi_f,
        normal_viscosity=gamma_n,
    )
    fn, dmax = ye.normal_force_path(mat, z["overlap"], 1e-3, 1e-3, 1e-6, z["approach_rate"])
    return z, fn, dmax


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_normal_force_agrees_with_yade_at_every_step(tmp_path, name):
    kp, k1, kc, phi_f, gamma_n, path = SCENARIOS[name]
    z, fn, dmax = run_yade(tmp_path, name, kp, k1, kc, phi_f, gamma_n, path)
    f_yade = z["fn"]
    assert len(f_yade) > 10000 and np.abs(f_yade).max() > 1e-3  # a real loop was driven
    assert (f_yade < -1e-4).any() == (kc > 0)  # adhesion seen exactly when kc > 0
    # YADE keeps a contact at exactly delta = 0 (it breaks at delta < 0; docs/PHYSICS.md §2.2 and our
    # kernel at delta <= 0): there it reports the bare dashpot G0 * approach rate.
    touching = z["overlap"] == 0
    expected = f_yade - np.where(touching, gamma_n * z["approach_rate"], 0.0)
    np.testing.assert_allclose(fn, expected, rtol=RTOL, atol=ATOL)
    # The history variable agrees too (YADE's DeltMax, NaN while there is no contact).
    has = np.isfinite(z["DeltMax"]) & (z["overlap"] > 0)
    np.testing.assert_allclose(dmax[has], z["DeltMax"][has], rtol=1e-12, atol=1e-18)


def test_without_settling_yade_lags_by_one_step(tmp_path):
    """Plain YADE: the difference is YADE's k2 lag, present but bounded by (kp + kc) |step|."""
    kp, k1, kc, phi_f, gamma_n, path = SCENARIOS["adhesive_reversals"]
    z, fn, _ = run_yade(tmp_path, "lag", kp, k1, kc, phi_f, gamma_n, path, settle=False)
    step = np.abs(np.diff(z["overlap"])).max()
    diff = np.abs(fn - z["fn"])
    assert diff.max() <= (kp + kc) * step
    assert diff.max() > 1e3 * ATOL  # the lag is real, so --settle is needed for the tight check
