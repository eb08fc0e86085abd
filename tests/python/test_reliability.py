"""Reliability promises not covered by test_split_bottom.py, test_fuzz_cli.py and
test_blowup.py:

* the Python API refuses bad arguments of Scene, Wall, the engines, ToroidalAverager,
  VTKRecorder and Scene.set_state with a ParameterError (a ValueError) naming the parameter, and
  nothing is half-done;
* files are written atomically (temporary file in the same folder + rename): a failure at any
  point keeps the previous file and leaves no temporary file; a full disk during a checkpoint
  exits with status 1 in one line, keeps the last complete checkpoint, and --resume from it ends
  bitwise like an uninterrupted run;
* a checkpoint holds the full contact history; config.json is written only once the run is
  validated and set up, and is itself a valid --config file.

Gaps found (xfail strict: they XPASS and fail once fixed) are at the end, with the tests of the gaps
already fixed.
"""
import errno
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import yade_ext as ye  # noqa: E402
import split_bottom as sb  # noqa: E402
from tiny_cells import SPLIT_BOTTOM_TINY  # noqa: E402
from splitbottom import files as sb_files, packing as sb_packing  # noqa: E402  (patched where used)

A = 1e-3
TINY = SPLIT_BOTTOM_TINY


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
    return [ye.ForceResetter(), ye.VerletCollider(), ye.InteractionLoop(), ye.NewtonIntegrator()]


def scene(n=2):
    s = ye.Scene()
    s.add_material(material())
    for k in range(n):
        s.add_sphere((0.0, 0.0, 2.5 * A * k), A)
    s.dt = 1e-6
    s.engines = engines()
    return s


def bare():
    return ye.Scene()


def with_state(**changes):
    s = scene()
    st = s.get_state()
    st.update(changes)
    s.set_state(st)
    s.run(1)


def set_engines(s, es):
    s.engines = es
    s.run(1)


AVG = dict(r_min=0.01, r_max=0.02, nr=5, z_min=0.0, z_max=0.01, nz=5, width=1e-3)

