"""The split-bottom cell on LIGGGHTS (scenarios/liggghts/split_bottom_liggghts.py).

A tiny cell (R = 5/15/25 mm, a 90 deg wedge of 250 mobile particles settled by our engine, run by
LIGGGHTS as the full ring of 1000; 0.1 s of shear at dt = 2e-5 s, 13 dumps) on one rank and, from
the same packing, on two: the run directory is complete and the analysis reads it; the rotating
wall particles have turned by Omega t; the wall contacts carry the weight of the bed; one and two
ranks agree; an adhesive run maps kc. Bad input exits 2 naming the parameter and writes nothing. About 40 s here.
LIGGGHTS and Open MPI are dependencies (scripts/bootstrap.sh installs them): no skips.
"""
import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from tiny_cells import LIGGGHTS_RING  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scenarios" / "liggghts" / "split_bottom_liggghts.py")
assert shutil.which("liggghts"), "the `liggghts` command (Debian package liggghts) is not on PATH"
assert shutil.which("mpirun"), "the `mpirun` command (Debian package openmpi-bin) is not on PATH"

TINY = ["--preset", "smoke"] + LIGGGHTS_RING


def run(args, **kw):
    return subprocess.run([PY, SCRIPT] + args, cwd=ROOT, capture_output=True, text=True, timeout=300, **kw)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("liggghts_split")
    one, two = base / "np1", base / "np2"
    res = run(TINY + ["--out", str(one)])
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    res = run(TINY + ["--np", "2", "--packing", str(one / "packing.npz"), "--out", str(two)])
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return one, two


def stats(d):
    return json.loads((d / "run_stats.json").read_text())


