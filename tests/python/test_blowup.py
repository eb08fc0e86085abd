"""The blow-up guard: a non-finite position or velocity, or an overlap beyond
``scene.max_overlap_fraction`` x radius, stops the run with ``yade_ext.BlowUpError`` (a
RuntimeError) naming the particle or contact and the step; the scenario then exits with status 3,
one line on stderr, and keeps its last good checkpoint.

The setters (set_velocity, set_position, set_angular_velocity, add_sphere) refuse non-finite
values, so a non-finite state is injected the way a numerical explosion or a corrupted checkpoint
would leave it: through Scene.set_state, which checks shapes and keys but copies the values as
given (see ``poison``). The gaps of the guard that were marked xfail(strict=True) are fixed and are
regular tests at the end.
"""
import json
import math
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import yade_ext as ye  # noqa: E402
import split_bottom as sb  # noqa: E402
from tiny_cells import SPLIT_BOTTOM_TINY  # noqa: E402
from splitbottom import cell as sb_cell, packing as sb_packing  # noqa: E402  (patched where used)

PY = "/usr/bin/python3"
A = 1e-3  # radius [m]


def material(**kw):
    p = dict(
        density=2000.0,
        loading_stiffness=100.0,
        unloading_stiffness_max=500.0,
        adhesion_stiffness=0.0,
        plasticity_depth=0.05,
        tangential_stiffness=20.0,
        static_friction=0.1,
        dynamic_friction=0.1,
        normal_viscosity=0.0,
        tangential_viscosity=0.0,
    )
    p.update(kw)
    return ye.HystereticAdhesiveMat(**p)


def engines():
    return [
        ye.ForceResetter(),
        ye.VerletCollider(skin=0.2 * A, sort_every=0),
        ye.InteractionLoop(),
        ye.GravityEngine(),
        ye.NewtonIntegrator(),
        ye.KinematicMotion(),
    ]


def scene(gravity=(0.0, 0.0, 0.0), dt=1e-6, wall=False):
    s = ye.Scene()
    m = s.add_material(material())
    if wall:
        s.add_wall(ye.Wall.plane_z(0.0, side=+1, material=m))
    s.gravity = gravity
    s.dt = dt
    s.engines = engines()
    return s, m


def poison(s, key, pid, value):
    """Set row `pid` (particle id; get_state is in id order) of state array `key` to `value`
    through Scene.set_state, the one way in for a non-finite state."""
    st = s.get_state()
    arr = np.array(st[key], dtype=float)
    arr[pid] = value
    st[key] = arr
    s.set_state(st)
    got = np.asarray(s.get_state()[key])[pid]
    assert got.tobytes() == np.asarray(value, dtype=float).tobytes(), (key, got)  # copied as given


def blow_up(s, steps):
    with pytest.raises(ye.BlowUpError) as err:
        s.run(steps)
    msg = str(err.value)
    assert isinstance(err.value, RuntimeError)
    m = re.search(r"blow-up at step (\d+)", msg)
    assert m, msg
    # The step named is the step that failed: the scene stopped there (not advanced past it).
    assert int(m.group(1)) == s.step, (msg, s.step)
    return msg


def test_a_sphere_shot_through_another_names_the_contact_and_the_step():
    """dt = 1e-4 s (17x critical_dt) and 20 m/s: the first step after contact overlaps by ~2 a."""
    s, m = scene(dt=1e-4)
    s.add_sphere((0, 0, 0), A, m)
    s.add_sphere((0, 0, 2.05 * A), A, m, velocity=(0, 0, -20.0))
    msg = blow_up(s, 10)
    assert "contact between particle ids 0 and 1" in msg
    assert "max_overlap_fraction = 0.5" in msg
    assert s.step == 1
    assert "critical_dt" in msg  # says what to do