API_CASES = [
    # Scene.add_sphere / add_spheres
    (
        "add_sphere radius 0",
        lambda: scene().add_sphere((0, 0, 0), 0.0),
        r"add_sphere\.radius = 0 is invalid: must be > 0",
    ),
    ("add_sphere radius nan", lambda: scene().add_sphere((0, 0, 0), math.nan), r"radius = nan is invalid"),
    ("add_sphere radius -1", lambda: scene().add_sphere((0, 0, 0), -1.0), r"radius = -1 is invalid"),
    (
        "add_sphere material",
        lambda: scene().add_sphere((0, 0, 0), A, material=3),
        r"material = 3 is invalid: must be a material index in \[0, 0\]",
    ),
    ("add_sphere material -1", lambda: scene().add_sphere((0, 0, 0), A, material=-1), r"material = -1 is invalid"),
    ("add_sphere without material", lambda: bare().add_sphere((0, 0, 0), A), r"material = 0 is invalid"),
    (
        "add_sphere position inf",
        lambda: scene().add_sphere((0, math.inf, 0), A),
        r"position = \(0, inf, 0\) is invalid: must be 3 finite numbers",
    ),
    (
        "add_sphere position 2 components",
        lambda: scene().add_sphere((0, 0), A),
        r"position = \(0, 0\) is invalid: must be 3 finite numbers",
    ),
    (
        "add_sphere position text",
        lambda: scene().add_sphere("abc", A),
        r"position = 'abc' is invalid: must be 3 finite numbers",
    ),
    (
        "add_sphere kind",
        lambda: scene().add_sphere((0, 0, 0), A, kind="wall"),
        r"kind = 'wall' is invalid: must be 'free', 'fixed' or 'kinematic'",
    ),
    (
        "add_sphere spin of a free sphere",
        lambda: scene().add_sphere((0, 0, 0), A, angular_velocity=1.0),
        r"angular_velocity = 1 is invalid: must be 0 unless kind is 'kinematic'",
    ),
    (
        "add_sphere spin nan",
        lambda: scene().add_sphere((0, 0, 0), A, kind="kinematic", angular_velocity=math.nan),
        r"angular_velocity = nan is invalid: must be finite",
    ),
    (
        "add_sphere velocity 2 components",
        lambda: scene().add_sphere((0, 0, 0), A, velocity=(1, 2)),
        r"velocity = \(1, 2\) is invalid: must be 3 finite numbers",
    ),
    (
        "add_sphere velocity nan",
        lambda: scene().add_sphere((0, 0, 0), A, velocity=(0, math.nan, 0)),
        r"velocity = \(0, nan, 0\) is invalid: must be 3 finite numbers",
    ),
    (
        "add_spheres positions shape",
        lambda: scene().add_spheres(np.zeros((3, 2)), np.ones(3)),
        r"positions must have shape \(N, 3\)",
    ),
    (
        "add_spheres radii length",
        lambda: scene().add_spheres(np.zeros((3, 3)), np.ones(2)),
        r"radii must have shape \(N,\) matching positions",
    ),
    (
        "add_spheres radius 0",
        lambda: scene().add_spheres(np.zeros((3, 3)), np.array([A, 0.0, A])),
        r"radii\[1\] = .* is invalid: must be > 0",
    ),
    (
        "add_spheres kind",
        lambda: scene().add_spheres(np.zeros((1, 3)), np.array([A]), kind="x"),
        r"kind = 'x' is invalid",
    ),
    # Per-particle setters, materials
    ("set_velocity id", lambda: scene().set_velocity(7, (0, 0, 0)), r"set_velocity: id out of range"),
    ("set_velocity id -1", lambda: scene().set_velocity(-1, (0, 0, 0)), r"set_velocity: id out of range"),
    ("set_position id", lambda: scene().set_position(2, (0, 0, 0)), r"set_position: id out of range"),
    (
        "set_angular_velocity id",
        lambda: scene().set_angular_velocity(5, (0, 0, 0)),
        r"set_angular_velocity: id out of range",
    ),
    (
        "set_velocity 2 components",
        lambda: scene().set_velocity(0, (0, 0)),
        r"velocity = \(0, 0\) is invalid: must be 3 finite numbers",
    ),
    (
        "set_velocity nan",
        lambda: scene().set_velocity(0, (math.nan, 0, 0)),
        r"velocity = \(nan, 0, 0\) is invalid: must be 3 finite numbers",
    ),
    ("set_velocity inf", lambda: scene().set_velocity(1, (0, 0, -math.inf)), r"velocity = \(0, 0, -inf\) is invalid"),
    (
        "set_velocity text",
        lambda: scene().set_velocity(0, "abc"),
        r"velocity = 'abc' is invalid: must be 3 finite numbers",
    ),
    (
        "set_velocity None",
        lambda: scene().set_velocity(0, None),
        r"velocity = None is invalid: must be 3 finite numbers",
    ),
    (
        "set_position inf",
        lambda: scene().set_position(0, (0, math.inf, 0)),
        r"position = \(0, inf, 0\) is invalid: must be 3 finite numbers",
    ),
    (
        "set_position 4 components",
        lambda: scene().set_position(0, (0, 0, 0, 0)),
        r"position = \(0, 0, 0, 0\) is invalid",
    ),
    (
        "set_angular_velocity nan",
        lambda: scene().set_angular_velocity(0, (0, 0, math.nan)),
        r"angular_velocity = \(0, 0, nan\) is invalid: must be 3 finite numbers",
    ),
    ("set_material index", lambda: scene().set_material(4, material()), r"set_material\.index = 4 is invalid"),
    ("material density", lambda: scene().add_material(material(density=-1.0)), r"density = -1 is invalid: must be > 0"),
    # Scene properties and run
    ("dt 0", lambda: setattr(scene(), "dt", 0.0), r"Scene\.dt = .* is invalid: must be > 0"),
    ("dt -1", lambda: setattr(scene(), "dt", -1.0), r"Scene\.dt = -1.* is invalid"),
    ("dt nan", lambda: setattr(scene(), "dt", math.nan), r"Scene\.dt = nan is invalid"),
    ("dt inf", lambda: setattr(scene(), "dt", math.inf), r"Scene\.dt = inf is invalid"),
    ("wedge -1", lambda: setattr(scene(), "wedge", -1.0), r"wedge = -1 is invalid: must be in \[0, 2 pi\]"),
    ("wedge 7 rad", lambda: setattr(scene(), "wedge", 7.0), r"wedge = 7 is invalid"),
    ("wedge nan", lambda: setattr(scene(), "wedge", math.nan), r"wedge = nan is invalid"),
    (
        "gravity 2 components",
        lambda: setattr(scene(), "gravity", (0, 1)),
        r"gravity = \(0, 1\) is invalid: must be 3 finite numbers",
    ),
    (
        "gravity nan",
        lambda: (lambda s: (setattr(s, "gravity", (0, 0, math.nan)), s.run(1)))(scene()),
        r"gravity = \(0, 0, nan\) is invalid: must be 3 finite numbers",
    ),
    ("gravity inf", lambda: setattr(scene(), "gravity", [math.inf, 0, 0]), r"gravity = \[inf, 0, 0\] is invalid"),
    (
        "max_overlap_fraction nan",
        lambda: setattr(scene(), "max_overlap_fraction", math.nan),
        r"Scene\.max_overlap_fraction = nan is invalid: must be in \(0, 2\]",
    ),
    (
        "max_overlap_fraction -1",
        lambda: setattr(scene(), "max_overlap_fraction", -1.0),
        r"Scene\.max_overlap_fraction = -1 is invalid: must be in \(0, 2\]",
    ),
    (
        "max_overlap_fraction 0",
        lambda: setattr(scene(), "max_overlap_fraction", 0.0),
        r"Scene\.max_overlap_fraction = 0 is invalid",
    ),
    (
        "max_overlap_fraction 2.5",
        lambda: setattr(scene(), "max_overlap_fraction", 2.5),
        r"Scene\.max_overlap_fraction = 2\.5 is invalid",
    ),
    (
        "max_overlap_fraction inf",
        lambda: setattr(scene(), "max_overlap_fraction", math.inf),
        r"Scene\.max_overlap_fraction = inf is invalid",
    ),
    (
        "threads -3",
        lambda: (lambda s: (setattr(s, "threads", -3), s.run(1)))(scene()),
        r"Scene\.threads = -3 is invalid: must be >= 0",
    ),
    ("time nan", lambda: setattr(scene(), "time", math.nan), r"Scene\.time = nan is invalid: must be finite"),
    ("time inf", lambda: setattr(scene(), "time", math.inf), r"Scene\.time = inf is invalid: must be finite"),
    ("critical_dt -1", lambda: scene().critical_dt(-1.0), r"Scene\.critical_dt: fraction = -1 is invalid: must be > 0"),
    ("critical_dt 0", lambda: scene().critical_dt(0.0), r"Scene\.critical_dt: fraction = 0 is invalid"),
    ("critical_dt nan", lambda: scene().critical_dt(math.nan), r"Scene\.critical_dt: fraction = nan is invalid"),
    ("run -1 steps", lambda: scene().run(-1), r"run\.steps = -1 is invalid: must be >= 0"),
    (
        "run without dt",
        lambda: (lambda s: (s.add_material(material()), set_engines(s, engines())))(bare()),
        r"dt = 0 is invalid",
    ),
    (
        "run without material",
        lambda: (lambda s: (setattr(s, "dt", 1e-6), set_engines(s, engines())))(bare()),
        r"no material: call add_material first",
    ),
    (
        "no engines",
        lambda: set_engines(scene(), []),
        r"exactly one collider.*exactly one InteractionLoop.*exactly one integrator",
    ),
    (
        "two colliders",
        lambda: set_engines(scene(), engines() + [ye.VerletCollider()]),
        r"exactly one collider \(VerletCollider\), found 2",
    ),
    (
        "two integrators",
        lambda: set_engines(scene(), engines() + [ye.NewtonIntegrator()]),
        r"exactly one integrator \(NewtonIntegrator\), found 2",
    ),
    ("engine None", lambda: set_engines(scene(), engines() + [None]), r"engines contains None"),
    (
        "check",
        lambda: (lambda s: (setattr(s, "engines", [ye.ForceResetter()]), s.check()))(scene()),
        r"exactly one collider",
    ),
    # Walls
    (
        "wall side 0",
        lambda: scene().add_wall(ye.Wall.plane_z(0.0, side=0)),
        r"Wall\.side = 0 is invalid: must be \+1 or -1",
    ),
    ("wall side 2", lambda: scene().add_wall(ye.Wall.cylinder(0.1, side=2)), r"Wall\.side = 2 is invalid"),
    (
        "wall cylinder radius 0",
        lambda: scene().add_wall(ye.Wall.cylinder(0.0)),
        r"Wall\.position = 0 is invalid: must be > 0 \(cylinder radius\)",
    ),
    ("wall cylinder radius -1", lambda: scene().add_wall(ye.Wall.cylinder(-1.0)), r"Wall\.position = -1 is invalid"),
    (
        "wall plane inf",
        lambda: scene().add_wall(ye.Wall.plane_z(math.inf)),
        r"Wall\.position = inf is invalid: must be finite",
    ),
    ("wall plane nan", lambda: scene().add_wall(ye.Wall.plane_z(math.nan)), r"Wall\.position = nan is invalid"),
    (
        "wall spin nan",
        lambda: scene().add_wall(ye.Wall.cylinder(0.1, angular_velocity=math.nan)),
        r"Wall\.angular_velocity = nan is invalid: must be finite",
    ),
    (
        "wall material",
        lambda: scene().add_wall(ye.Wall.plane_z(0.0, material=1)),
        r"Wall\.material = 1 is invalid: must be an existing material index",
    ),
    # Engines
    ("collider skin -1", lambda: ye.VerletCollider(skin=-1.0), r"VerletCollider\.skin = -1.* is invalid: must be >= 0"),
    ("collider skin inf", lambda: ye.VerletCollider(skin=math.inf), r"VerletCollider\.skin = inf is invalid"),
    ("collider skin nan", lambda: ye.VerletCollider(skin=math.nan), r"VerletCollider\.skin = nan is invalid"),
    (
        "collider sort_every -2",
        lambda: ye.VerletCollider(sort_every=-2),
        r"VerletCollider\.sort_every = -2 is invalid: must be >= 0",
    ),
    (
        "collider skin set later",
        lambda: (lambda s: (setattr(s.engines[1], "skin", -1.0), s.run(1)))(scene()),
        r"VerletCollider\.skin = -1.* is invalid",
    ),
    (
        "newton damping -0.1",
        lambda: ye.NewtonIntegrator(damping=-0.1),
        r"NewtonIntegrator\.damping = -0\.1.* is invalid: must be in \[0, 1\)",
    ),
    ("newton damping 1", lambda: ye.NewtonIntegrator(damping=1.0), r"NewtonIntegrator\.damping = 1.* is invalid"),
    (
        "newton damping nan",
        lambda: ye.NewtonIntegrator(damping=math.nan),
        r"NewtonIntegrator\.damping = nan is invalid",
    ),
    (
        "newton damping set later",
        lambda: (lambda s: (setattr(s.engines[3], "damping", 1.5), s.run(1)))(scene()),
        r"NewtonIntegrator\.damping = 1\.5.* is invalid",
    ),
    # ToroidalAverager and VTKRecorder (beyond test_averaging.py and test_vtk.py)
    (
        "averager z_max nan",
        lambda: ye.ToroidalAverager(**dict(AVG, z_max=math.nan)),
        r"ToroidalAverager\.z_max = nan is invalid",
    ),
    (
        "averager t_start nan",
        lambda: ye.ToroidalAverager(**dict(AVG, t_start=math.nan)),
        r"ToroidalAverager\.t_start = nan is invalid",
    ),
    (
        "averager window",
        lambda: ye.ToroidalAverager(**dict(AVG, t_start=2.0, t_end=1.0)),
        r"ToroidalAverager\.t_end = 1 is invalid: must be > t_start = 2",
    ),
    (
        "averager nz 1",
        lambda: ye.ToroidalAverager(**dict(AVG, nz=1)),
        r"ToroidalAverager\.nz = 1 is invalid: must be >= 3",
    ),
    (
        "averager every_steps 0",
        lambda: ye.ToroidalAverager(**dict(AVG, every_steps=0)),
        r"ToroidalAverager\.every_steps = 0 is invalid: must be >= 1",
    ),
    (
        "averager wedge -1",
        lambda: ye.ToroidalAverager(**dict(AVG, wedge=-1.0)),
        r"ToroidalAverager\.wedge = -1 is invalid",
    ),
    (
        "averager r_min nan",
        lambda: ye.ToroidalAverager(**dict(AVG, r_min=math.nan)),
        r"ToroidalAverager\.r_min = nan is invalid",
    ),
    (
        "averager width inf",
        lambda: ye.ToroidalAverager(**dict(AVG, width=math.inf)),
        r"ToroidalAverager\.width = inf is invalid",
    ),
    (
        "averager set_state",
        lambda: (lambda a: a.set_state(dict(a.get_state(), sums=np.zeros(3))))(ye.ToroidalAverager(**AVG)),
        r"ToroidalAverager",
    ),
    (
        "vtk wall_segments_per_turn",
        lambda: setattr(_vtk(), "wall_segments_per_turn", 2),
        r"VTKRecorder\.wall_segments_per_turn = 2 is invalid: must be >= 4",
    ),
    # Scene.set_state (checkpoints)
    (
        "set_state version",
        lambda: with_state(state_version=99),
        r"state_version = 99 is not supported: this build reads version 1",
    ),
    (
        "set_state kind",
        lambda: with_state(kind=np.array([0, 9], dtype=np.uint8)),
        r"state\.kind contains an invalid value \(allowed 0, 1, 2\)",
    ),
    (
        "set_state velocity shape",
        lambda: with_state(velocity=np.zeros((3, 3))),
        r"state\.velocity must have shape \(2, 3\)",
    ),
    ("set_state position shape", lambda: with_state(position=np.zeros(6)), r"state\.position must have shape \(2, 3\)"),
    ("set_state wedge", lambda: with_state(wedge=9.0), r"wedge = 9 is invalid"),
    ("set_state radius", lambda: with_state(radius=np.array([A, -1.0])), r"radius = -1 is invalid"),
    ("set_state material", lambda: with_state(material=np.array([0, 5], dtype=np.int32)), r"material = 5 is invalid"),
    ("set_state dt", lambda: with_state(dt=math.nan), r"dt = nan is invalid"),
    (
        "set_state history id",
        lambda: with_state(
            history_id_i=np.array([9]),
            history_id_j=np.array([0]),
            history_image=np.zeros(1, np.int32),
            history_max_overlap=np.zeros(1),
            history_tangential_spring=np.zeros((1, 3)),
            history_rolling_spring=np.zeros((1, 3)),
            history_torsion_spring=np.zeros(1),
        ),
        r"history refers to a particle id outside \[0, 2\)",
    ),
]


