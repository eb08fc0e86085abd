"""The split-bottom scenario and its reliability promises: the settled packing,
the prescribed wall motion, the drag of the rotating bottom, bitwise resume after SIGKILL, and
clear errors for bad input.

All runs use a tiny cell (a few hundred particles, fractions of a second) so the file stays fast;
the smoke preset itself runs in test_pipeline.py.
"""
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import split_bottom as sb  # noqa: E402

PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scenarios" / "split_bottom.py")
# A tiny cell: 20° wedge of a small ring, fast drive (Ω r ~ 3 cm/s), 0.24 s of shear.
TINY = [
    "--preset",
    "smoke",
    "--n-particles",
    "250",
    "--t-end",
    "0.24",
    "--t-avg-start",
    "0.08",
    "--checkpoint-interval",
    "0.08",
    "--settle-max-time",
    "0.3",
    "--sensitivity",
    "1",
    "--quiet",
]


def run_cli(args, timeout=600):
    return subprocess.run([PY, SCRIPT] + args, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny") / "run"
    res = run_cli(TINY + ["--out", str(out)])
    assert res.returncode == 0, res.stderr
    return out


def test_config_json_records_the_resolved_configuration(tiny_run):
    cfg = json.loads((tiny_run / "config.json").read_text())
    assert cfg["host"] == "yade_ext"
    assert cfg["parameters"]["n_particles"] == 250
    assert cfg["parameters"]["t_end"] == 0.24
    assert cfg["geometry"]["wedge_deg"] == 20.0
    assert cfg["material"]["unloading_stiffness_max"] == 500.0
    assert cfg["omega_drive"] == pytest.approx(2 * math.pi * 0.1)


def test_settled_packing_has_n_and_the_expected_free_surface(tiny_run):
    p = np.load(tiny_run / "packing.npz")
    kind, x, a = p["kind"], p["position"], p["radius"]
    assert int(np.sum(kind == 0)) == 250
    assert np.sum(kind == 1) > 10 and np.sum(kind == 2) > 10
    cfg = sb.resolve("smoke", dict(n_particles=250))
    theta = math.radians(cfg["wedge"])
    r = np.hypot(x[:, 0], x[:, 1])
    mob = kind == 0
    # Packing fraction measured in the bulk (a slab away from walls and surface).
    t = float(p["wall_layer_thickness"])
    ri, ro = cfg["r_inner"] + t + 2e-3, cfg["r_outer"] - t - 2e-3
    z0, z1 = 5e-3, 8e-3
    sel = mob & (x[:, 2] > z0) & (x[:, 2] < z1) & (r > ri) & (r < ro)
    nu = np.sum(4 / 3 * np.pi * a[sel] ** 3) / (0.5 * theta * (ro**2 - ri**2) * (z1 - z0))
    assert 0.55 < nu < 0.75  # random packing of radii in [0.5, 1.5] <a>: ~0.64-0.70 (few particles: noisy)
    # Expected surface: the mobile volume spread at that packing fraction over the area inside the
    # cylinder layers, on top of the (mean height of the) rough bottom layer.
    bottom = (kind != 0) & (x[:, 2] < a + 1.2 * cfg["mean_radius"])
    base = np.mean(x[bottom, 2] + a[bottom])
    area = 0.5 * theta * ((cfg["r_outer"] - t) ** 2 - (cfg["r_inner"] + t) ** 2)
    h_expected = base + np.sum(4 / 3 * np.pi * a[mob] ** 3) / (nu * area)
    # Measured surface, volume-consistent: where the solid fraction of the mobile particles (exact
    # sphere–slab volumes in 0.25 mm slabs over the same area) falls to half its bulk value.
    inside = mob & (r > cfg["r_inner"] + t) & (r < cfg["r_outer"] - t)
    edges = np.arange(0.0, 3 * h_expected, 0.25e-3)
    zc, rad = x[inside, 2], a[inside]

    def prim(zz):  # ∫ π (a² − (z − zc)²) dz from zc − a to zz, clipped to the sphere
        u = np.clip(zz - zc, -rad, rad)
        return np.pi * (rad**2 * (u + rad) - (u**3 + rad**3) / 3)

    vol = np.array([np.sum(prim(z1_) - prim(z0_)) for z0_, z1_ in zip(edges[:-1], edges[1:])])
    nu_z = vol / (area * 0.25e-3)
    mid = 0.5 * (edges[:-1] + edges[1:])
    top = np.flatnonzero((mid > base) & (nu_z > 0.5 * nu))
    h_half = mid[top.max()]
    assert h_half == pytest.approx(h_expected, rel=0.10)
    # The recorded fill height (mean top of the highest particle per column, docs/RUN_DIRECTORY.md)
    # lies above the volume-equivalent surface by less than a largest diameter.
    a_max = (1 + cfg["polydispersity"]) * cfg["mean_radius"]
    assert h_half - 0.5 * a_max < float(p["fill_height"]) < h_half + 2 * a_max


def test_wall_particles_follow_their_prescribed_rotation_exactly(tiny_run):
    pk = np.load(tiny_run / "packing.npz")
    part = np.load(tiny_run / "particles.npz")
    stats = json.loads((tiny_run / "run_stats.json").read_text())
    cfg = json.loads((tiny_run / "config.json").read_text())
    omega, t = cfg["omega_drive"], stats["t_end"]
    theta = math.radians(cfg["geometry"]["wedge_deg"])
    kind = part["kind"]
    x0, x1 = pk["position"], part["position"]
    static = kind == 1
    np.testing.assert_array_equal(x1[static], x0[static])
    rot = kind == 2
    r0, r1 = np.hypot(x0[rot, 0], x0[rot, 1]), np.hypot(x1[rot, 0], x1[rot, 1])
    np.testing.assert_allclose(r1, r0, rtol=1e-13)
    np.testing.assert_array_equal(x1[rot, 2], x0[rot, 2])
    phi_expected = np.mod(np.arctan2(x0[rot, 1], x0[rot, 0]) + omega * t, theta)
    phi = np.mod(np.arctan2(x1[rot, 1], x1[rot, 0]), theta)
    d = np.abs(phi - phi_expected)
    np.testing.assert_allclose(np.minimum(d, theta - d), 0, atol=1e-10)
    # Their velocity is Ω e_z × r.
    v = part["velocity"][rot]
    np.testing.assert_allclose(v[:, 0], -omega * x1[rot, 1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(v[:, 1], omega * x1[rot, 0], rtol=1e-12, atol=1e-15)


def test_rotating_bottom_drags_the_lowest_layer(tiny_run):
    """After the transient, the lowest mobile layer above r > R_s moves at Ω r within 20 %."""
    part = np.load(tiny_run / "particles.npz")
    cfg = json.loads((tiny_run / "config.json").read_text())
    g = cfg["geometry"]
    omega = cfg["omega_drive"]
    x, kind, a = part["position"], part["kind"], cfg["mean_radius"]
    r = np.hypot(x[:, 0], x[:, 1])
    z_layer = cfg["geometry"]["bottom_layer_height"]
    sel = (kind == 0) & (r > g["r_split"] + 4 * a) & (r < g["r_outer"] - 4 * a) & (x[:, 2] < z_layer + 2 * a)
    assert sel.sum() >= 5
    # displacement_per_second = r dφ/dt averaged over the window [t_avg_start, t_end].
    v_phi = part["displacement_per_second"][sel]
    assert np.mean(v_phi) == pytest.approx(np.mean(omega * r[sel]), rel=0.20)
    # And the inner bottom holds its particles back.
    inner = (kind == 0) & (r < g["r_split"] - 6 * a) & (r > g["r_inner"] + 4 * a) & (x[:, 2] < z_layer + 2 * a)
    if inner.sum() >= 3:
        assert abs(np.mean(part["displacement_per_second"][inner])) < 0.3 * omega * g["r_split"]


def test_fields_and_stats_are_written(tiny_run):
    f = np.load(tiny_run / "fields.npz")
    for key in ("r", "z", "volume_fraction", "density", "v_phi", "omega", "strain_rate", "p", "tau", "sigma"):
        assert key in f.files, key
    assert f["sigma"].shape == (len(f["r"]), len(f["z"]), 3, 3)
    assert int(f["n_snapshots"]) > 3
    stats = json.loads((tiny_run / "run_stats.json").read_text())
    assert stats["n_particles"] == 250 and stats["steps"] == round(0.24 / 5e-6)
    assert stats["particle_steps_per_s"] > 0
    assert (tiny_run / "fields.vts").is_file()


def test_sigkill_then_resume_is_bitwise_identical(tiny_run, tmp_path):
    """A run killed with SIGKILL resumes from its last checkpoint and ends with the same bits as the
    uninterrupted run; no output file is left corrupted or half-written."""
    out = tmp_path / "killed"
    out.mkdir()
    # Same packing as the uninterrupted run (packing.npz is reused when its parameters match).
    (out / "packing.npz").write_bytes((tiny_run / "packing.npz").read_bytes())
    proc = subprocess.Popen(
        [PY, SCRIPT] + TINY + ["--out", str(out), "--threads", "2"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    ck = out / "checkpoint" / "state.npz"
    deadline = time.time() + 300
    while not ck.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert ck.exists(), "no checkpoint was written"
    time.sleep(0.3)
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "particles.npz").exists() or proc.returncode == 0
    # Every file present is complete: no temporary leftovers are mistaken for outputs, npz load.
    for f in out.rglob("*.npz"):
        np.load(f)
    res = run_cli(["--resume", str(out), "--quiet", "--threads", "1"])
    assert res.returncode == 0, res.stderr
    a, b = np.load(tiny_run / "particles.npz"), np.load(out / "particles.npz")
    for key in ("position", "velocity", "angular_velocity"):
        assert a[key].tobytes() == b[key].tobytes(), key
    fa, fb = np.load(tiny_run / "fields.npz"), np.load(out / "fields.npz")
    assert fa["sigma"].tobytes() == fb["sigma"].tobytes()
    assert fa["v_phi"].tobytes() == fb["v_phi"].tobytes()
    for name in ("w0.5", "w2", "first_half", "second_half"):  # the sensitivity averagers resume too
        sa = np.load(tiny_run / "sensitivity" / name / "fields.npz")
        sb = np.load(out / "sensitivity" / name / "fields.npz")
        assert sa["sigma"].tobytes() == sb["sigma"].tobytes(), name
    # CPU time is carried by the checkpoint: counted from the start of the shear run, as wall time.
    stats = json.loads((out / "run_stats.json").read_text())
    assert stats["cpu_time_from_step"] == 0 and stats["cpu_time_s"] > 0


def test_cpu_time_does_not_count_a_pause(tmp_path):
    """A run stopped with SIGSTOP for 2 s counts the pause in wall_time_s (as before) but not in
    cpu_time_s (the process's CPU seconds, all threads)."""
    out = tmp_path / "paused"
    proc = subprocess.Popen(
        [PY, SCRIPT] + TINY + ["--out", str(out), "--threads", "1"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    # The log line of the first checkpoint is the last thing written before the next chunk of steps:
    # from then on the process is inside the timed loop.
    log = out / "log.txt"
    deadline = time.time() + 300
    while (
        time.time() < deadline and proc.poll() is None and not (log.is_file() and "checkpoint t =" in log.read_text())
    ):
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before its first checkpoint could be paused"
    proc.send_signal(signal.SIGSTOP)
    time.sleep(2.0)
    proc.send_signal(signal.SIGCONT)
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    stats = json.loads((out / "run_stats.json").read_text())
    assert stats["cpu_time_from_step"] == 0
    assert 0 < stats["cpu_time_s"] < stats["wall_time_s"] - 1.5  # one thread: CPU ≈ wall without the pause


def test_ctrl_c_stops_the_run_promptly_and_it_resumes_bitwise(tiny_run, tmp_path):
    """SIGINT in the middle of a checkpoint interval stops the run there (exit status 130, a hint
    to --resume), keeps the last complete checkpoint, and --resume ends with the same bits."""
    out = tmp_path / "interrupted"
    out.mkdir()
    (out / "packing.npz").write_bytes((tiny_run / "packing.npz").read_bytes())
    # SIGINT right after the first checkpoint: before the fix it waited for the end of the next
    # checkpoint interval (a checkpoint there, or the whole run).
    proc = subprocess.Popen(
        [PY, SCRIPT] + TINY + ["--out", str(out), "--threads", "1"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    ck = out / "checkpoint" / "state.npz"
    deadline = time.time() + 300
    while not ck.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    assert ck.exists(), "no checkpoint was written"
    step_ck = int(np.load(ck)["step"])
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)  # a hang guard, not a timing test
    assert proc.returncode == 130, err
    assert "--resume" in err
    assert int(np.load(ck)["step"]) == step_ck  # the interrupted interval wrote nothing
    assert not (out / "particles.npz").exists()
    res = run_cli(["--resume", str(out), "--quiet", "--threads", "2"])
    assert res.returncode == 0, res.stderr
    a, b = np.load(tiny_run / "particles.npz"), np.load(out / "particles.npz")
    for key in ("position", "velocity", "angular_velocity"):
        assert a[key].tobytes() == b[key].tobytes(), key


def test_sensitivity_averagers_partition_the_window_and_change_only_the_width(tiny_run):
    """The two half-window averagers see every snapshot of the main window exactly once (so the
    snapshot-weighted mean of their volume fractions is the main one); w/2 and 2w coarse-grain the
    same particles (same total solid volume) with another width."""
    main = np.load(tiny_run / "fields.npz")
    s = {n: np.load(tiny_run / "sensitivity" / n / "fields.npz") for n in ("w0.5", "w2", "first_half", "second_half")}
    n1, n2, n = (int(s["first_half"]["n_snapshots"]), int(s["second_half"]["n_snapshots"]), int(main["n_snapshots"]))
    assert n1 > 0 and n2 > 0 and n1 + n2 == n
    mix = (n1 * s["first_half"]["volume_fraction"] + n2 * s["second_half"]["volume_fraction"]) / n
    np.testing.assert_allclose(mix, main["volume_fraction"], rtol=1e-10, atol=1e-14)
    assert float(s["first_half"]["t_last"]) < float(s["second_half"]["t_first"])
    w = float(main["width"])
    assert float(s["w0.5"]["width"]) == pytest.approx(0.5 * w) and float(s["w2"]["width"]) == pytest.approx(2 * w)
    # Solid volume seen by each: sum of nu over the grid (same cells) — equal within edge losses.
    tot = main["volume_fraction"].sum()
    assert s["w0.5"]["volume_fraction"].sum() == pytest.approx(tot, rel=0.15)
    assert not np.allclose(s["w2"]["volume_fraction"], main["volume_fraction"])
    for n_ in s:
        cfg = json.loads((tiny_run / "sensitivity" / n_ / "config.json").read_text())
        assert cfg["sensitivity_variant"] == n_ and cfg["averaging"]["width"] == pytest.approx(float(s[n_]["width"]))


@pytest.mark.parametrize(
    "args, words",
    [
        (["--preset", "nonsense"], ["preset", "smoke"]),
        (["--kc-ratio", "-1"], ["kc_ratio", ">= 0"]),
        (["--phi-f", "1.5"], ["phi_f", "(0, 1]"]),
        (["--k1", "600"], ["k1", "kp"]),
        (["--r-split", "0.2"], ["r_inner < r_split < r_outer"]),
        (["--wedge", "0"], ["wedge", "(0, 360]"]),
        (["--wedge", "400"], ["wedge", "(0, 360]"]),
        (["--n-particles", "0"], ["n_particles"]),
        (["--n-particles", "12.5"], ["n_particles", "integer"]),
        (["--dt", "1e-3"], ["dt", "stability limit"]),
        (["--t-avg-start", "5", "--t-end", "1"], ["t_avg_start", "t_end"]),
        (["--kc-ratios", "0,abc"], ["kc-ratios"]),
        (["--kc-ratios", "0.1,0.10"], ["kc-ratios", "differ"]),
        (["--density", "nan"], ["density"]),
        (["--cg-kernel", "box"], ["cg_kernel", "gauss"]),
    ],
)
def test_bad_input_is_refused_with_a_clear_message_and_writes_nothing(tmp_path, args, words):
    out = tmp_path / "bad"
    res = run_cli(args + ["--out", str(out)])
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    for w in words:
        assert w in res.stderr, (w, res.stderr)
    assert not out.exists()


def test_resume_of_a_directory_without_checkpoint_is_refused(tmp_path):
    res = run_cli(["--resume", str(tmp_path)])
    assert res.returncode == 2 and "config.json" in res.stderr and "Traceback" not in res.stderr


def test_mismatched_checkpoint_version_is_refused(tiny_run, tmp_path):
    out = tmp_path / "old"
    out.mkdir()
    (out / "config.json").write_bytes((tiny_run / "config.json").read_bytes())
    (out / "checkpoint").mkdir()
    st = dict(np.load(tiny_run / "checkpoint" / "state.npz"))
    st["checkpoint_version"] = np.array(999)
    np.savez(out / "checkpoint" / "state.npz", **st)
    res = run_cli(["--resume", str(out)])
    assert res.returncode == 2 and "version 999" in res.stderr and "Traceback" not in res.stderr


def test_help_lists_every_parameter_with_its_range():
    # Regression: a '%' in a parameter's description made argparse's help formatting raise.
    res = run_cli(["--help"], timeout=60)
    assert res.returncode == 0, res.stderr
    for name, unit, typ, rng, doc in sb.PARAMETERS:
        assert "--" + name.replace("_", "-") in res.stdout
    assert "costs < 1 %" in " ".join(res.stdout.split())
    res = subprocess.run(["./run.sh", "--help"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "--kc-ratio" in res.stdout, res.stderr


def test_an_interrupted_sweep_is_continued_with_one_resume(tiny_run, tmp_path):
    """--resume SWEEP_DIR (sweep.json) keeps the finished runs, resumes the one with a checkpoint
    (ending with the bits of an uninterrupted run) and starts those not begun, in sweep order;
    starting the same sweep again is refused instead of overwriting its runs."""
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "packing.npz").write_bytes((tiny_run / "packing.npz").read_bytes())
    proc = subprocess.Popen(
        [PY, SCRIPT] + TINY + ["--kc-ratios", "0.5,0,0.25", "--out", str(out), "--threads", "1"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    ck = out / "kc_0" / "checkpoint" / "state.npz"
    deadline = time.time() + 300
    while not ck.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    assert ck.exists(), "the second run wrote no checkpoint"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    sweep = json.loads((out / "sweep.json").read_text())
    assert sweep["kc_ratios"] == [0.5, 0.0, 0.25]
    finished = (out / "kc_0.5" / "run_stats.json").read_bytes()
    assert not (out / "kc_0.25").exists()

    res = run_cli(TINY + ["--kc-ratios", "0", "--out", str(out)])
    assert res.returncode == 2 and "--resume" in res.stderr, res.stderr
    res = run_cli(["--resume", str(out), "--quiet", "--threads", "2"])
    assert res.returncode == 0, res.stderr
    assert (out / "kc_0.5" / "run_stats.json").read_bytes() == finished  # kept, not rerun
    a, b = np.load(tiny_run / "particles.npz"), np.load(out / "kc_0" / "particles.npz")
    for key in ("position", "velocity", "angular_velocity"):
        assert a[key].tobytes() == b[key].tobytes(), key
    assert json.loads((out / "kc_0.25" / "config.json").read_text())["kc_ratio"] == 0.25
    assert (out / "kc_0.25" / "run_stats.json").is_file()
    log = (out / "log.txt").read_text()
    assert "kc/kp = 0.5 is finished" in log and "resuming kc/kp = 0" in log

    # More ratios for the same sweep extend sweep.json; other parameters are refused.
    res = run_cli(TINY + ["--kc-ratios", "1", "--out", str(out), "--t-end", "0.16"])
    assert res.returncode == 2 and "other parameters" in res.stderr and "t_end" in res.stderr, res.stderr
    assert json.loads((out / "sweep.json").read_text())["kc_ratios"] == [0.5, 0.0, 0.25]


def test_checkpoint_speed_bench_measures_a_run_state_without_touching_the_run(tiny_run):
    """bench/checkpoint_speed.py: loads a run's checkpoint as --resume would, writes nothing into the
    run directory, and gives the same positions on 1 and 2 threads (the engine is deterministic)."""
    bench = ROOT / "bench" / "checkpoint_speed.py"
    before = {p: p.stat().st_mtime_ns for p in tiny_run.rglob("*")}
    out = {}
    for threads in (1, 2):
        res = subprocess.run(
            [PY, str(bench), str(tiny_run), "--threads", str(threads), "--steps", "20", "--reps", "2"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert res.returncode == 0, res.stderr
        out[threads] = json.loads(res.stdout.strip().splitlines()[-1])
        assert out[threads]["best_steps_per_s"] >= out[threads]["median_steps_per_s"] > 0
        assert out[threads]["particles"] > 250  # the mobile particles and the rough walls
    assert out[1]["positions_sha256"] == out[2]["positions_sha256"]
    assert {p: p.stat().st_mtime_ns for p in tiny_run.rglob("*")} == before


def test_checkpoint_speed_bench_refuses_bad_input(tmp_path):
    bench = ROOT / "bench" / "checkpoint_speed.py"
    res = subprocess.run([PY, str(bench), str(tmp_path)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "no config.json and checkpoint/state.npz" in res.stderr
    res = subprocess.run(
        [PY, str(bench), str(tmp_path), "--steps", "0"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert res.returncode != 0 and "--steps = 0 is invalid: must be >= 1" in res.stderr
