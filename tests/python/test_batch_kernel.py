"""Scene.batch_kernel: the four-contact AVX2 kernel gives the same trajectories, bit for bit, as the
scalar kernel (the C++ tests compare the kernels and the engine; this is the Python switch)."""
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
import yade_ext as ye  # noqa: E402


def pile(batch: bool) -> ye.Scene:
    rng = np.random.default_rng(3)
    scene = ye.Scene()
    m = scene.add_material(ye.HystereticAdhesiveMat(adhesion_stiffness=200, static_friction=0.4, dynamic_friction=0.4))
    # A loose column of spheres on a plane, inside a cylinder: they fall and form a pile.
    n = 240
    grid = np.stack(np.meshgrid(np.arange(6), np.arange(6), np.arange(n // 36 + 1), indexing="ij"), -1)
    pos = grid.reshape(-1, 3)[:n] * 2.6e-3 + rng.uniform(-2e-4, 2e-4, (n, 3)) + (-6.5e-3, -6.5e-3, 1.5e-3)
    scene.add_spheres(pos, rng.uniform(0.9e-3, 1.1e-3, n), material=m)
    scene.add_wall(ye.Wall.plane_z(0.0, side=+1, material=m))
    scene.add_wall(ye.Wall.cylinder(1.2e-2, side=-1, material=m))
    scene.dt = scene.critical_dt()
    scene.threads = 2
    scene.parallel_min = 0
    scene.batch_kernel = batch
    scene.engines = [
        ye.ForceResetter(),
        ye.VerletCollider(),
        ye.InteractionLoop(),
        ye.GravityEngine(),
        ye.NewtonIntegrator(),
        ye.KinematicMotion(),
    ]
    scene.run(6000)
    return scene


def test_batch_kernel_is_on_by_default_and_reports_availability():
    assert ye.Scene().batch_kernel is True
    assert isinstance(ye.Scene.batch_kernel_available, bool)


def test_batch_and_scalar_kernels_give_the_same_bits():
    if not ye.Scene.batch_kernel_available:
        pytest.skip("no AVX2 batch kernel in this build or CPU")
    a, b = pile(True), pile(False)
    assert a.contact_count() > 200  # a pile with many contacts, most of them through the batch
    for name in ("positions", "velocities", "angular_velocities", "forces", "torques"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