_VTK_DIR = {}


def _vtk():
    return ye.VTKRecorder(_VTK_DIR["d"], every_steps=1)


@pytest.mark.parametrize("label, call, pattern", API_CASES, ids=[c[0] for c in API_CASES])
def test_api_refuses_bad_arguments_naming_the_parameter(label, call, pattern, tmp_path):
    _VTK_DIR["d"] = tmp_path / "vtk"
    with pytest.raises(ye.ParameterError, match=pattern) as err:
        call()
    assert isinstance(err.value, ValueError)
    assert "\n" not in str(err.value)


def test_api_lists_every_problem_at_once_and_adds_nothing():
    s = scene()
    with pytest.raises(ye.ParameterError) as err:
        s.add_sphere((0, 0, 0), -1.0, material=4, angular_velocity=math.nan)
    msg = str(err.value)
    assert "radius = -1" in msg and "material = 4" in msg and "angular_velocity = nan" in msg
    assert len(s) == 2
    with pytest.raises(ye.ParameterError, match=r"position = \(nan, 0, 0\) is invalid"):
        s.add_sphere((math.nan, 0, 0), -1.0, material=4)
    assert len(s) == 2
    with pytest.raises(ye.ParameterError, match=r"radii\[2\]"):
        s.add_spheres(np.array([[0, 0.01, 0], [0, 0.02, 0], [0, 0.03, 0]]), np.array([A, A, -A]))
    assert len(s) == 2  # nothing half-added
    with pytest.raises(ye.ParameterError):
        s.add_wall(ye.Wall.plane_z(math.nan, side=0, material=7))
    assert len(s.walls) == 0


