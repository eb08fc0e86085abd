"""The split-bottom cell in real YADE: a tiny run writes a run directory that the analysis
reads unchanged, the stress sign convention of the YADE -> averager conversion, and the mapping in
config.json.

Skipped only when ``yade`` is not on PATH. The tiny run is a full ring (YADE has no periodic
wedge) of a small cell, R_i = 5 mm, R_s = 15 mm, R_o = 25 mm, with 1000 mobile particles, 0.15 s
of settling and 0.1 s of shear at dt = 2e-5 s on one YADE thread: about 40 s here (a pipeline
check, not physics: the window is too short for a yield locus, mu_macro may be undefined).
"""
import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scenarios" / "yade" / "split_bottom_yade.py")
YADE = shutil.which("yade")
# YADE is a dependency (scripts/bootstrap.sh installs it): without it these tests fail, not skip.
assert shutil.which(
    "yade"
), "the `yade` command (Debian package yade, installed by scripts/bootstrap.sh) is not on PATH"

N_TINY, DT_TINY, T_END_TINY = 1000, 2e-5, 0.1
# The host's smoke preset: a full ring of 1000 particles (R = 5/15/25 mm), 0.1 s of shear.
TINY = ["--preset", "smoke", "--threads", "1", "--quiet"]


def run_yade(args, timeout=300):
    return subprocess.run(
        [YADE, "-j", "1", "-x", "-n", SCRIPT] + args, cwd=ROOT, capture_output=True, text=True, timeout=timeout
    )


@pytest.fixture(scope="module")
def yade_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("yade_tiny") / "run"
    res = run_yade(TINY + ["--out", str(out)])
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return out


