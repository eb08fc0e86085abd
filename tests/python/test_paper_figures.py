"""``python3 -m analysis.paper_figures``: the paper's Fig. 1 and Fig. 2 from run directories.

The runs are synthetic (``analysis.testing.make_synthetic_run``): a known locus |τ| = μ p and a known
erf band, so μ_macro is checked against the μ each run was built with. Bad input must give exit
status 2, one line on stderr naming the option, and leave OUT_DIR as it was (not created).
"""
from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from analysis import paper_figures as pf  # noqa: E402
from analysis import plots  # noqa: E402
from analysis.pipeline import AnalysisOptions, analyse  # noqa: E402
from analysis.rundir import load_run  # noqa: E402
from analysis.testing import make_synthetic_run  # noqa: E402

PY = "/usr/bin/python3"
PREFIX = "python3 -m analysis.paper_figures: error:"
#: (group, kc/kp) -> the μ of the synthetic locus; the reduced group runs at 5x the paper's drive.
MU = {
    ("paper", 0.0): 0.15,
    ("paper", 0.4): 0.22,
    ("paper", 1.0): 0.31,
    ("reduced", 0.0): 0.17,
    ("reduced", 0.4): 0.25,
    ("reduced", 1.0): 0.34,
}
DRIVE = {"paper": 0.01, "reduced": 0.05}
R_C_TOP = {0.0: 0.072, 0.4: 0.065, 1.0: 0.050}
N_MOBILE = 600


def synthetic(base: Path, rel: str, preset: str, kc: float, mu: float, f_rotation: float, **kw) -> str:
    """A synthetic run at base/rel with config.json ``preset`` set; returns rel."""
    d = base / rel
    make_synthetic_run(
        str(d),
        mu=mu,
        kc_ratio=kc,
        f_rotation=f_rotation,
        R_c_top=R_C_TOP.get(kc, 0.07),
        n_particles=N_MOBILE,
        seed=int(10 * kc) + 3,
        **kw,
    )
    cfg = json.loads((d / "config.json").read_text())
    cfg["preset"] = preset
    (d / "config.json").write_text(json.dumps(cfg))
    return rel


def rel_run(group, kc):
    return f"runs/{group}_sweep/kc_{kc:g}"


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """runs/{paper,reduced}_sweep/kc_{0,0.4,1}, a run without particles.npz, a second kc/kp = 0.4 run and
    an empty directory, all relative to the returned folder."""
    b = tmp_path_factory.mktemp("paper_figures")
    for (group, kc), mu in MU.items():
        synthetic(b, rel_run(group, kc), group, kc, mu, DRIVE[group])
    synthetic(b, "runs/no_particles", "paper", 0.0, 0.15, 0.01, with_particles=False)
    synthetic(b, "runs/twin/kc_0.4", "paper", 0.4, 0.2, 0.01)
    (b / "runs" / "empty").mkdir()
    return b


def png_size(path: Path):
    """(width, height) in pixels from the PNG header; fails for a file that is not a PNG."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


def assert_size(path: Path, size_in):
    w, h = png_size(path)
    assert abs(w - size_in[0] * pf.DPI) <= 1 and abs(h - size_in[1] * pf.DPI) <= 1, (w, h, size_in)


def run_main(argv, cwd: Path, monkeypatch, capsys):
    """main(argv) in ``cwd``; (exit status, stdout, stderr), argparse's exits included."""
    monkeypatch.chdir(cwd)
    try:
        code = pf.main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def two_group_argv(out="out"):
    # each group's runs given out of kc/kp order
    return (
        ["--group", "paper"]
        + [rel_run("paper", kc) for kc in (1.0, 0.0, 0.4)]
        + ["--group", "reduced"]
        + [rel_run("reduced", kc) for kc in (0.4, 1.0, 0.0)]
        + ["--out", out]
    )