def test_refused_setters_leave_the_particle_untouched_and_valid_limits_are_accepted():
    s = scene()
    before, threads = s.get_state(), s.threads
    for call in (
        lambda: s.set_velocity(0, (math.nan, 0, 0)),
        lambda: s.set_position(1, (0, math.inf, 0)),
        lambda: s.set_angular_velocity(0, (0, 0, math.nan)),
        lambda: s.set_velocity(1, (1, 2)),
        lambda: setattr(s, "gravity", (0, 0, math.nan)),
        lambda: setattr(s, "time", math.nan),
        lambda: setattr(s, "max_overlap_fraction", 0.0),
        lambda: setattr(s, "threads", -1),
    ):
        with pytest.raises(ye.ParameterError):
            call()
    after = s.get_state()
    for k in ("position", "velocity", "angular_velocity", "kin_origin", "gravity"):
        assert np.asarray(after[k]).tobytes() == np.asarray(before[k]).tobytes(), k
    assert s.time == before["time"] and s.max_overlap_fraction == 0.5 and s.threads == threads
    # The edges of the allowed ranges.
    s.max_overlap_fraction = 2.0
    assert s.max_overlap_fraction == 2.0
    s.threads = 0  # all cores
    assert s.critical_dt(1e-9) > 0
    s.run(1)


