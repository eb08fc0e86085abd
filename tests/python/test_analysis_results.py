"""analysis.results: publishing a kc sweep from synthetic runs with known answers."""
import json
import re
import numpy as np

import pytest

from analysis import results
from analysis.testing import make_synthetic_run


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    truth = {}
    for kc, mu, b in ((0.0, 0.15, 0.0), (1.0, 0.15, 2e-4)):
        d = root / f"kc_{kc:g}"
        truth[kc] = make_synthetic_run(str(d), mu=mu, b=b, kc_ratio=kc, noise=0.0)
        # Sensitivity variants: synthetic fields with a known μ shift, in the layout the scenario writes.
        for name, dmu in (("w0.5", 0.003), ("w2", -0.003), ("first_half", 0.0015), ("second_half", -0.0015)):
            v = d / "sensitivity" / name
            make_synthetic_run(
                str(v), mu=mu + dmu, b=b, kc_ratio=kc, noise=0.0, with_particles=False, with_run_stats=False
            )
            if name.startswith("w"):
                f = dict(np.load(v / "fields.npz"))
                f["width"] = np.asarray(float(f["width"]) * (0.5 if name == "w0.5" else 2.0))
                np.savez(v / "fields.npz", **f)
    (root / "kc_0.4").mkdir()  # a run not started yet (no fields.npz) is skipped
    # A run still going: fields.npz from its last checkpoint, averaged over part of the window,
    # but no run_stats.json. It must not be published as a result.
    make_synthetic_run(str(root / "kc_0.2"), mu=0.3, b=0.0, kc_ratio=0.2, noise=0.0, with_run_stats=False)
    out = root / "published"
    sw = results.publish(str(root), str(out), figures=False, say=lambda *a: None)
    return root, out, sw, truth


def test_every_finished_run_is_published_in_kc_order(sweep):
    root, out, sw, _ = sweep
    assert [r["kc_ratio"] for r in sw["runs"]] == [0.0, 1.0]
    for kc in ("kc_0", "kc_1"):
        assert (out / kc / "summary.json").is_file() and (out / kc / "yield_locus.csv").is_file()
        assert not (out / kc / "particles.npz").exists()
    assert (out / "comparison" / "comparison.md").is_file()
    assert json.loads((out / "sweep.json").read_text())["runs"][0]["kc_ratio"] == 0.0


def test_published_files_name_the_directories_without_this_machines_path(sweep):
    # The sweep is analysed by its absolute path; the published files name the directories only,
    # so that they read the same on any machine.
    root, out, _, _ = sweep
    assert json.loads((out / "sweep.json").read_text())["sweep_dir"] == root.name
    for kc in ("kc_0", "kc_1"):
        assert json.loads((out / kc / "summary.json").read_text())["run_dir"] == kc
        assert f"Run directory: `{kc}`" in (out / kc / "report.md").read_text()
    assert [r["run_dir"] for r in json.loads((out / "comparison" / "comparison.json").read_text())["runs"]] == [
        "kc_0",
        "kc_1",
    ]
    assert f"Source: sweep directory `{root.name}`" in (out / "tables.md").read_text()
    for f in out.rglob("*"):
        if f.suffix in (".json", ".md", ".csv"):
            assert str(root) not in f.read_text(), f


def test_the_kc0_locus_slope_is_recovered(sweep):
    _, _, sw, _ = sweep
    assert sw["runs"][0]["mu_macro"] == pytest.approx(0.15, rel=0.01)
    assert sw["runs"][1]["nonlinear_b"] > 0  # the kc = 1 locus curves upward