def test_dt_far_above_the_stable_limit_blows_up_on_a_wall():
    """A sphere resting on the floor under gravity, integrated with dt = 3 t_c: the leapfrog
    diverges and the overlap with the wall passes half the radius."""
    s, m = scene(gravity=(0, 0, -9.81), wall=True)
    s.add_sphere((0, 0, A), A, m)
    s.dt = 3 * s.critical_dt(1.0)
    msg = blow_up(s, 100_000)
    assert "contact of particle id 0 with wall 0" in msg
    assert s.step > 10  # it ran a while, then the guard stopped it


def test_a_kinematic_sphere_crushing_a_free_one_on_the_floor():
    s, m = scene(wall=True)
    free = s.add_sphere((0, 0, A), A, m)
    press = s.add_sphere((0, 0, 3.05 * A), A, m, kind="kinematic")
    s.set_velocity(press, (0, 0, -0.5))
    msg = blow_up(s, 100_000)
    assert (
        f"particle id {free} with wall 0" in msg or f"particle ids {min(free, press)} and {max(free, press)}" in msg
    ), msg
    # Before the guard fired, the free sphere was squeezed by more than half its radius.
    assert s.positions[free][2] < 0.6 * A


@pytest.mark.parametrize(
    "what, value",
    [
        ("velocity", math.nan),
        ("velocity", math.inf),
        ("angular_velocity", math.nan),
        ("angular_velocity", -math.inf),
        ("position", math.nan),
    ],
)
def test_non_finite_state_of_a_free_particle_names_it_and_the_step(what, value):
    s, m = scene()
    s.add_sphere((0, 0, 0), A, m)
    s.add_sphere((0.01, 0, 0), A, m)
    target = s.add_sphere((0, 0.01, 0), A, m)
    s.run(25)
    with pytest.raises(ye.ParameterError, match=rf"{what} = \(0\.0, {value}, 0\.0\) is invalid"):
        getattr(s, "set_" + what)(target, (0.0, value, 0.0))  # the setter refuses it
    assert np.all(np.isfinite(s.get_state()[what]))  # the refused value left nothing behind
    poison(s, what, target, (0.0, value, 0.0))
    msg = blow_up(s, 10)
    assert f"particle id {target} has a non-finite position or velocity" in msg
    assert s.step == 25


def test_the_overlap_threshold_is_the_stated_fraction_of_the_radius():
    """A sphere hitting the floor at 0.5 m/s reaches about 0.15 a of overlap: fine with the default
    0.5, refused with max_overlap_fraction = 0.05."""
    for frac, blows in ((0.5, False), (0.05, True)):
        s, m = scene(wall=True)
        s.add_sphere((0, 0, 1.1 * A), A, m, velocity=(0, 0, -0.5))
        s.max_overlap_fraction = frac
        if blows:
            msg = blow_up(s, 3000)
            assert "particle id 0 with wall 0" in msg and "max_overlap_fraction = 0.05" in msg
        else:
            s.run(3000)
            assert s.velocities[0][2] > 0  # bounced back


def test_after_a_blow_up_the_scene_still_reports_its_state():
    """The exception leaves the scene readable (positions of the failed step) for a post-mortem."""
    s, m = scene(dt=1e-4)
    s.add_sphere((0, 0, 0), A, m)
    s.add_sphere((0, 0, 2.05 * A), A, m, velocity=(0, 0, -20.0))
    with pytest.raises(ye.BlowUpError):
        s.run(10)
    st = s.get_state()
    assert np.all(np.isfinite(st["position"])) and st["step"] == 1


# ------------------------------------------------------------------------------------------------
# The scenario: exit status 3, one line, last good checkpoint kept
# ------------------------------------------------------------------------------------------------
TINY = SPLIT_BOTTOM_TINY