# ------------------------------------------------------------------------------------------------
# Atomic writes
# ------------------------------------------------------------------------------------------------
def _fail_half(exc):
    def writer(f):
        f.write(b"half of the new con")
        raise exc

    return writer


@pytest.mark.parametrize("failure", ["writer-enospc", "writer-keyboard-interrupt", "fsync", "replace"])
def test_atomic_write_failure_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch, failure):
    target = tmp_path / "state.npz"
    target.write_bytes(b"old complete content")
    writer = lambda f: f.write(b"new content")  # noqa: E731
    exc_type = OSError
    if failure == "writer-enospc":
        writer = _fail_half(OSError(errno.ENOSPC, "No space left on device"))
    elif failure == "writer-keyboard-interrupt":
        writer, exc_type = _fail_half(KeyboardInterrupt()), KeyboardInterrupt
    elif failure == "fsync":
        monkeypatch.setattr(sb_files.os, "fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.EIO, "I/O error")))
    else:
        monkeypatch.setattr(
            sb_files.os, "replace", lambda a, b: (_ for _ in ()).throw(OSError(errno.EXDEV, "rename failed"))
        )
    with pytest.raises(exc_type):
        sb.atomic_write_bytes(target, writer)
    assert target.read_bytes() == b"old complete content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["state.npz"]


def test_atomic_write_goes_through_a_temporary_file_beside_the_target(tmp_path):
    target = tmp_path / "fields.npz"
    seen = {}

    def writer(f):
        seen["tmp"] = [p for p in tmp_path.iterdir()]
        seen["target_exists_while_writing"] = target.exists()
        f.write(b"data")

    sb.atomic_write_bytes(target, writer)
    assert len(seen["tmp"]) == 1 and seen["tmp"][0].name.startswith(".fields.npz.")
    assert seen["tmp"][0].name.endswith(".tmp") and not seen["target_exists_while_writing"]
    assert target.read_bytes() == b"data" and sorted(p.name for p in tmp_path.iterdir()) == ["fields.npz"]
    sb.atomic_json(tmp_path / "x.json", {"a": 1})
    assert json.loads((tmp_path / "x.json").read_text()) == {"a": 1}


# ------------------------------------------------------------------------------------------------
# A real (tiny) run: checkpoint contents, config.json, disk full during a checkpoint
# ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("rel") / "run"
    assert sb.main(TINY + ["--out", str(out)]) == 0
    return out


def temp_files(d: Path):
    return [p for p in d.rglob("*") if p.name.endswith(".tmp") or p.name.startswith(".")]


def test_a_finished_run_leaves_no_temporary_files_and_every_file_reads(tiny):
    assert not temp_files(tiny)
    for name in ("config.json", "run_stats.json"):
        json.loads((tiny / name).read_text())
    for p in tiny.rglob("*.npz"):
        with np.load(p) as z:
            for k in z.files:
                z[k]


def test_the_checkpoint_holds_the_full_contact_history(tiny):
    st = dict(np.load(tiny / "checkpoint" / "state.npz"))
    assert int(st["checkpoint_version"]) == sb.CHECKPOINT_VERSION and int(st["state_version"]) == 1
    keys = [k for k in st if k.startswith("history_")]
    assert set(keys) == {
        "history_id_i",
        "history_id_j",
        "history_image",
        "history_max_overlap",
        "history_tangential_spring",
        "history_rolling_spring",
        "history_torsion_spring",
    }
    n = len(st["history_id_i"])
    assert n > 50 and all(len(st[k]) == n for k in keys)
    kind = st["kind"]
    i, j = st["history_id_i"], st["history_id_j"]
    pair = j >= 0
    assert np.any(pair & (kind[i] == 0) & (kind[np.maximum(j, 0)] == 0))  # mobile-mobile
    assert np.any(pair & ((kind[i] != 0) | (kind[np.maximum(j, 0)] != 0)))  # mobile-wall particle
    assert np.any(st["history_max_overlap"] > 0)  # the plastic memory of the law
    assert np.any(np.abs(st["history_tangential_spring"]) > 0)  # the tangential springs
    assert any(k.startswith("averager__") for k in st)  # and the running averages
    # Restoring it reproduces the state exactly (the continuation is tested bitwise elsewhere).
    cfg = json.loads((tiny / "config.json").read_text())["parameters"]
    s = sb.build_scene(ye, cfg, 0.0)
    state = {k: v for k, v in st.items() if not k.startswith("averager__")}
    for k in ("time", "dt", "wedge"):
        state[k] = float(state[k])
    state["step"], state["state_version"] = int(state["step"]), int(state["state_version"])
    s.set_state(state)
    back = s.get_state()
    for k in keys + ["position", "velocity", "angular_velocity"]:
        assert np.asarray(back[k]).tobytes() == np.asarray(st[k]).tobytes(), k


def test_config_json_is_a_valid_config_file_and_round_trips(tiny):
    saved = json.loads((tiny / "config.json").read_text())
    params = sb.read_config_file(str(tiny / "config.json"))
    preset = params.pop("preset")
    again = sb.resolve(preset, params)
    assert {k: again[k] for k in sb.PARAM} == {k: saved["parameters"][k] for k in sb.PARAM}


def test_a_refused_set_up_leaves_no_config_json(tiny, tmp_path, monkeypatch, capsys):
    """The engine refuses the set-up (ParameterError): status 2, and no config.json claims a run
    (the preliminary one written before the packing is removed again)."""
    packing = sb.unpack_state(sb.load_npz(tiny / "packing.npz"))
    monkeypatch.setattr(sb_packing, "packing_for", lambda ye_, cfg, out, log: packing)

    def refuse(self, *a, **k):
        raise ye.ParameterError("ToroidalAverager.width = -1 is invalid: must be > 0")

    monkeypatch.setattr(sb.Run, "setup", refuse)
    out = tmp_path / "run"
    assert sb.main(TINY + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and "width" in err
    assert not (out / "config.json").exists() and not (out / "checkpoint").exists()


def test_disk_full_during_a_checkpoint_keeps_the_last_complete_one(tiny, tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "packing.npz").write_bytes((tiny / "packing.npz").read_bytes())
    real = sb.atomic_npz
    seen = {"n": 0}

    def atomic_npz(path, arrays):
        if Path(path).name == "state.npz":
            seen["n"] += 1
            if seen["n"] == 2:  # the disk fills up half-way through the second checkpoint
                return sb.atomic_write_bytes(path, _fail_half(OSError(errno.ENOSPC, "No space left on device")))
        real(path, arrays)
        if Path(path).name == "state.npz":
            seen["first"] = Path(path).read_bytes()

    monkeypatch.setattr(sb_files, "atomic_npz", atomic_npz)
    rc = sb.main(TINY + ["--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert len(err.strip().splitlines()) == 1 and "No space left on device" in err and "Traceback" not in err
    assert (out / "checkpoint" / "state.npz").read_bytes() == seen["first"]
    assert not temp_files(out)
    assert not (out / "particles.npz").exists()
    monkeypatch.setattr(sb, "atomic_npz", real)
    assert sb.main(["--resume", str(out), "--quiet", "--threads", "1"]) == 0
    a, b = np.load(tiny / "particles.npz"), np.load(out / "particles.npz")
    for key in ("position", "velocity", "angular_velocity"):
        assert a[key].tobytes() == b[key].tobytes(), key


def test_an_out_directory_that_cannot_be_made_is_one_line_status_1(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    rc = sb.main(TINY + ["--out", str(tmp_path / "file" / "run")])
    err = capsys.readouterr().err
    assert rc == 1 and len(err.strip().splitlines()) == 1 and "Not a directory" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


# ------------------------------------------------------------------------------------------------
# Fixed gaps (were xfail strict) and gaps still open (xfail strict: fixed => XPASS => fails; then
# drop the mark). The refused setters (set_velocity & co., max_overlap_fraction, threads, time,
# critical_dt) are in API_CASES above.
# ------------------------------------------------------------------------------------------------
def _gap(reason):
    return pytest.mark.xfail(strict=True, reason=reason)


def test_a_refused_set_state_leaves_the_scene_untouched():
    s = scene(3)
    s.run(5)
    good = s.get_state()
    bad = dict(
        good, radius=np.array([A, A, -1.0]), time=5.0, position=good["position"] + 1.0, velocity=good["velocity"] + 1.0
    )
    with pytest.raises(ye.ParameterError):
        s.set_state(bad)
    assert len(s) == 3 and s.time == good["time"] and s.step == good["step"]
    assert s.positions.tobytes() == good["position"].tobytes()
    after = s.get_state()
    for k in good:
        assert np.asarray(after[k]).tobytes() == np.asarray(good[k]).tobytes(), k
    bad_history = dict(
        good,
        history_id_i=np.array([9]),
        history_id_j=np.array([0]),
        history_image=np.zeros(1, np.int32),
        history_max_overlap=np.zeros(1),
        history_tangential_spring=np.zeros((1, 3)),
        history_rolling_spring=np.zeros((1, 3)),
        history_torsion_spring=np.zeros(1),
        time=7.0,
        position=good["position"] - 1.0,
    )
    with pytest.raises(ye.ParameterError, match="history"):
        s.set_state(bad_history)
    assert s.time == good["time"] and s.positions.tobytes() == good["position"].tobytes()
    s.run(1)  # and it still runs


def test_a_refused_add_sphere_velocity_adds_nothing():
    s = scene()
    with pytest.raises(ye.ParameterError, match=r"velocity = \(1, 2\) is invalid"):
        s.add_sphere((0, 0.01, 0), A, velocity=(1, 2))
    assert len(s) == 2


def test_add_sphere_lists_a_bad_position_with_the_other_problems():
    s = scene()
    with pytest.raises(ye.ParameterError) as err:
        s.add_sphere((math.nan, 0, 0), -1.0, material=4)
    msg = str(err.value)
    assert "radius = -1" in msg and "material = 4" in msg and "position = (nan, 0, 0)" in msg


# ------------------------------------------------------------------------------------------------
# The split: no bottom wall particle straddles R_s (a static and a rotating wall particle never
# overlap), the floor stays at z = 0 (a basement below the layer let 17 % of the quick preset's
# particles sink through it), and lost particles are counted in run_stats.json
# ------------------------------------------------------------------------------------------------
def test_no_bottom_wall_particle_straddles_the_split_and_the_floor_is_at_zero(tiny, tmp_path):
    cfg = json.loads((tiny / "config.json").read_text())["parameters"]
    p = np.load(tiny / "packing.npz")
    kind, x, rad = p["kind"], p["position"], p["radius"]
    r = np.hypot(x[:, 0], x[:, 1])
    bottom = (kind != 0) & (x[:, 2] < rad + 1.2 * cfg["mean_radius"])
    assert np.any(bottom)
    gap = np.abs(r[bottom] - cfg["r_split"]) - rad[bottom]
    assert np.all(gap > -1e-12)
    # Static ones inside, rotating ones outside the split.
    assert np.all(kind[bottom & (r < cfg["r_split"])] == 1)
    assert np.all(kind[bottom & (r > cfg["r_split"])] == 2)
    assert sb.build_scene(ye, cfg, 0.0).walls[0].position == 0.0


def test_run_stats_counts_the_mobile_particles_on_the_smooth_floor(tiny):
    """floor_contacts: mobile particles touching the smooth floor under the rough bottom (reached
    only through a hole in the bottom layer; this 60-particle cell, barely settled, has some)."""
    stats = json.loads((tiny / "run_stats.json").read_text())
    cfg = json.loads((tiny / "config.json").read_text())["parameters"]
    p = np.load(tiny / "particles.npz")
    mob = p["kind"] == 0
    touching = int(np.sum(p["position"][mob, 2] - p["radius"][mob] < sb.shear_floor_height(cfg)))
    assert isinstance(stats["floor_contacts"], int) and stats["floor_contacts"] == touching
    assert (stats["floor_force_share"] > 0) == (touching > 0) and stats["floor_force_share"] < 1
    rows = np.genfromtxt(tiny / "energy.csv", delimiter=",", names=True)
    assert rows["floor_contacts"][-1] == touching
    assert rows["floor_force_share"][-1] == pytest.approx(stats["floor_force_share"], rel=1e-8)


def paper_material():
    """The split-bottom material at kc = 0 (docs/PHYSICS.md §0.2)."""
    return ye.HystereticAdhesiveMat(
        density=2000.0,
        loading_stiffness=100.0,
        unloading_stiffness_max=500.0,
        adhesion_stiffness=0.0,
        plasticity_depth=0.05,
        tangential_stiffness=20.0,
        static_friction=0.01,
        dynamic_friction=0.01,
        normal_viscosity=2e-3,
        tangential_viscosity=5e-4,
    )


def test_floor_contact_stats_give_the_weight_share_that_the_floor_carries():
    """Two spheres of equal mass: one resting on the floor (wall 0), one on a fixed sphere. The
    floor carries half the mobile weight."""
    A = 1.1e-3
    mat = paper_material()
    s = ye.Scene()
    m = s.add_material(mat)
    s.add_wall(ye.Wall.plane_z(0.0, side=+1, material=m))
    s.gravity = (0.0, 0.0, -9.81)
    s.dt = 4e-6
    s.engines = [
        ye.ForceResetter(),
        ye.VerletCollider(skin=0.2 * A, sort_every=0),
        ye.InteractionLoop(),
        ye.GravityEngine(),
        ye.NewtonIntegrator(damping=0.5),
        ye.KinematicMotion(),
    ]
    s.add_sphere((0, 0, A), A, m)  # on the floor
    s.add_sphere((0.01, 0, 3 * A), A, m, kind="fixed")
    s.add_sphere((0.01, 0, 5 * A), A, m)  # on the fixed sphere, high above the floor
    s.run(20000)
    st = sb.floor_contact_stats(s)
    assert st["floor_contacts"] == 1
    assert st["floor_force_share"] == pytest.approx(0.5, rel=1e-3)


# --- The split: a mobile particle that reaches the smooth floor between the static and the rotating
# half; on a floor at z = 0 the rotating ring pressed it into the floor and crushed it (blow-up) --
def test_shear_floor_is_raised_and_no_wall_particle_near_the_split_stands_above_its_level(tiny):
    cfg = json.loads((tiny / "config.json").read_text())["parameters"]
    z_f = sb.shear_floor_height(cfg)
    assert z_f == pytest.approx(1.2 * cfg["mean_radius"])
    assert json.loads((tiny / "config.json").read_text())["geometry"]["floor_height"] == pytest.approx(z_f)
    p = np.load(tiny / "packing.npz")
    kind, x, rad = p["kind"], p["position"], p["radius"]
    mob = kind == 0
    assert np.all(x[mob, 2] - rad[mob] >= z_f - 1e-12)  # no mobile particle touches the raised floor
    a_min = (1 - cfg["polydispersity"]) * cfg["mean_radius"]
    a_max = (1 + cfg["polydispersity"]) * cfg["mean_radius"]
    r = np.hypot(x[:, 0], x[:, 1])
    bottom = (kind != 0) & (x[:, 2] < rad + 1.2 * cfg["mean_radius"])
    near = bottom & (np.abs(r - cfg["r_split"]) < 3 * a_max)
    assert near.any()
    assert np.all(x[near, 2] <= z_f + a_min + 1e-12)
    # The run's scene has the floor at z_f; no mobile particle sank below it.
    end = np.load(tiny / "particles.npz")
    assert np.all(end["position"][end["kind"] == 0, 2] > z_f)


@pytest.mark.parametrize("floor_z, crushed", [(0.0, True), (1.0, False)])
def test_a_particle_between_a_static_and_a_moving_wall_particle_is_squeezed_out_only_from_above(floor_z, crushed):
    """A small free sphere on the smooth floor between a fixed sphere and a kinematic one that
    moves towards it at 2 cm/s (the rotating ring at the split, seen locally). With its centre below
    theirs (floor at z = 0, the old cell) every contact presses it into the floor and the guard stops
    the run; with the floor at the wall spheres' centre height (the shear floor z_f) the contacts push
    it up and it escapes."""
    A, a = 1.1e-3, 0.55e-3
    mat = paper_material()
    s = ye.Scene()
    m = s.add_material(mat)
    z_c = A  # centres of the wall spheres
    s.add_wall(ye.Wall.plane_z(floor_z * z_c, side=+1, material=m))
    s.gravity = (0.0, 0.0, -9.81)
    s.dt = 4e-6
    s.engines = [
        ye.ForceResetter(),
        ye.VerletCollider(skin=0.2 * A, sort_every=0),
        ye.InteractionLoop(),
        ye.GravityEngine(),
        ye.NewtonIntegrator(),
        ye.KinematicMotion(),
    ]
    gap = 2 * a * 0.999  # the free sphere just fits between them
    s.add_sphere((-A - 0.5 * gap, 0, z_c), A, m, kind="fixed")
    k = s.add_sphere((A + 0.5 * gap, 0, z_c), A, m, kind="kinematic")
    free = s.add_sphere((0, 0, floor_z * z_c + a), a, m)
    s.set_velocity(k, (-0.02, 0, 0))
    steps = int(round(1.2 * A / 0.02 / s.dt))  # the gap at the centres' height closes to 0
    if crushed:
        with pytest.raises(ye.BlowUpError):
            s.run(steps)
    else:
        s.run(steps)
        assert s.positions[free][2] > z_c + A  # pushed up and out over the two wall spheres' tops


# ---- Ctrl-C during Scene.run ---------------------------------------------------------------------
_CHILD = r"""
import sys
sys.path.insert(0, sys.argv[1])
import yade_ext as ye
s = ye.Scene()
s.add_material(ye.HystereticAdhesiveMat(density=2000.0))
for k in range(8):
    s.add_sphere((0.0, 0.0, 2.5e-3 * k), 1e-3)
s.dt = 1e-6
s.engines = [ye.ForceResetter(), ye.VerletCollider(), ye.InteractionLoop(), ye.NewtonIntegrator()]
print("ready", flush=True)
try:
    s.run(10**12)  # days at this size: only an interrupt ends it
except KeyboardInterrupt:
    print("interrupted at step", s.step, flush=True)
"""


def test_ctrl_c_stops_a_long_scene_run_after_a_complete_step():
    """SIGINT during Scene.run (GIL released, no progress lines) raises KeyboardInterrupt in the
    caller; the scene is left after a whole step. Regression: the signal used to wait for the end
    of the run (10^12 steps here, a checkpoint interval in split_bottom.py)."""
    import signal
    import subprocess

    proc = subprocess.Popen(
        ["/usr/bin/python3", "-c", _CHILD, str(ROOT)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        import time

        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)  # a hang guard, not a timing test
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    words = out.split()
    assert words[:3] == ["interrupted", "at", "step"], out
    assert 0 < int(words[3]) < 10**12


def test_the_kind_codes_of_the_engine_and_of_the_run_directory_are_one_set():
    """particles.npz kind codes (analysis.rundir, docs/RUN_DIRECTORY.md) are the engine's BodyKind."""
    from analysis.rundir import KIND_MOBILE, KIND_ROTATING_WALL, KIND_STATIC_WALL

    assert ye.BODY_KINDS == {"free": KIND_MOBILE, "fixed": KIND_STATIC_WALL, "kinematic": KIND_ROTATING_WALL}
    s = ye.Scene()
    m = s.add_material(ye.HystereticAdhesiveMat(density=2000.0))
    for k, kind in enumerate(("free", "fixed", "kinematic")):
        s.add_sphere((0.01 * k, 0, 0), 1e-3, m, kind=kind)
    assert list(s.kinds) == [ye.BODY_KINDS[k] for k in ("free", "fixed", "kinematic")]


def test_contacts_of_a_state_just_restored_is_an_error_not_a_crash():
    """Scene.contacts() reports the forces of the last step; after set_state there are none yet."""
    s = ye.Scene()
    m = s.add_material(ye.HystereticAdhesiveMat(density=2000.0))
    s.add_sphere((0, 0, 0), 1e-3, m)
    s.add_sphere((1.9e-3, 0, 0), 1e-3, m)
    s.dt = 1e-6
    s.engines = [ye.ForceResetter(), ye.VerletCollider(), ye.InteractionLoop(), ye.NewtonIntegrator()]
    s.run(3)
    assert len(s.contacts()["id_i"]) == 1
    r = ye.Scene()
    r.add_material(ye.HystereticAdhesiveMat(density=2000.0))
    r.engines = [ye.ForceResetter(), ye.VerletCollider(), ye.InteractionLoop(), ye.NewtonIntegrator()]
    r.set_state(s.get_state())
    with pytest.raises(RuntimeError, match="run at least one step first"):
        r.contacts()
    r.run(1)
    assert len(r.contacts()["id_i"]) == 1
