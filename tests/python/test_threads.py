"""threads = 0 (the default): the engine's thread governor changes the team size at run time
(yade_ext/core/thread_governor.hpp); the trajectory keeps every bit of a one-thread run, and the
governor's decisions reach the run's log."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import split_bottom as sb  # noqa: E402
import yade_ext as ye  # noqa: E402


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    cfg = sb.resolve("smoke", dict(n_particles=250, settle_max_time=0.3))
    out = tmp_path_factory.mktemp("threads")
    return cfg, sb.packing_for(ye, cfg, out, lambda m: None), out


def shear(cfg, packing, out, threads, steps, switch_every_probe=False):
    run = sb.Run(ye, dict(cfg, threads=threads), 0.1, out, lambda m: None, quiet=True)
    run.setup(dict(packing))
    scene = run.scene
    scene.parallel_min = 0  # every loop really runs on the team, even in this small scene
    if switch_every_probe:  # switch the team size as often as the governor can
        scene.thread_switch_margin = 0.0
        scene.thread_epoch_seconds = 0.0
        scene.thread_epoch_min_steps = 3
    for _ in range(10):
        scene.run(steps // 10)
    return scene


def test_the_default_is_the_governor():
    cfg = sb.resolve("quick", {})
    assert cfg["threads"] == 0 and ye.Scene().threads == 0


def test_switching_the_team_size_every_few_steps_changes_no_bit(packing, tmp_path):
    cfg, st, _ = packing
    one = shear(cfg, st, tmp_path / "a", 1, 3000)
    gov = shear(cfg, st, tmp_path / "b", 0, 3000, switch_every_probe=True)
    log = gov.pop_thread_log()
    switches = [x for x in log if "->" in x]
    assert len(switches) >= 100, log[:5]  # both team sizes were used, many times
    assert gov.pop_thread_log() == []  # popped
    a, b = one.get_state(), gov.get_state()
    for k in ("position", "velocity", "angular_velocity", "history_tangential_spring", "history_max_overlap"):
        assert np.asarray(a[k]).tobytes() == np.asarray(b[k]).tobytes(), k
    assert one.contact_count() == gov.contact_count()


def test_fixed_threads_never_switch(packing, tmp_path):
    cfg, st, _ = packing
    sc = shear(cfg, st, tmp_path / "c", 2, 2000, switch_every_probe=True)
    assert sc.pop_thread_log() == [] and sc.thread_team == 2


def test_the_governors_first_choice_is_in_the_run_log(tmp_path):
    out = tmp_path / "run"
    assert (
        sb.main(
            [
                "--preset",
                "smoke",
                "--n-particles",
                "250",
                "--t-end",
                "0.16",
                "--t-avg-start",
                "0.08",
                "--checkpoint-interval",
                "0.08",
                "--settle-max-time",
                "0.3",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    lines = [x for x in (out / "log.txt").read_text().splitlines() if "threads:" in x]
    assert lines and ("keeps" in lines[0] or "->" in lines[0]), lines
    assert "steps/s" in lines[0]


@pytest.mark.parametrize(
    "name,value",
    [
        ("thread_epoch_seconds", -1.0),
        ("thread_epoch_seconds", float("nan")),
        ("thread_epoch_min_steps", 0),
        ("thread_switch_margin", -0.5),
        ("threads", -1),
    ],
)
def test_governor_settings_refuse_bad_values_naming_them(name, value):
    s = ye.Scene()
    with pytest.raises(ValueError, match=name):
        setattr(s, name, value)
