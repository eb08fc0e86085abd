"""A bed that turns with the outer cylinder as one block (strong adhesion, kc/kp = 1 on the
reduced preset): the radial erf fits have no step inside the cell, so their R_c is
extrapolated. The analysis must say so — in the report, the tables and the plots — and
measure the co-rotating share instead of publishing the extrapolated centre as a band."""
import math
import os
import sys

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, REPO)

import analysis  # noqa: E402
from analysis import results  # noqa: E402
from analysis.band import corotating_fraction  # noqa: E402
from analysis.selection import bulk_mask, interior_r_mask  # noqa: E402
from analysis.testing import make_synthetic_run  # noqa: E402


def set_omega_hat(path, omega_hat_of_rz):
    """Replace omega (and v_phi, momentum) of path/fields.npz by Omega_o * omega_hat(R, Z)."""
    f = os.path.join(path, "fields.npz")
    with np.load(f) as npz:
        data = {k: npz[k] for k in npz.files}
    run = analysis.load_run(path)
    R, Z = np.meshgrid(data["r"], data["z"], indexing="ij")
    omega = run.omega_drive * omega_hat_of_rz(R, Z)
    data["omega"] = omega
    data["v_phi"] = omega * R
    data["momentum"][..., 1] = data["density"] * omega * R
    np.savez(f, **data)


def plug(R, Z, z_slip=0.002):
    """omega_hat of a block sliding over the static bottom: 0 below z_slip at r < R_s, 1 above
    (the slip inside the bottom wall margin, as in the kc/kp = 1 reduced run)."""
    return np.where((R < 0.085) & (Z < z_slip), 0.0, 1.0)


def test_sharp_step_gives_the_volume_share_outside_the_step(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "run"), noise=0.0, with_particles=False)
    r0 = 0.050
    set_omega_hat(truth.path, lambda R, Z: (R >= r0).astype(float))
    run = analysis.load_run(truth.path)
    mask = bulk_mask(run)
    cols = run.r[interior_r_mask(run, 2.0 * run.width) & (run.r < 0.085)]
    lo, hi = cols.min(), cols.max()
    expect = (hi**2 - r0**2) / (hi**2 - lo**2)  # ∫ r dr over [r0, hi] / over [lo, hi]
    assert corotating_fraction(run, mask) == pytest.approx(expect, abs=0.02)
    set_omega_hat(truth.path, lambda R, Z: np.zeros_like(R))
    assert corotating_fraction(analysis.load_run(truth.path), mask) == 0.0


def test_synthetic_band_leaves_only_the_part_outside_it_corotating(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "run"), noise=0.0, with_particles=False)
    a = analysis.analyse(analysis.load_run(truth.path), analysis.AnalysisOptions(figures=False))
    s = a.summary
    assert s["R_c_surface_inside"] is True
    # the band runs from R_s at the bottom to 72 mm at the top: only the thin wedge
    # R_c(z) + 0.906 W(z) < r < R_s (omega_hat >= 0.9) turns with the outer ring, at the top
    # 81-85 mm of the 17-85 mm columns, i.e. about 1 % of the volume
    assert 0.003 < s["corotating_fraction"] < 0.05
    assert all(b["inside"] for b in s["band_slabs"])
    assert not any("turns with the outer cylinder" in n for n in s["notes"])


def test_plug_flow_is_reported_as_no_band_not_as_a_band_centre(tmp_path):
    truth = make_synthetic_run(str(tmp_path / "run"), noise=0.0)
    set_omega_hat(truth.path, plug)
    a = analysis.analyse(analysis.load_run(truth.path), analysis.AnalysisOptions(figures=False))
    s = a.summary
    assert s["R_c_surface_inside"] is False
    assert s["corotating_fraction"] == pytest.approx(1.0)
    assert any("turns with the outer cylinder" in n for n in s["notes"])
    assert not any(b["inside"] for b in s["band_slabs"] if b["ok"])
    md = analysis.report_markdown(a, [])
    assert "extrapolated" in md and "turns with the outer cylinder" in md
    # the figures draw no extrapolated centre on the field map (it would stretch the r axis)
    from analysis import plots

    fig = plots.plot_field_maps(a.run, a.band, a.mask, a.locus.gamma_dot_c)
    ax = fig.axes[0]
    assert ax.get_xlim()[0] >= a.run.r.min() * 1e3 - 2.0
    fig = plots.plot_band(a.run, a.band)
    assert fig.axes[0].get_xlim()[0] >= a.run.r.min() * 1e3 - 2.0
    assert any("extrapolated" in t.get_text() for t in fig.axes[0].get_legend().get_texts())


def test_sweep_tables_mark_an_extrapolated_centre(tmp_path):
    root = tmp_path / "sweep"
    make_synthetic_run(str(root / "kc_0"), noise=0.0, with_particles=False)
    t1 = make_synthetic_run(str(root / "kc_1"), kc_ratio=1.0, noise=0.0, with_particles=False)
    set_omega_hat(t1.path, plug)
    sw = results.publish(str(root), str(tmp_path / "out"), figures=False, say=lambda *a: None)
    by = {r["kc_ratio"]: r for r in sw["runs"]}
    assert by[0.0]["R_c_surface_inside"] is True and by[1.0]["R_c_surface_inside"] is False
    assert by[1.0]["corotating_fraction"] == pytest.approx(1.0)
    rows = [
        ln
        for ln in (tmp_path / "out" / "tables.md").read_text().splitlines()
        if ln.startswith("| 0 |") or ln.startswith("| 1 |")
    ]
    assert "(extrapolated)" not in rows[0]
    assert "(extrapolated)" in rows[1] and "| 1.00 |" in rows[1]
    assert math.isfinite(by[1.0]["R_c_surface"])  # the number stays in sweep.json, flagged


def test_published_summaries_keep_the_flag_and_old_ones_count_as_inside(tmp_path):
    import json
    from analysis.published import load_published

    root = tmp_path / "sweep"
    make_synthetic_run(str(root / "kc_0"), noise=0.0, with_particles=False)
    t1 = make_synthetic_run(str(root / "kc_1"), kc_ratio=1.0, noise=0.0, with_particles=False)
    set_omega_hat(t1.path, plug)
    out = tmp_path / "out"
    results.publish(str(root), str(out), figures=False, say=lambda *a: None)
    assert not any(s.centre_inside for s in load_published(str(out / "kc_1")).band.slabs)
    assert all(s.centre_inside for s in load_published(str(out / "kc_0")).band.slabs)
    # a summary.json from before the slabs carried "inside"
    p = out / "kc_0" / "summary.json"
    s = json.loads(p.read_text())
    for b in s["band_slabs"]:
        b.pop("inside")
    p.write_text(json.dumps(s))
    assert all(x.centre_inside for x in load_published(str(out / "kc_0")).band.slabs)
