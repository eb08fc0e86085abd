"""python3 -m analysis.band_audit: the split-bottom stress in the band's own frame (analysis/band_audit.py).

A synthetic run (analysis/testing.py) whose shear traction is rotated by a known angle α out of the
strain-rate direction: the audit must find α, |σ_nφ| = |τ| cos α, and the ×2 of the engineering
inertial number."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from analysis import band_audit  # noqa: E402
from analysis.rundir import load_run  # noqa: E402
from analysis.testing import make_synthetic_run  # noqa: E402


def rotate_traction(path: Path, alpha: float, sign: float = -1.0):
    """Rewrites sigma so that (σ_rφ, σ_zφ) = sign |τ| (cos α n + sin α n⊥), n = ∇ω/|∇ω|."""
    f = dict(np.load(path / "fields.npz"))
    d_r, d_z = np.gradient(f["omega"], f["r"], f["z"], edge_order=1)
    norm = np.hypot(d_r, d_z)
    with np.errstate(invalid="ignore", divide="ignore"):
        n_r, n_z = d_r / norm, d_z / norm
    tau = f["tau"]
    t_r = sign * tau * (math.cos(alpha) * n_r - math.sin(alpha) * n_z)
    t_z = sign * tau * (math.cos(alpha) * n_z + math.sin(alpha) * n_r)
    s = f["sigma"].copy()
    s[..., 0, 1] = s[..., 1, 0] = np.nan_to_num(t_r)
    s[..., 2, 1] = s[..., 1, 2] = np.nan_to_num(t_z)
    f["sigma"] = s
    np.savez(path / "fields.npz", **f)


@pytest.mark.parametrize("alpha_deg", [0.0, 20.0])
def test_frame_angle_and_element_test_mu(tmp_path, alpha_deg):
    make_synthetic_run(tmp_path / "run", mu=0.2, noise=0.0)
    rotate_traction(tmp_path / "run", math.radians(alpha_deg))
    a = band_audit.audit(load_run(tmp_path / "run"))
    m = a["measures"]
    assert m["tau_over_p"]["mu"] == pytest.approx(0.2, rel=1e-9)
    assert m["s_nphi_over_p"]["mu"] == pytest.approx(0.2 * math.cos(math.radians(alpha_deg)), rel=1e-6)
    assert a["misalignment_deg"]["median"] == pytest.approx(alpha_deg, abs=1e-6)
    # isotropic normal stress: σ_nn = p, so |σ_nφ|/σ_nn = |σ_nφ|/p
    assert m["s_nphi_over_s_nn_median"]["mu"] == pytest.approx(0.2 * math.cos(math.radians(alpha_deg)), rel=1e-6)


def test_traction_along_the_strain_rate_is_flagged(tmp_path):
    """Compression positive: the traction points against D. Along +D the angle is 180° − α."""
    make_synthetic_run(tmp_path / "run", mu=0.2, noise=0.0)
    rotate_traction(tmp_path / "run", math.radians(10.0), sign=+1.0)
    a = band_audit.audit(load_run(tmp_path / "run"))
    assert a["misalignment_deg"]["median"] == pytest.approx(170.0, abs=1e-6)


def test_engineering_inertial_number_and_margins(tmp_path):
    make_synthetic_run(tmp_path / "run", mu=0.2, noise=0.0)
    run = load_run(tmp_path / "run")
    fr = band_audit.band_frame(run)
    f = run.fields
    i_half = f["strain_rate"] * 2 * run.mean_radius * np.sqrt(run.material_density / f["p"])
    ok = np.isfinite(i_half) & (f["p"] > 0)
    assert np.allclose(fr["inertial_eng"][ok], 2 * i_half[ok])
    a = band_audit.audit(run)
    n = [r["n"] for r in a["margins"]]
    assert n[0] == a["measures"]["tau_over_p"]["n"] and n[0] >= n[1] >= n[2]  # larger margins, fewer bins
    assert all(r["mu"] == pytest.approx(0.2, rel=1e-9) for r in a["margins"] if r["n"] >= 3)


def test_cli_writes_report_and_rejects_a_run_without_stress(tmp_path):
    make_synthetic_run(tmp_path / "run", mu=0.2, noise=0.0)
    r = subprocess.run(
        [sys.executable, "-m", "analysis.band_audit", str(tmp_path / "run"), "--out", str(tmp_path / "out")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out" / "band_audit.md").read_text().startswith("# Band audit")
    f = dict(np.load(tmp_path / "run" / "fields.npz"))
    f.pop("sigma")
    np.savez(tmp_path / "run" / "fields.npz", **f)
    r = subprocess.run(
        [sys.executable, "-m", "analysis.band_audit", str(tmp_path / "run"), "--out", str(tmp_path / "bad")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "sigma" in r.stderr
    assert not (tmp_path / "bad").exists()
