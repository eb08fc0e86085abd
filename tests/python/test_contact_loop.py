"""scenarios/contact_loop.py, the engine-driven contact probe: CSV format, the
analytic loading slope and reload line, the PNG, and one-line input errors with exit status 2."""
import math
import os
import subprocess

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(REPO, "scenarios", "contact_loop.py")
PY = "/usr/bin/python3"

A, K1, KP, KC, PHI = 1e-3, 100.0, 500.0, 200.0, 0.05
FLOW = KP / (KP - K1) * PHI * A  # δ* = 6.25e-5 m (a12 = a)


def run(args, cwd):
    return subprocess.run([PY, SCRIPT] + args, cwd=cwd, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    """Load to 0.03 a, unload onto the adhesive branch down to 0.005 a, reload to 0.02 a."""
    tmp = tmp_path_factory.mktemp("loop")
    r = run(
        [
            "--kp",
            str(KP),
            "--k1",
            str(K1),
            "--kc",
            str(KC),
            "--phi-f",
            str(PHI),
            "--gamma-n",
            "0",
            "--radius",
            str(A),
            "--path",
            "0,0.03,0.005,0.02",
            "--speed",
            "0.01",
            "--dt",
            "1e-6",
            "--out",
            "out/loop.csv",
        ],
        tmp,
    )
    assert r.returncode == 0, r.stderr
    return tmp / "out"


def test_csv_columns_and_one_row_per_step(loop):
    with open(loop / "loop.csv") as fh:
        assert fh.readline().strip() == "t,overlap,fn,ft"
    data = np.loadtxt(loop / "loop.csv", delimiter=",", skiprows=1)
    # 0 → 0.03 a → 0.005 a → 0.02 a at 1e-8 m per step: 3000 + 2500 + 1500 steps + the last point
    assert data.shape == (7001, 4)
    np.testing.assert_allclose(data[:, 0], 1e-6 * np.arange(7001), rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(data[[0, 3000, 5500, 7000], 1], [0, 3e-5, 5e-6, 2e-5], atol=1e-18)
    assert np.all(data[:, 3] == 0)  # purely normal path: no tangential force


def test_loading_slope_is_k1(loop):
    t, d, fn, _ = np.loadtxt(loop / "loop.csv", delimiter=",", skiprows=1).T
    load = slice(1, 3001)
    slope = np.polyfit(d[load], fn[load], 1)
    assert slope[0] == pytest.approx(K1, rel=1e-9)
    assert abs(slope[1]) < 1e-12


def test_unloading_and_reload_follow_the_analytic_lines(loop):
    _, d, fn, _ = np.loadtxt(loop / "loop.csv", delimiter=",", skiprows=1).T
    delta_a = 3e-5
    k2 = K1 + (KP - K1) * delta_a / FLOW  # 292 N/m
    delta0 = (1 - K1 / k2) * delta_a
    delta_min = k2 * delta0 / (k2 + KC)
    unload = slice(3000, 5501)
    on_line = d[unload] > delta_min * 1.001
    np.testing.assert_allclose(fn[unload][on_line], k2 * (d[unload][on_line] - delta0), rtol=1e-9)
    np.testing.assert_allclose(
        fn[unload][~on_line & (d[unload] < delta_min * 0.999)],
        -KC * d[unload][~on_line & (d[unload] < delta_min * 0.999)],
        rtol=1e-12,
    )
    # Reload from δb = 0.005 a: the line through (δb, −kc δb) whose k2(δm) solves
    # K δm² − K δb δm − (k1 + kc) δb = 0 with K = (kp − k1)/δ*.
    delta_b, K = 5e-6, (KP - K1) / FLOW
    delta_m = 0.5 * (delta_b + math.sqrt(delta_b**2 + 4 * (K1 + KC) * delta_b / K))
    reload = slice(5501, 7001)
    line = -KC * delta_b + (K1 + K * delta_m) * (d[reload] - delta_b)
    virgin = d[reload] > delta_m  # beyond δm the contact is on k1 δ again
    assert virgin.any() and (~virgin).any()
    err = np.abs(fn[reload][~virgin] - line[~virgin]).max()
    assert err < 2e-3 * KC * delta_b  # O(Δδ) from the explicit δmax update (docs/PHYSICS.md §2.2)
    np.testing.assert_allclose(fn[reload][virgin], K1 * d[reload][virgin], rtol=1e-3)


def test_png_beside_the_csv(loop):
    with open(loop / "loop.png", "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args,option,rule",
    [
        (["--phi-f", "1.5"], "--phi-f", "must be in (0, 1]"),
        (["--phi-f", "0"], "--phi-f", "must be in (0, 1]"),
        (["--k1", "600"], "--k1", "must be <= unloading_stiffness_max"),
        (["--kc", "-1"], "--kc", "must be >= 0"),
        (["--path", "0.1"], "--path", "at least 2 comma-separated overlaps"),
        (["--path", "0,0.9"], "--path", "each in [-1, 0.5]"),
        (["--dt", "0"], "--dt", "must be > 0"),
        (["--dt", "-1e-6"], "--dt", "must be > 0"),
        (["--speed", "0"], "--speed", "must be > 0"),
        (["--radius", "-1"], "--radius", "must be > 0"),
        (["--dt", "abc"], "--dt", "invalid float value"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_file(tmp_path, args, option, rule):
    r = run(args + ["--out", "bad/loop.csv"], tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert option in lines[0] and rule in lines[0], lines[0]
    assert "Traceback" not in r.stderr and r.stdout == ""
    assert not (tmp_path / "bad").exists()