@pytest.fixture(scope="module")
def two_groups(base):
    """The command line itself (python3 -m) on two groups of three kc/kp each."""
    res = subprocess.run(
        [PY, "-m", "analysis.paper_figures"] + two_group_argv(),
        cwd=base,
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    assert res.stderr == "" and "6 runs in 2 groups, 3 kc/kp rows" in res.stdout
    return base / "out"


# ------------------------------------------------------------------------------------------------
def test_two_groups_write_both_figures_the_table_and_the_json(two_groups):
    names = sorted(p.name for p in two_groups.iterdir())
    assert names == ["fig1.png", "fig2.png", "paper_figures.json", "paper_figures.md"]
    # the grid: 3 kc/kp rows; two columns per group in Fig. 1, one in Fig. 2
    assert_size(two_groups / "fig1.png", pf.fig1_size(3, 2))
    assert_size(two_groups / "fig2.png", pf.fig2_size(3, 2))
    w1, h1 = png_size(two_groups / "fig1.png")
    assert w1 / h1 == pytest.approx(
        2 * (pf.FIG1_TOP_WIDTH + pf.FIG1_FRONT_WIDTH) / (pf.FIG1_HEADER_HEIGHT + 3 * pf.FIG1_ROW_HEIGHT), rel=2e-3
    )
    w2, h2 = png_size(two_groups / "fig2.png")
    assert w2 / h2 == pytest.approx(2 * pf.FIG2_WIDTH / (pf.FIG2_HEADER_HEIGHT + 3 * pf.FIG2_ROW_HEIGHT), rel=2e-3)


def test_json_has_each_runs_numbers_in_kc_order(two_groups):
    data = json.loads((two_groups / "paper_figures.json").read_text())
    assert data["kc_ratios"] == [0.0, 0.4, 1.0]
    assert data["figures"] == {"fig1": "fig1.png", "fig2": "fig2.png"}
    assert [g["label"] for g in data["groups"]] == ["paper", "reduced"]
    for g in data["groups"]:
        label = g["label"]
        assert g["missing_kc_ratios"] == []
        assert [r["kc_ratio"] for r in g["runs"]] == [0.0, 0.4, 1.0]
        assert [r["row"] for r in g["runs"]] == [1, 2, 3]
        for r in g["runs"]:
            kc = r["kc_ratio"]
            assert r["run_dir"] == rel_run(label, kc)
            assert r["preset"] == label and r["f_rotation"] == DRIVE[label]
            assert r["drive_ratio"] == pytest.approx(DRIVE[label] / 0.01)
            assert r["n_mobile"] == N_MOBILE
            assert (r["t_start"], r["t_end"]) == (20.0, 60.0)
            assert r["mu_macro"] == pytest.approx(MU[label, kc], rel=0.02)
            assert 0 < r["mu_macro_err"] < 0.01
            # the surface slab lies just below H, where R_c(z) is close to R_c_top
            assert r["R_c_surface"] == pytest.approx(R_C_TOP[kc], abs=2e-3) and r["R_c_surface_inside"]
            assert r["W_surface"] == pytest.approx(0.010, abs=1e-3)


def test_markdown_table_per_group(two_groups):
    md = (two_groups / "paper_figures.md").read_text()
    assert "](fig1.png)" in md and "](fig2.png)" in md
    assert md.index("## paper") < md.index("## reduced")
    assert (
        "| kc/kp | run directory | preset | f_rotation [1/s] | N mobile | t_avg [s] | μ_macro | R_c [mm] | "
        "W [mm] | panels |" in md
    )
    reduced = md.split("## reduced", 1)[1]
    assert "f_rotation = 0.05 1/s (paper: 0.01 1/s)" in reduced
    rows = [line for line in reduced.splitlines() if line.startswith("| 0") or line.startswith("| 1")]
    assert [line.split(" | ")[1] for line in rows] == [f"`{rel_run('reduced', kc)}`" for kc in (0, 0.4, 1)]
    assert "| 20 – 60 |" in rows[0] and f"| {N_MOBILE} |" in rows[0] and "row 1" in rows[0]
    mu = float(rows[2].split(" | ")[6].split(" ± ")[0])
    assert mu == pytest.approx(MU["reduced", 1.0], rel=0.02)


def non_white(img, x0, x1, y0, y1):
    """Share of pixels that are not white in the box (fractions of the width and height, y from the top)."""
    h, w = img.shape[:2]
    rows, cols = slice(int(y0 * h), int(y1 * h)), slice(int(x0 * w), int(x1 * w))
    box = img[rows, cols, :3]
    return float(np.mean(np.any(box < 0.95, axis=-1)))


def middle_of_row(header, row_height, n_rows, k, margin):
    """(top, bottom) of row k (from 0, below the header) as fractions of the height, ``margin`` of the row
    left off at either end."""
    total = header + n_rows * row_height
    top, bottom = (header + k * row_height) / total, (header + (k + 1) * row_height) / total
    return top + margin * (bottom - top), bottom - margin * (bottom - top)


def test_a_missing_kc_is_a_blank_cell(base, monkeypatch, capsys):
    argv = (
        ["--group", "paper"]
        + [rel_run("paper", kc) for kc in (0.0, 0.4, 1.0)]
        + ["--group", "reduced", rel_run("reduced", 1.0), rel_run("reduced", 0.0), "--out", "out_missing"]
    )
    code, out, err = run_main(argv, base, monkeypatch, capsys)
    assert code == 0 and err == ""
    d = base / "out_missing"
    data = json.loads((d / "paper_figures.json").read_text())
    assert data["kc_ratios"] == [0.0, 0.4, 1.0]
    red = data["groups"][1]
    assert red["missing_kc_ratios"] == [0.4] and [r["row"] for r in red["runs"]] == [1, 3]
    assert "| 0.4 | no run |" in (d / "paper_figures.md").read_text().split("## reduced")[1]
    assert_size(d / "fig1.png", pf.fig1_size(3, 2))
    # Fig. 1: rows below a header; the kc/kp = 0.4 row of the reduced group (right half) is blank
    img = matplotlib.image.imread(d / "fig1.png")
    inner = middle_of_row(pf.FIG1_HEADER_HEIGHT, pf.FIG1_ROW_HEIGHT, 3, 1, 0.15)
    blank, filled = non_white(img, 0.55, 0.95, *inner), non_white(img, 0.05, 0.45, *inner)
    assert blank < 0.01 and filled > 0.2, (blank, filled)
    img = matplotlib.image.imread(d / "fig2.png")
    inner = middle_of_row(pf.FIG2_HEADER_HEIGHT, pf.FIG2_ROW_HEIGHT, 3, 1, 0.2)
    blank, filled = non_white(img, 0.6, 0.9, *inner), non_white(img, 0.1, 0.4, *inner)
    assert blank < 0.01 and filled > 0.02, (blank, filled)


def test_figure_size_follows_the_grid(base, two_groups, monkeypatch, capsys):
    # one group of two kc/kp: half the width of two groups, two rows instead of three
    code, _, err = run_main(
        ["--group", "paper", rel_run("paper", 1.0), rel_run("paper", 0.0), "--out", "out_one"],
        base,
        monkeypatch,
        capsys,
    )
    assert code == 0, err
    for name, size in (("fig1.png", pf.fig1_size), ("fig2.png", pf.fig2_size)):
        assert_size(base / "out_one" / name, size(2, 1))
        (w1, h1), (w2, h2) = png_size(base / "out_one" / name), png_size(two_groups / name)
        assert abs(w2 - 2 * w1) <= 2
        row = (pf.FIG1_ROW_HEIGHT if name == "fig1.png" else pf.FIG2_ROW_HEIGHT) * pf.DPI
        assert abs((h2 - h1) - row) <= 2


def test_fig1_legend_scales_the_limits_with_the_drive(base, monkeypatch):
    monkeypatch.chdir(base)
    groups = pf.load_groups([["paper", rel_run("paper", 0.0)], ["reduced", rel_run("reduced", 0.0)]], "unused")
    fig = pf.figure1(groups, pf.kc_rows(groups))
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == 2  # one per group, in its header cell
    texts = [[t.get_text() for t in leg.get_texts()] for leg in legends]
    titles = [leg.get_title().get_text() for leg in legends]
    assert texts[0] == ["≤ 0.5 mm/s", "≤ 2 mm/s", "≤ 4 mm/s", "> 4 mm/s"] and "paper's drive" in titles[0]
    assert texts[1] == ["≤ 2.5 mm/s", "≤ 10 mm/s", "≤ 20 mm/s", "> 20 mm/s"]
    assert "× 5" in titles[1] and "0.05 1/s" in titles[1]
    # the Fig. 2 panels: the μ = 0.15 line and the origin fit with μ ± its error
    fig = pf.figure2(groups, pf.kc_rows(groups))
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert labels.count("μ = 0.15 (paper)") == 2
    assert sum(lab.startswith("fit τ = μp, μ = ") and " ± " in lab for lab in labels) == 2
    assert not any(lab.startswith("fit τ = c + mp") for lab in labels)


# ------------------------------------------------------------------------------------------------
# bad input: (argv, words the one line must contain)
BAD = {
    "no-group": (["--out", "OUT"], ["--group", "at least one"]),
    "group-without-words": (["--group", "--out", "OUT"], ["--group"]),
    "group-without-runs": (["--group", "paper", "--out", "OUT"], ["--group paper", "1 to 6"]),
    "group-of-seven": (
        ["--group", "paper"] + [rel_run("paper", 0.0)] * 7 + ["--out", "OUT"],
        ["--group paper", "7 run directories", "1 to 6"],
    ),
    "label-twice": (
        ["--group", "paper", rel_run("paper", 0.0), "--group", "paper", rel_run("paper", 1.0), "--out", "OUT"],
        ["--group paper", "twice"],
    ),
    "label-is-a-run": (["--group", rel_run("paper", 0.0), rel_run("paper", 1.0), "--out", "OUT"], ["--group", "label"]),
    "not-a-run-directory": (
        ["--group", "paper", rel_run("paper", 0.0), "runs/empty", "--out", "OUT"],
        ["--group paper", "config.json", "runs/empty"],
    ),
    "no-such-directory": (
        ["--group", "paper", "runs/nowhere", "--out", "OUT"],
        ["--group paper", "run directory not found", "runs/nowhere"],
    ),
    "no-particles": (
        ["--group", "paper", "runs/no_particles", "--out", "OUT"],
        ["--group paper", "particles.npz", "runs/no_particles", "Fig. 1"],
    ),
    "same-kc-twice": (
        ["--group", "paper", rel_run("paper", 0.4), "runs/twin/kc_0.4", "--out", "OUT"],
        ["--group paper", "kc_ratio = 0.4", rel_run("paper", 0.4), "runs/twin/kc_0.4"],
    ),
    "no-out": (["--group", "paper", rel_run("paper", 0.0)], ["--out"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_exit_2_and_no_out_dir(base, case, monkeypatch, capsys):
    argv, words = BAD[case]
    out = f"bad_{case}"
    code, stdout, err = run_main([out if a == "OUT" else a for a in argv], base, monkeypatch, capsys)
    assert code == 2
    assert err.endswith("\n") and err.count("\n") == 1 and err.startswith(PREFIX), err
    for w in words:
        assert w in err, (w, err)
    assert stdout == ""
    assert not (base / out).exists()


def test_out_that_is_a_file_is_refused_and_kept(base, monkeypatch, capsys):
    (base / "out_file").write_text("keep me\n")
    code, _, err = run_main(["--group", "paper", rel_run("paper", 0.0), "--out", "out_file"], base, monkeypatch, capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith(PREFIX)
    assert "--out out_file" in err and "directory" in err
    assert (base / "out_file").read_text() == "keep me\n"


def test_bad_run_leaves_an_existing_out_dir_untouched(base, monkeypatch, capsys):
    out = base / "out_existing"
    out.mkdir()
    (out / "note.txt").write_text("before\n")
    code, _, err = run_main(
        ["--group", "paper", rel_run("paper", 0.0), "runs/no_particles", "--out", "out_existing"],
        base,
        monkeypatch,
        capsys,
    )
    assert code == 2 and "particles.npz" in err
    assert [p.name for p in out.iterdir()] == ["note.txt"] and (out / "note.txt").read_text() == "before\n"


def test_the_command_line_refuses_bad_input_without_a_traceback(base):
    res = subprocess.run(
        [PY, "-m", "analysis.paper_figures", "--group", "paper", "runs/no_particles", "--out", "bad_cli"],
        cwd=base,
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        timeout=600,
    )
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.count("\n") == 1 and res.stderr.startswith(PREFIX) and "particles.npz" in res.stderr
    assert not (base / "bad_cli").exists()


# ------------------------------------------------------------------------------------------------
def test_the_single_run_figures_still_draw_the_same_panels(base):
    # plot_particle_views and plot_yield_locus are built on the draw_* helpers of Fig. 1 and Fig. 2
    run = load_run(base / rel_run("reduced", 0.4))
    top, front = plots.plot_particle_views(run)
    for fig, title in ((top, "top view"), (front, "front view")):
        (ax,) = fig.axes
        assert ax.get_title() == title and len(ax.collections[0].get_offsets()) == N_MOBILE
        leg = ax.get_legend()
        assert leg.get_title().get_text() == "r dφ per second"
        assert [t.get_text() for t in leg.get_texts()][0] == "≤ 2.5 mm/s"
    loc = analyse(run, AnalysisOptions(figures=False)).locus
    fig = plots.plot_yield_locus(loc, 0.15, "a title")
    (ax,) = fig.axes
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert ax.get_title() == "a title" and "μ = 0.15 (paper)" in labels
    assert any(lab.startswith("fit τ = μp") for lab in labels)
    assert any(lab.startswith("fit τ = c + mp") for lab in labels)
    assert all(len(plots.png_bytes(f)) > 1000 for f in (top, front, fig))
