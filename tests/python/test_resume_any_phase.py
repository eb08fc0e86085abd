"""A run killed (SIGKILL) in any phase is finished by ``./run.sh --resume DIR``, with the same bits
as a run that was never stopped; ``./run.sh`` passes the scenario's and the analysis's exit status.

Every run goes through ./run.sh, the README's entry point. The kills are made deterministic by
kill points (scenarios/kill_point.py): the run kills itself with SIGKILL at the named place, as
``kill -9`` would at that moment; the analysis is killed from outside (it keeps no state).
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scenarios"))
import kill_point  # noqa: E402

RUN_SH = str(ROOT / "run.sh")
# A tiny cell (the smoke preset, 250 mobile particles), three checkpoints in 0.24 s of shear.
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
    "--quiet",
]
# Timing fields: the only ones that may differ between a stopped and an uninterrupted run.
TIMING = {"wall_time_s", "cpu_time_s", "cpu_time_from_step"}


def run_sh(args, kill_at=None, timeout=600):
    env = {k: v for k, v in os.environ.items() if k != kill_point.ENV}
    if kill_at:
        env[kill_point.ENV] = kill_at
    return subprocess.run([RUN_SH] + list(args), cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def npz(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files if k not in TIMING}


RUN_FILES = ("packing.npz", "fields.npz", "particles.npz", "checkpoint/state.npz")
SWEEP_RUN_FILES = RUN_FILES[1:]  # a sweep's packing.npz is in the sweep directory


def assert_same_arrays(a: Path, b: Path, names):
    for name in names:
        x, y = npz(a / name), npz(b / name)
        assert sorted(x) == sorted(y), name
        for k in x:
            assert x[k].dtype == y[k].dtype and x[k].tobytes() == y[k].tobytes(), f"{name}: {k} differs"


def assert_same_bits(a: Path, b: Path, names=RUN_FILES):
    assert_same_arrays(a, b, names)
    assert (a / "yield_locus.csv").read_bytes() == (b / "yield_locus.csv").read_bytes()
    # The energy record: one row per checkpoint, none lost or doubled by the stop.
    assert (a / "energy.csv").read_bytes() == (b / "energy.csv").read_bytes()
    sa, sb_ = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    for k in set(sa) | set(sb_):
        if k not in ("run_dir", "run_name", "wall_time_s", "particle_steps_per_s"):
            assert sa.get(k) == sb_.get(k), f"summary.json: {k}"
    for d in (a, b):
        assert not [p for p in d.rglob("*.tmp")], "a temporary file of an atomic write was left"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run"
    res = run_sh(TINY + ["--out", str(out)])
    assert res.returncode == 0, res.stderr
    return out


# (kill point, what the directory holds when it fires)
PHASES = [
    ("insertion", "config.json only: particles inserted, nothing settled"),
    ("settling", "config.json only: killed between two settling chunks"),
    ("wall_cut", "settled, rough walls being cut, no packing.npz yet"),
    ("write:packing.npz", "packing.npz being written (its temporary file complete)"),
    ("shear:1", "packing, shear started, no checkpoint yet"),
    ("shear:2", "one checkpoint, killed in the shear between two"),
    ("write:state.npz:2", "the second checkpoint being written"),
    ("fields_write:2", "the second checkpoint written, its averaged fields being written"),
    ("finish", "last checkpoint and particles.npz written, run_stats.json not"),
]


@pytest.mark.parametrize("point,state", PHASES, ids=[p for p, _ in PHASES])
def test_a_run_killed_in_any_phase_is_finished_by_run_sh_resume_with_the_same_bits(point, state, reference, tmp_path):
    out = tmp_path / "run"
    killed = run_sh(TINY + ["--out", str(out)], kill_at=point)
    assert killed.returncode == 128 + signal.SIGKILL, (point, killed.returncode, killed.stderr[-2000:])
    assert (out / "config.json").is_file(), "config.json is written before the first step"
    assert not (out / "run_stats.json").exists() and not (out / "report.md").exists()
    res = run_sh(["--resume", str(out)])
    assert res.returncode == 0, res.stderr[-3000:]
    assert (out / "report.md").is_file() and (out / "run_stats.json").is_file()
    assert_same_bits(out, reference)


def test_an_analysis_killed_midway_is_redone_by_resume(reference, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(reference, out)
    for name in ("report.md", "summary.json", "yield_locus.csv"):
        (out / name).unlink()
    proc = subprocess.Popen(
        ["/usr/bin/python3", "-m", "analysis", str(out)], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    time.sleep(1.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    (out / "summary.json").write_text('{"truncated": ')  # as if killed while writing it
    res = run_sh(["--resume", str(out)])
    assert res.returncode == 0, res.stderr[-3000:]
    assert "finished" in (out / "log.txt").read_text().splitlines()[-1]
    assert_same_bits(out, reference)


def test_a_sweep_killed_in_its_second_run_is_finished_by_run_sh_resume(reference, tmp_path):
    sweep = tmp_path / "sweep"
    # Three shear chunks per run: pass 5 of the kill point is in the second run, after its first checkpoint.
    killed = run_sh(TINY + ["--kc-ratios", "0,0.2", "--out", str(sweep)], kill_at="shear:5")
    assert killed.returncode == 128 + signal.SIGKILL, killed.stderr[-2000:]
    assert (sweep / "kc_0" / "run_stats.json").is_file() and not (sweep / "kc_0.2" / "run_stats.json").exists()
    res = run_sh(["--resume", str(sweep)])
    assert res.returncode == 0, res.stderr[-3000:]
    assert (sweep / "comparison").is_dir() and (sweep / "kc_0.2" / "report.md").is_file()
    # The sweep's kc = 0 run is the reference run (same packing, same parameters).
    assert_same_arrays(sweep, reference, ["packing.npz"])
    assert_same_bits(sweep / "kc_0", reference, SWEEP_RUN_FILES)
    alone = tmp_path / "alone"
    assert run_sh(TINY + ["--kc-ratio", "0.2", "--out", str(alone)]).returncode == 0
    assert_same_bits(sweep / "kc_0.2", alone, SWEEP_RUN_FILES)


def test_a_sweep_killed_while_settling_restarts_from_its_sweep_json(reference, tmp_path):
    sweep = tmp_path / "sweep"
    killed = run_sh(TINY + ["--kc-ratios", "0", "--out", str(sweep)], kill_at="settling")
    assert killed.returncode == 128 + signal.SIGKILL
    assert (sweep / "sweep.json").is_file() and not (sweep / "packing.npz").exists()
    res = run_sh(["--resume", str(sweep)])
    assert res.returncode == 0, res.stderr[-3000:]
    assert_same_arrays(sweep, reference, ["packing.npz"])
    assert_same_bits(sweep / "kc_0", reference, SWEEP_RUN_FILES)


def test_run_sh_resume_of_a_finished_run_only_analyses_it_again(reference, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(reference, out)
    before = (out / "checkpoint" / "state.npz").read_bytes()
    res = run_sh(["--resume", str(out), "--threads", "1"])
    assert res.returncode == 0, res.stderr
    assert (out / "checkpoint" / "state.npz").read_bytes() == before
    assert "report:" in res.stdout


@pytest.mark.parametrize(
    "args,status,words",
    [
        (["--resume", "{tmp}/nothing"], 2, ["config.json"]),
        (["--resume", "{ref}", "--kp", "100"], 2, ["--resume", "--threads"]),
        (["--preset", "nonsense", "--out", "{tmp}/x"], 2, ["preset", "smoke"]),
        (["--preset", "smoke", "--kp", "-1", "--out", "{tmp}/x"], 2, ["kp", "> 0"]),
    ],
)
def test_run_sh_returns_the_scenarios_status_and_analyses_nothing(args, status, words, reference, tmp_path):
    args = [a.format(tmp=tmp_path, ref=reference) for a in args]
    res = run_sh(args)
    assert res.returncode == status, (res.returncode, res.stderr)
    assert all(w in res.stderr for w in words), res.stderr
    assert "report:" not in res.stdout and not (tmp_path / "x").exists()


def test_run_sh_returns_the_analysis_status(reference, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(reference, out)
    (out / "fields.npz").write_bytes(b"not an npz")  # the analysis refuses it (bad input: status 2)
    res = run_sh(["--resume", str(out)])
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert "fields.npz" in res.stderr and "report:" not in res.stdout