def test_analysis_reads_the_yade_run_directory(yade_run):
    res = subprocess.run(
        [PY, "-m", "analysis", str(yade_run), "--no-figures"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads((yade_run / "summary.json").read_text())
    assert "mu_macro" in summary
    assert summary.get("host") in ("yade", None)


def test_run_directory_files_and_host(yade_run):
    for name in ("config.json", "fields.npz", "fields.vts", "particles.npz", "run_stats.json", "packing.npz"):
        assert (yade_run / name).is_file(), name
    cfg = json.loads((yade_run / "config.json").read_text())
    assert cfg["host"] == "yade"
    stats = json.loads((yade_run / "run_stats.json").read_text())
    assert stats["host"] == "yade"
    assert stats["n_particles"] == N_TINY
    assert stats["steps"] == round(T_END_TINY / DT_TINY)
    assert stats["n_snapshots"] == 7  # t = 0.04, 0.05, ..., 0.1
    assert stats["particle_steps_per_s"] > 0 and stats["wall_time_s"] > 0
    # the rotating smooth outer cylinder (facets) stays on r = R_o
    assert stats["outer_facet_radius_error"] < 1e-12


def test_config_records_the_parameter_mapping(yade_run):
    cfg = json.loads((yade_run / "config.json").read_text())
    mp = cfg["yade_mapping"]
    p = cfg["parameters"]
    assert mp["k1"] == p["k1"] and mp["kp"] == p["kp"] and mp["ks"] == p["kt"] and mp["PhiF"] == p["phi_f"]
    assert mp["kc"] == pytest.approx(p["kc_ratio"] * p["kp"])
    assert mp["G0"] == p["gamma_n"]
    assert mp["frictionAngle"] == pytest.approx(math.atan(p["friction"]))
    assert mp["settling"]["G0"] == pytest.approx(10 * p["gamma_n"])
    assert cfg["material"]["coulomb_reference"] == "absolute"
    assert cfg["geometry"]["periodic"] is False
    assert cfg["geometry"]["phi_boundary"] == "ring"
    assert cfg["geometry"]["wedge_deg"] == 360.0


def test_ring_mode_scales_n_to_the_full_ring():
    """--preset smoke_ring (split_bottom.py's smoke: 20 deg, N = 500) becomes the full ring with
    500 x 18 = 9000 particles; --preset smoke is the small ring of the tests: checked without
    running (the argument parsing and resolution only)."""
    import sys

    sys.path.insert(0, str(ROOT / "scenarios"))
    import importlib.util

    spec = importlib.util.spec_from_file_location("split_bottom_yade", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    cfg = mod.resolve(mod.build_parser().parse_args(["--preset", "smoke_ring"]))
    assert cfg["wedge"] == 360.0 and cfg["n_particles"] == 9000 and cfg["preset"] == "smoke_ring"
    assert cfg["requested_wedge"] == 20.0 and cfg["requested_n_particles"] == 500
    cfg = mod.resolve(mod.build_parser().parse_args(["--preset", "smoke_ring", "--phi-boundary", "walls"]))
    assert cfg["wedge"] == 20.0 and cfg["n_particles"] == 500
    cfg = mod.resolve(mod.build_parser().parse_args(["--preset", "smoke"]))
    assert (cfg["wedge"], cfg["n_particles"], cfg["dt"], cfg["t_end"]) == (360.0, N_TINY, DT_TINY, T_END_TINY)
    cfg = mod.resolve(mod.build_parser().parse_args(["--preset", "smoke", "--n-particles", "800"]))
    assert cfg["n_particles"] == 800  # flags override the preset
    with pytest.raises(mod.ConfigError, match="preset"):
        mod.resolve(mod.build_parser().parse_args(["--preset", "nonsense"]))


def test_particles_mobile_count_and_prescribed_rotation(yade_run):
    z = np.load(yade_run / "particles.npz")
    pk = np.load(yade_run / "packing.npz")
    kind = z["kind"]
    assert int(np.sum(kind == 0)) == N_TINY
    assert np.sum(kind == 1) > 10 and np.sum(kind == 2) > 10
    # rotating wall spheres keep r and z and turn by Omega t (modulo the ring period)
    start = {int(i): q for q, i in enumerate(pk["id"])}
    rot = [q for q in np.flatnonzero(kind == 2) if int(z["id"][q]) in start]
    a = pk["position"][[start[int(z["id"][q])] for q in rot]]
    b = z["position"][rot]
    assert np.allclose(np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1]), atol=1e-12)
    assert np.allclose(a[:, 2], b[:, 2], atol=1e-15)
    cfg = json.loads((yade_run / "config.json").read_text())
    dphi = np.arctan2(b[:, 1], b[:, 0]) - np.arctan2(a[:, 1], a[:, 0])
    turn = cfg["omega_drive"] * T_END_TINY
    period = math.radians(cfg["geometry"]["ring_period_deg"])
    err = np.minimum(np.abs(dphi - turn), np.abs(dphi - turn + period))
    assert err.max() < 1e-9
    # r dphi/dt of the mobile spheres is unwrapped across phi = pi: a jump of 2 pi would give
    # >= 2 pi R_i / 0.06 s = 0.5 m/s; the unsettled tiny bed moves at up to ~2 Omega R_o
    mob = kind == 0
    r_o = cfg["geometry"]["r_outer"]
    assert np.all(np.abs(z["displacement_per_second"][mob]) < 5 * cfg["omega_drive"] * r_o)
    # the static walls did not move
    st = np.flatnonzero(kind == 1)
    a = pk["position"][[start[int(z["id"][q])] for q in st]]
    assert np.array_equal(a, z["position"][st])


def test_stress_sign_two_sphere_compression_gives_positive_pressure():
    res = run_yade(["--sign-check"], timeout=120)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    text = res.stdout[res.stdout.index("{") :]
    out = json.loads(text[: text.rindex("}") + 1])
    assert out["ok"]
    for case in ("mobile_pair", "wall_particle_second", "wall_particle_first"):
        assert out[case]["p_at_contact"] > 0
        assert out[case]["normal_force"] == pytest.approx(out[case]["expected"], rel=1e-9)