def test_run_directory_is_complete_and_the_analysis_reads_it(runs):
    one, _ = runs
    for name in (
        "config.json",
        "packing.npz",
        "fields.npz",
        "fields.vts",
        "particles.npz",
        "run_stats.json",
        "log.txt",
        "liggghts/in.split_bottom",
        "liggghts/cell.data",
        "liggghts/liggghts.log",
    ):
        assert (one / name).is_file(), name
    assert not list((one / "liggghts" / "dump").iterdir())  # every dump fed and deleted
    cfg = json.loads((one / "config.json").read_text())
    assert cfg["host"] == "liggghts" and cfg["geometry"]["wedge_deg"] == 360.0
    assert cfg["geometry"]["ring_copies"] == 4 and cfg["geometry"]["requested_wedge_deg"] == 90.0
    props = cfg["liggghts_mapping"]["properties"]
    assert props["UnloadingStiffness"] == pytest.approx(5.0) and props["coeffFrictionStiffness"] == pytest.approx(0.2)
    assert props["FrictionViscosity"] == pytest.approx(0.25)
    st = stats(one)
    assert st["host"] == "liggghts" and st["n_particles"] == 1000 and st["n_snapshots"] == 13
    assert st["liggghts_version"] == "LIGGGHTS-PUBLIC 3.8.0"
    assert st["steps"] == 5000 and st["floor_force_share"] is None
    with np.load(one / "fields.npz") as f:
        assert int(f["n_snapshots"]) == 13 and float(f["wedge_angle"]) == pytest.approx(2 * math.pi)
        assert np.nanmax(f["p"]) > 0  # compression positive
    with np.load(one / "particles.npz") as p:
        assert len(p["id"]) == st["n_particles"] + st["n_wall_particles"]
        mob = p["kind"] == 0
        z_f = cfg["geometry"]["floor_height"]
        assert st["floor_contacts"] == int(np.sum(p["position"][mob, 2] - p["radius"][mob] < z_f))
        assert set(np.unique(p["kind"])) == {0, 1, 2}
    log = (one / "log.txt").read_text()
    assert "full ring" in log and "ETA" in log
    res = subprocess.run(
        [PY, "-m", "analysis", str(one), "--no-figures"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr
    assert "mu_macro" in json.loads((one / "summary.json").read_text())


def test_rotating_wall_particles_turn_by_omega_t(runs):
    one, _ = runs
    cfg = json.loads((one / "config.json").read_text())
    assert stats(one)["rotating_wall_turn_error_m"] < 1e-12  # fix move rotate: Omega = 2 pi f about +z
    with np.load(one / "particles.npz") as p:
        rot = p["kind"] == 2
        r = np.hypot(p["position"][rot, 0], p["position"][rot, 1])
        v_phi = (p["position"][rot, 0] * p["velocity"][rot, 1] - p["position"][rot, 1] * p["velocity"][rot, 0]) / r
        assert np.allclose(v_phi, r * 2 * math.pi * cfg["f_rotation"], rtol=1e-9)


def test_wall_contacts_carry_the_weight_of_the_bed(runs):
    """Sum over the contacts with wall particles and smooth walls of f_z on the mobile particles,
    over their weight M g, averaged over the 13 dumps: 1 for a bed at rest (its momentum changes
    little); measured 1.038 (the single dumps 0.95-1.11). Fails for a wrong force sign or
    contact direction (-1), or lost contacts."""
    one, _ = runs
    st = stats(one)
    assert st["wall_force_over_weight"]["mean"] == pytest.approx(1.0, abs=0.06)
    assert st["largest_unexplained_force_N"] < st["median_contact_force_N"]


def test_one_and_two_ranks_agree(runs):
    one, two = runs
    s1, s2 = stats(one), stats(two)
    assert s2["processor_grid"] == "1 by 2 by 1 MPI processor grid" and s2["n_ranks"] == 2
    # LIGGGHTS's own memory count per rank: each of two ranks holds about half of the particles
    assert s1["memory_per_rank_MB"] > 0 and 0.3 < s2["memory_per_rank_MB"] / s1["memory_per_rank_MB"] < 1.0
    assert s1["n_particles"] == s2["n_particles"] and s1["n_wall_particles"] == s2["n_wall_particles"]
    w1, w2 = s1["wall_force_over_weight"]["per_snapshot"], s2["wall_force_over_weight"]["per_snapshot"]
    # the sums in another order: the two runs part slowly (measured: 3e-4 at the first dump, step 2000)
    assert w1[0] == pytest.approx(w2[0], rel=1e-2)
    assert s1["wall_force_over_weight"]["mean"] == pytest.approx(s2["wall_force_over_weight"]["mean"], rel=0.01)
    assert s1["fill_height"] == pytest.approx(s2["fill_height"], rel=0.01)


def test_an_adhesive_run_from_the_same_packing(runs, tmp_path):
    """kc/kp = 0.4: kc -> coefficientAdhesionStiffness = kc/k1 = 2 (scenarios/liggghts/README.md);
    the run finishes and the walls still carry the weight (measured 1.0001)."""
    one, _ = runs
    out = tmp_path / "kc04"
    res = run(TINY + ["--kc-ratio", "0.4", "--packing", str(one / "packing.npz"), "--out", str(out)])
    assert res.returncode == 0, res.stderr[-3000:]
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["kc_ratio"] == 0.4 and cfg["material"]["adhesion_stiffness"] == pytest.approx(200.0)
    assert cfg["liggghts_mapping"]["properties"]["coefficientAdhesionStiffness"] == pytest.approx(2.0)
    assert (
        "coefficientAdhesionStiffness peratomtypepair 4 2.0 2.0" in (out / "liggghts" / "in.split_bottom").read_text()
    )
    assert stats(out)["wall_force_over_weight"]["mean"] == pytest.approx(1.0, abs=0.06)


@pytest.mark.parametrize(
    "flags, name",
    [
        (["--kc-ratio", "-1"], "kc_ratio"),
        (["--np", "0"], "np"),
        (["--wedge", "70"], "wedge"),
        (["--k1", "500"], "k1"),
        (["--hostfile", "no_such_file"], "hostfile"),
    ],
)
def test_bad_input_exits_2_naming_the_parameter_and_writes_nothing(tmp_path, flags, name):
    out = tmp_path / "run"
    res = run(TINY + flags + ["--out", str(out)])
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("split_bottom_liggghts.py: error: " + name), lines
    assert not out.exists()


def test_a_run_of_another_host_is_not_replaced(tmp_path):
    out = tmp_path / "ours"
    out.mkdir()
    (out / "config.json").write_text(json.dumps({"host": "yade_ext"}))
    res = run(TINY + ["--out", str(out)])
    assert res.returncode == 2 and "out (--out)" in res.stderr and "'yade_ext'" in res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["config.json"]


def test_missing_liggghts_names_the_debian_package(tmp_path):
    out = tmp_path / "run"
    res = run(TINY + ["--out", str(out)], env=dict(os.environ, PATH=str(tmp_path)))
    assert res.returncode == 2
    assert "install the Debian package liggghts" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not out.exists()