# Runs split_bottom.main in a real process; after the second checkpoint (inside the averaging
# window, so fields.npz exists too) a NaN velocity is injected into one mobile particle (as a
# numerical explosion would leave it) through Scene.set_state (set_velocity refuses NaN), and a
# copy of that checkpoint is kept outside the run directory for comparison.
INJECT = textwrap.dedent(
    """
    import json, math, shutil, sys
    import numpy as np
    sys.path.insert(0, {scen!r})
    import split_bottom as sb
    original = sb.Run.save_checkpoint
    def save_checkpoint(self):
        original(self)
        sb._calls = getattr(sb, "_calls", 0) + 1
        if sb._calls != 2:
            return
        shutil.copy(self.out / "checkpoint" / "state.npz", {copy!r})
        shutil.copy(self.out / "fields.npz", {copy!r} + ".fields")
        ids = self.scene.ids[self.scene.kinds == 0]
        victim = int(ids[len(ids) // 2])
        st = self.scene.get_state()  # id order; set_state copies the values as given
        st["velocity"] = np.array(st["velocity"], dtype=float)
        st["velocity"][victim] = (math.nan, 0.0, 0.0)
        self.scene.set_state(st)
        json.dump(dict(victim=victim, step=int(self.scene.step)), open({copy!r} + ".json", "w"))
    sb.Run.save_checkpoint = save_checkpoint
    sys.exit(sb.main(sys.argv[1:]))
"""
)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run"
    assert sb.main(TINY + ["--out", str(out)]) == 0
    return out