def test_sensitivity_tables_hold_the_variants_with_their_shifts(sweep):
    root, out, sw, _ = sweep
    by = {(r["kc_ratio"], r["variant"]): r for r in sw["width"] + sw["window"]}
    assert set(by) == {(kc, v) for kc in (0.0, 1.0) for v in results.VARIANTS}
    assert by[(0.0, "w0.5")]["mu_macro"] == pytest.approx(0.153, rel=0.01)
    assert by[(0.0, "w2")]["mu_macro"] == pytest.approx(0.147, rel=0.01)
    assert by[(0.0, "w2")]["coarse_graining_width"] == pytest.approx(4 * by[(0.0, "w0.5")]["coarse_graining_width"])
    # Threshold rows: one per factor and run, γ̇_c scaled.
    th = [r for r in sw["threshold"] if r["kc_ratio"] == 0.0]
    assert [r["factor"] for r in th] == list(results.THRESHOLD_FACTORS)
    g1 = next(r["gamma_dot_c"] for r in th if r["factor"] == 1.0)
    assert next(r["gamma_dot_c"] for r in th if r["factor"] == 4.0) == pytest.approx(4 * g1)
    # Shear length t_av·γ̇_c over the averaged window of fields.npz (t_start .. t_end).
    with np.load(root / "kc_0" / "fields.npz") as f:
        t_av = float(f["t_end"]) - float(f["t_start"])
    for r in th:
        assert r["shear_length"] == pytest.approx(t_av * r["gamma_dot_c"], rel=1e-12)
    md = (out / "tables.md").read_text()
    for head in ("## Runs", "## Coarse-graining width", "## Strain-rate threshold", "## Averaging window"):
        assert head in md
    assert "| shear length |" in md
    assert "+2.0 %" in md and "-2.0 %" in md  # w0.5 / w2 rows relative to w = <a>


def test_a_run_without_run_stats_is_listed_as_unfinished_not_published(sweep):
    root, out, sw, _ = sweep
    assert 0.2 not in [r["kc_ratio"] for r in sw["runs"]]
    assert not (out / "kc_0.2").exists()
    assert [u["run"] for u in sw["unfinished"]] == ["kc_0.2"]
    assert sw["unfinished"][0]["kc_ratio"] == 0.2
    assert "Not finished when these tables were written: kc/kp = 0.2" in (out / "tables.md").read_text()
    assert not any(r["preliminary"] for r in sw["runs"])


def test_unfinished_runs_are_analysed_on_request_and_labelled(sweep, tmp_path):
    root, _, _, _ = sweep
    sw = results.publish(str(root), str(tmp_path / "pre"), figures=False, say=lambda *a: None, include_unfinished=True)
    by = {r["kc_ratio"]: r for r in sw["runs"]}
    assert sorted(by) == [0.0, 0.2, 1.0]
    assert by[0.2]["preliminary"] and not by[0.0]["preliminary"]
    assert by[0.2]["mu_macro"] == pytest.approx(0.3, rel=0.01)
    assert "| 0.2 (preliminary) |" in (tmp_path / "pre" / "tables.md").read_text()


def test_a_sweep_with_only_unfinished_runs_is_refused_with_a_hint(tmp_path, capsys):
    make_synthetic_run(str(tmp_path / "kc_0"), mu=0.15, kc_ratio=0.0, noise=0.0, with_run_stats=False)
    assert results.main([str(tmp_path), "--out", str(tmp_path / "pub"), "--no-figures", "-q"]) == 2
    err = capsys.readouterr().err
    assert "no finished kc_* run" in err and "kc_0" in err and "--include-unfinished" in err
    assert not (tmp_path / "pub").exists()