def test_scenario_blow_up_exits_3_with_one_line_and_keeps_the_last_checkpoint(tmp_path, reference, capsys):
    out, copy = tmp_path / "run", tmp_path / "first_checkpoint.npz"
    # The same settled packing as the reference run (reused when its parameters match).
    out.mkdir()
    (out / "packing.npz").write_bytes((reference / "packing.npz").read_bytes())
    script = INJECT.format(scen=str(ROOT / "scenarios"), copy=str(copy))
    res = subprocess.run(
        [PY, "-c", script] + TINY + ["--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert Path(str(copy) + ".json").is_file(), (res.returncode, res.stdout, res.stderr)
    info = json.loads(Path(str(copy) + ".json").read_text())
    assert res.returncode == 3, res.stderr
    assert "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    line = lines[0]
    assert line.startswith("split_bottom.py: run stopped: blow-up at step"), line
    # It names the victim: alone (the integrator's check) or in a contact whose force it made
    # non-finite (the InteractionLoop's check, which runs first).
    v = info["victim"]
    assert f"blow-up at step {info['step']}" in line, (line, info)
    assert re.search(rf"particle (id {v}\b|ids (\d+ and {v}|{v} and \d+)\b)", line), (line, info)
    # The last good checkpoint is intact: the very bytes written before the blow-up, loadable,
    # at the step of the checkpoint; fields.npz is that checkpoint's too.
    ck = out / "checkpoint" / "state.npz"
    assert ck.read_bytes() == copy.read_bytes()
    st = np.load(ck)
    assert int(st["checkpoint_version"]) == sb.CHECKPOINT_VERSION and int(st["step"]) == info["step"]
    assert np.all(np.isfinite(st["velocity"])) and np.all(np.isfinite(st["position"]))
    assert (out / "fields.npz").read_bytes() == Path(str(copy) + ".fields").read_bytes()
    # The run did not pretend to finish, and no temporary file is left behind.
    assert not (out / "particles.npz").exists() and not (out / "run_stats.json").exists()
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp") or p.name.startswith(".")]
    # --resume continues from the kept checkpoint and ends exactly like the uninterrupted run.
    capsys.readouterr()
    assert sb.main(["--resume", str(out), "--quiet", "--threads", "1"]) == 0
    a, b = np.load(reference / "particles.npz"), np.load(out / "particles.npz")
    for key in ("position", "velocity", "angular_velocity"):
        assert a[key].tobytes() == b[key].tobytes(), key


def test_scenario_blow_up_during_settling_exits_3_and_writes_no_run_files(tmp_path, monkeypatch, capsys):
    """The guard fires while settling (max_overlap_fraction forced tiny): status 3, one line, and
    neither a packing nor a config.json is left that a later run could mistake for good."""
    real_build = sb.build_scene

    def build_scene(ye_, cfg, kc, damping_factor=1.0):
        s = real_build(ye_, cfg, kc, damping_factor)
        s.max_overlap_fraction = 1e-6
        return s

    monkeypatch.setattr(sb_cell, "build_scene", build_scene)
    out = tmp_path / "run"
    rc = sb.main(TINY + ["--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 3, err
    assert len(err.strip().splitlines()) == 1 and "blow-up at step" in err and "particle id" in err
    assert not (out / "packing.npz").exists() and not (out / "config.json").exists()


def test_a_run_error_that_is_not_a_blow_up_exits_1(tmp_path, monkeypatch, capsys):
    """Only BlowUpError means 'run stopped' (status 3); another RuntimeError is an error, status 1."""

    def fail(*a, **k):
        raise RuntimeError("Unable to cast Python instance to C++ type")

    monkeypatch.setattr(sb_packing, "packing_for", fail)
    rc = sb.main(TINY + ["--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert err.strip().splitlines() == ["split_bottom.py: error: Unable to cast Python instance to C++ type"]


# ------------------------------------------------------------------------------------------------
# Gaps of the guard that are now fixed (they were xfail strict)
# ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("what", ["velocity", "position", "angular_velocity"])
def test_non_finite_kinematic_particle_far_from_others(what):
    s, m = scene()
    s.add_sphere((0, 0, 0), A, m)
    k = s.add_sphere((0.05, 0, 0), A, m, kind="kinematic")
    s.run(3)
    poison(s, what, k, (math.nan, 0.0, 0.0))
    msg = blow_up(s, 100)
    assert f"kinematic particle id {k} has a non-finite prescribed position or velocity" in msg
    assert s.step == 3


def test_non_finite_kinematic_particle_in_contact_is_named():
    s, m = scene()
    s.add_sphere((0, 0, 0), A, m)
    k = s.add_sphere((0, 0, 2.1 * A), A, m, kind="kinematic")
    poison(s, "velocity", k, (0.0, 0.0, math.nan))
    msg = blow_up(s, 100)
    assert f"particle id {k}" in msg


@pytest.mark.parametrize("wall", [False, True])
@pytest.mark.parametrize("how", ["huge-finite-velocity", "nan-velocity"])
def test_a_non_finite_contact_force_names_the_contact(wall, how):
    """A contact whose force is not finite stops the run in the InteractionLoop, naming the
    contact, before the integrator would name a particle: with a finite but huge velocity (the
    viscous force overflows to inf while every position and velocity is finite) or a NaN velocity
    (injected through set_state)."""
    s = ye.Scene()
    m = s.add_material(material(normal_viscosity=10.0))
    if wall:
        s.add_wall(ye.Wall.plane_z(0.0, side=+1, material=m))
    s.dt = 1e-6
    s.engines = engines()
    s.add_sphere((0, 0, 0.95 * A), A, m)
    if not wall:
        s.add_sphere((0, 0, -0.95 * A), A, m)
    s.run(5)
    if how == "nan-velocity":
        poison(s, "velocity", 0, (0.0, 0.0, math.nan))
    else:
        s.set_velocity(0, (0.0, 0.0, -1e308))
    msg = blow_up(s, 10)
    assert s.step == 5
    assert ("contact of particle id 0 with wall 0" if wall else "contact between particle ids 0 and 1") in msg
    assert "non-finite force" in msg


def test_nan_max_overlap_fraction_is_refused_and_the_guard_stays_on():
    s, m = scene(dt=1e-4)
    s.add_sphere((0, 0, 0), A, m)
    s.add_sphere((0, 0, 2.05 * A), A, m, velocity=(0, 0, -20.0))
    for bad in (math.nan, math.inf, 0.0, -0.5, 2.5):
        with pytest.raises(ye.ParameterError, match=r"max_overlap_fraction = .* is invalid: must be in \(0, 2\]"):
            s.max_overlap_fraction = bad
    assert s.max_overlap_fraction == 0.5
    msg = blow_up(s, 10)
    assert "max_overlap_fraction = 0.5" in msg