def test_a_directory_without_runs_is_refused(tmp_path, capsys):
    assert results.main([str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "no finished kc_* run" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_single_run_cut_short_says_preliminary_in_its_notes(tmp_path):
    from analysis.rundir import load_run

    d = tmp_path / "kc_0"
    make_synthetic_run(str(d), mu=0.15, kc_ratio=0.0, noise=0.0, with_run_stats=False)
    assert not any("PRELIMINARY" in n for n in load_run(str(d)).notes)  # averaged to the planned end
    f = dict(np.load(d / "fields.npz"))
    f["t_end"] = np.asarray(30.0)  # last checkpoint at 30 s of the planned 60 s
    np.savez(d / "fields.npz", **f)
    notes = load_run(str(d)).notes
    assert any("PRELIMINARY" in n and "30 s of the planned t_end = 60 s" in n for n in notes)


def test_keep_published_keeps_a_run_whose_directory_is_gone(tmp_path):
    # First stage: kc = 0 and kc = 1 published. Next stage: the kc = 0 run directory is gone
    # (fresh checkout), a new kc = 0.5 run is finished; --keep-published keeps kc = 0 from its files.
    first = tmp_path / "first"
    for kc, mu, b in ((0.0, 0.15, 0.0), (1.0, 0.15, 2e-4)):
        make_synthetic_run(str(first / f"kc_{kc:g}"), mu=mu, b=b, kc_ratio=kc, noise=0.0)
        v = first / f"kc_{kc:g}" / "sensitivity" / "w2"
        make_synthetic_run(
            str(v), mu=mu - 0.003, b=b, kc_ratio=kc, noise=0.0, with_particles=False, with_run_stats=False
        )
    out = tmp_path / "published"
    sw1 = results.publish(str(first), str(out), figures=True, say=lambda *a: None)
    # the published report links only the figures published beside it and names the ones left out
    md0 = (out / "kc_0" / "report.md").read_text()
    for name in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md0):
        assert (out / "kc_0" / name).is_file(), name
    assert "](particles_front.png)" in md0 and "](particles_top.png)" not in md0
    assert not (out / "kc_0" / "particles_top.png").exists()
    assert "Not published with this report" in md0 and "`particles_top.png`" in md0
    second = tmp_path / "second"
    make_synthetic_run(str(second / "kc_0.5"), mu=0.2, b=1e-4, kc_ratio=0.5, noise=0.0)
    make_synthetic_run(str(second / "kc_1"), mu=0.15, b=2e-4, kc_ratio=1.0, noise=0.0)  # analysed again
    said = []
    sw2 = results.publish(str(second), str(out), figures=True, say=said.append, keep_published=True)
    assert [r["kc_ratio"] for r in sw2["runs"]] == [0.0, 0.5, 1.0]
    kept = sw2["runs"][0]
    assert kept["published_only"] and not sw2["runs"][1].get("published_only")
    assert kept["mu_macro"] == sw1["runs"][0]["mu_macro"]  # the published number, not recomputed
    assert kept["wall_time_s"] == sw1["runs"][0]["wall_time_s"]
    assert any("kc/kp = 0: kept from its published files" in m for m in said)
    # its sensitivity rows of the earlier sweep.json stay; kc = 1 has the rows of the new analysis
    assert [r["kc_ratio"] for r in sw2["width"]] == [0.0]
    assert [r["factor"] for r in sw2["threshold"] if r["kc_ratio"] == 0.0] == list(results.THRESHOLD_FACTORS)
    comp = json.loads((out / "comparison" / "comparison.json").read_text())
    assert [r["label"] for r in comp["runs"]] == ["kc/kp = 0", "kc/kp = 0.5", "kc/kp = 1"]
    assert comp["runs"][0]["mu_macro"] == pytest.approx(sw1["runs"][0]["mu_macro"])
    assert (out / "comparison" / "comparison_yield_locus.png").stat().st_size > 1000
    md = (out / "tables.md").read_text()
    assert "| 0 (published) |" in md and "kept from their earlier published files" in md
    # without the flag the kc = 0 run is not part of the new sweep's tables
    sw3 = results.publish(str(second), str(tmp_path / "other"), figures=False, say=lambda *a: None)
    assert [r["kc_ratio"] for r in sw3["runs"]] == [0.5, 1.0]


def test_a_broken_published_run_is_refused_with_the_file_named(tmp_path):
    from analysis.errors import AnalysisInputError

    out = tmp_path / "published"
    (out / "kc_0").mkdir(parents=True)
    (out / "kc_0" / "summary.json").write_text("{not json")
    (out / "kc_0" / "yield_locus.csv").write_text("p,tau\n1,0.2\n")
    second = tmp_path / "second"
    make_synthetic_run(str(second / "kc_0.5"), mu=0.2, b=1e-4, kc_ratio=0.5, noise=0.0)
    with pytest.raises(AnalysisInputError, match="summary.json"):
        results.publish(str(second), str(out), figures=False, say=lambda *a: None, keep_published=True)


def test_pressure_edges_are_round_and_cover_p_max():
    assert results.pressure_edges(470.0) == [0, 100, 200, 300, 400, 500]
    assert results.pressure_edges(230.0) == [0, 50, 100, 150, 200, 250]
    assert results.pressure_edges(40.0) == [0, 10, 20, 30, 40, 50]
    assert results.pressure_edges(0.0) == [] and results.pressure_edges(float("nan")) == []


def test_pressure_classes_locate_the_adhesive_strength(sweep):
    """kc = 0: |τ| = 0.15 p, so every class has |τ|/p = 0.15 and no excess; kc = 1:
    |τ| = 0.15 p + 2e-4 p², so |τ|/p = 0.15 + 2e-4 p grows class by class and the mean excess
    over the kc = 0 locus is 2e-4 <p²> ≥ 2e-4 <p>²."""
    _, out, sw, _ = sweep
    pc = sw["pressure"]
    assert pc["mu0"] == pytest.approx(0.15, rel=0.01)
    assert pc["edges"][0] == 0 and len(pc["edges"]) == results.PRESSURE_CLASSES + 1
    for factor in results.PRESSURE_FACTORS:
        flat = [r for r in pc["rows"] if r["kc_ratio"] == 0.0 and r["factor"] == factor and r["n"]]
        curved = [r for r in pc["rows"] if r["kc_ratio"] == 1.0 and r["factor"] == factor and r["n"]]
        assert len(flat) >= 2 and len(curved) >= 2
        for r in flat:
            assert r["median_mu"] == pytest.approx(0.15, rel=0.01)
            assert abs(r["mean_excess"]) < 0.01 * r["mean_tau"]
        mus = [r["median_mu"] for r in curved]
        assert mus == sorted(mus) and mus[-1] > mus[0] + 1e-4 * (curved[-1]["p_lo"] - curved[0]["p_hi"])
        for r in curved:
            assert r["mean_excess"] == pytest.approx(r["mean_tau"] - pc["mu0"] * r["mean_p"], rel=1e-12)
            assert r["mean_excess"] >= 2e-4 * r["mean_p"] ** 2 * 0.98
            assert r["median_mu"] == pytest.approx(0.15 + 2e-4 * r["mean_p"], rel=0.05)
    md = (out / "tables.md").read_text()
    assert "## The locus by pressure class" in md and f"(μ_0 = {pc['mu0']:.4f}" in md


def test_loci_by_threshold_figure_draws_each_run_at_each_factor():
    """One panel per factor; per run a scatter and the line through its class means."""
    from analysis import plots

    rng = np.random.default_rng(0)
    points = []
    for kc in (0.0, 0.4):
        for f in (1.0, 0.25):
            p = rng.uniform(10, 500, 40)
            points.append((kc, f, p, 0.2 * p + 250 * kc))
    pc = results.pressure_classes(points, [{"kc_ratio": 0.0, "mu_macro": 0.2}])
    fig = plots.plot_loci_by_threshold(points, pc, (1.0, 0.25), gamma_dot_c=0.24)
    axes = fig.get_axes()
    assert len(axes) == 2 and "0.06 1/s" in axes[1].get_title()
    for ax in axes:
        lines = [ln for ln in ax.get_lines() if ln.get_label().startswith("kc/kp")]
        assert [ln.get_label() for ln in lines] == ["kc/kp = 0 (40 bins)", "kc/kp = 0.4 (40 bins)"]
        # The class-mean line of kc/kp = 0.4 lies 100 Pa above that of kc = 0 (same p classes).
        y0, y4 = lines[0].get_ydata(), lines[1].get_ydata()
        assert len(y0) == results.PRESSURE_CLASSES
        x0, x4 = lines[0].get_xdata(), lines[1].get_xdata()
        assert np.allclose(np.asarray(y4) - 0.2 * np.asarray(x4), 100.0)
        assert np.allclose(np.asarray(y0) - 0.2 * np.asarray(x0), 0.0, atol=1e-9)


def test_pressure_class_width_fixes_the_classes(sweep, tmp_path, capsys):
    """--pressure-class-width keeps a published table's classes when a later run reaches higher p."""
    root, _, sw, _ = sweep
    sw2 = results.publish(str(root), str(tmp_path / "w"), figures=False, say=lambda *a: None, pressure_class_width=50.0)
    e = sw2["pressure"]["edges"]
    assert e[0] == 0 and all(b - a == pytest.approx(50.0) for a, b in zip(e[:-1], e[1:]))
    assert len(e) > results.PRESSURE_CLASSES + 1  # narrower than the default classes
    # every point in some class: the classes reach the largest p
    assert sum(r["n"] for r in sw2["pressure"]["rows"]) == sum(r["n"] for r in sw["pressure"]["rows"])
    for bad in ("0", "-10", "nan", "0.001", "inf"):
        assert (
            results.main(
                [str(root), "--out", str(tmp_path / "bad"), "--no-figures", "-q", "--pressure-class-width", bad]
            )
            == 2
        )
        assert "--pressure-class-width must be in [1, 1e+06] Pa" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()
