"""Tests of the toroidal averaging from Python (yade_ext.ToroidalAverager, yade_ext.fields_io).

The physics of the coarse-graining is tested in C++ (tests/cpp/test_averaging*.cpp); here: the
ring-averaged Gaussian against a direct numerical phi-average of the 3-D Gaussian (independent of
the Bessel-function form), normalisation, the sign and the integral of the contact stress, the
NumPy host against the engine for the same state, restart through an .npz file, the fields.npz
contract with analysis/, fields.vts read back with VTK, and the validation messages.
"""
import math
import os
import sys

import numpy as np
import pytest

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
sys.path.insert(0, ROOT)
import yade_ext as ye  # noqa: E402
from yade_ext import fields_io  # noqa: E402

WEDGE = math.pi / 2  # [rad]
W = 1e-3  # kernel width [m]

DOCUMENTED = (
    "volume_fraction",
    "density",
    "momentum",
    "v_r",
    "v_phi",
    "v_z",
    "omega",
    "strain_rate",
    "sigma",
    "sigma_contact",
    "sigma_kinetic",
    "p",
    "tau",
)
METADATA = (
    "t_start",
    "t_end",
    "n_snapshots",
    "kernel",
    "width",
    "cutoff",
    "wedge_angle",
    "stress_forces",
    "strain_rate_half",
    "n_blocks",
)


def averager(**kw):
    args = dict(r_min=20e-3, r_max=50e-3, nr=31, z_min=0.0, z_max=20e-3, nz=21, width=W, wedge=WEDGE)
    args.update(kw)
    return ye.ToroidalAverager(**args)


def empty_contacts():
    z3 = np.zeros((0, 3))
    return dict(
        id_i=np.zeros(0, int),
        id_j=np.zeros(0, int),
        position_i=z3,
        position_j=z3,
        point=z3,
        normal=z3,
        force=z3,
        partner=np.zeros(0, int),
    )


@pytest.fixture
def small_packing():
    """400 random spheres in the quarter ring, 1200 random 'contacts' (mobile pairs and walls)."""
    rng = np.random.default_rng(3)
    n = 400
    r = rng.uniform(22e-3, 48e-3, n)
    phi = rng.uniform(0, WEDGE, n)
    pos = np.c_[r * np.cos(phi), r * np.sin(phi), rng.uniform(1e-3, 19e-3, n)]
    vel = rng.normal(scale=1e-2, size=(n, 3))
    radius = rng.uniform(0.8e-3, 1.2e-3, n)
    mass = 2000 * 4 / 3 * np.pi * radius**3
    m = 1200
    i = rng.integers(0, n, m)
    j = rng.integers(0, n, m)
    xi = pos[i]
    xj = xi + rng.uniform(-2e-3, 2e-3, (m, 3))
    normal = (xi - xj) / np.linalg.norm(xi - xj, axis=1)[:, None]
    force = rng.uniform(0, 1e-3, m)[:, None] * normal + rng.normal(scale=1e-5, size=(m, 3))
    partner = np.where(np.arange(m) % 7 == 0, 2, 0)
    contacts = dict(
        id_i=i,
        id_j=np.where(partner == 2, -1, j),
        position_i=xi,
        position_j=xj,
        point=0.5 * (xi + xj),
        normal=normal,
        force=force,
        partner=partner,
    )
    return dict(position=pos, velocity=vel, radius=radius, mass=mass, contacts=contacts)


@pytest.fixture
def two_spheres():
    """Two touching free spheres at phi = 0 with a vertical branch, pressed together."""
    xi = np.array([35e-3, 0.0, 10.9e-3])
    xj = np.array([35e-3, 0.0, 9.0e-3])
    n = (xi - xj) / np.linalg.norm(xi - xj)
    f = 2e-3 * n + np.array([1e-4, 0.0, 0.0])  # on i: repulsive normal part plus a tangential part
    return dict(
        position=np.array([xi, xj]),
        velocity=np.zeros((2, 3)),
        radius=np.array([1e-3, 1e-3]),
        mass=np.array([1e-5, 1e-5]),
        contacts=dict(
            id_i=np.array([0]),
            id_j=np.array([1]),
            position_i=xi[None],
            position_j=xj[None],
            point=0.5 * (xi + xj)[None],
            normal=n[None],
            force=f[None],
            partner=np.array([0]),
        ),
        branch=xi - xj,
        force=f,
        normal=n,
    )


def volume_integral(avg, field):
    """sum over the grid of field * Theta r dr dz (field of shape (nr, nz, ...))."""
    r, z = avg.r, avg.z
    dV = WEDGE * r[:, None] * (r[1] - r[0]) * (z[1] - z[0]) * np.ones((1, z.size))
    return np.tensordot(dV, field, axes=([0, 1], [0, 1]))


# ---- fields --------------------------------------------------------------------------------------


def test_fields_have_the_documented_keys_shapes_and_metadata(small_packing):
    avg = averager(t_end=10.0)
    for t in (1.0, 3.0, 6.0, 8.0):
        assert avg.accumulate_arrays(
            small_packing["position"],
            small_packing["velocity"],
            small_packing["radius"],
            small_packing["mass"],
            t,
            contacts=small_packing["contacts"],
        )
    f = avg.fields()
    nr, nz = 31, 21
    assert f["r"].shape == (nr,) and f["z"].shape == (nz,)
    np.testing.assert_allclose(f["r"][[0, -1]], [20e-3, 50e-3])
    for key in DOCUMENTED:
        shape = {"momentum": (nr, nz, 3)}.get(key, (nr, nz, 3, 3) if key.startswith("sigma") else (nr, nz))
        assert f[key].shape == shape, key
        assert f[key + "_err"].shape == shape, key
    for key in METADATA:
        assert np.asarray(f[key]).shape == (), key
    assert str(f["kernel"]) == "gauss" and str(f["stress_forces"]) == "normal"
    assert int(f["n_snapshots"]) == 4 and int(f["n_blocks"]) == 4
    assert float(f["cutoff"]) == pytest.approx(3 * W)
    assert float(f["wedge_angle"]) == pytest.approx(WEDGE)
    # Same snapshot four times: zero block error, and sigma = contact + kinetic.
    assert np.nanmax(np.abs(f["p_err"])) == 0.0
    np.testing.assert_allclose(f["sigma"], f["sigma_contact"] + f["sigma_kinetic"], rtol=1e-12, atol=1e-300)
    s = f["sigma"]
    np.testing.assert_allclose(f["p"], np.trace(s, axis1=2, axis2=3) / 3, rtol=1e-12)
    tau = np.hypot(0.5 * (s[..., 0, 1] + s[..., 1, 0]), 0.5 * (s[..., 2, 1] + s[..., 1, 2]))
    np.testing.assert_allclose(f["tau"], tau, rtol=1e-12)
    with np.errstate(invalid="ignore", divide="ignore"):
        np.testing.assert_allclose(f["omega"], f["v_phi"] / f["r"][:, None], rtol=1e-12)
        np.testing.assert_allclose(f["v_phi"], f["momentum"][..., 1] / f["density"], rtol=1e-12)


def test_ring_gaussian_equals_numerical_phi_average_of_3d_gaussian():
    """Phi(r, z | r_i, z_i) = (2 pi/Theta) (2 pi w^2)^-3/2 <exp(-|x - x_i|^2 / 2w^2)>_phi
    / (1 - e^-4.5) inside the (r, z) cut-off, by trapezoidal quadrature over phi (no Bessel
    function), also close to the axis."""
    for r_i in (40.3e-3, 1.7e-3):
        z_i = 10.2e-3
        avg = averager(r_min=max(0.0, r_i - 4e-3), r_max=r_i + 4e-3, nr=17, z_min=z_i - 3e-3, z_max=z_i + 3e-3, nz=7)
        avg.accumulate_arrays(np.array([[r_i, 0.0, z_i]]), np.zeros((1, 3)), np.array([1e-4]), np.array([1.0]), 0.0)
        rho = avg.fields()["density"]
        phi = np.linspace(0, 2 * np.pi, 40001)
        for a in range(0, 17, 3):
            for b in range(7):
                r, z = avg.r[a], avg.z[b]
                if (r - r_i) ** 2 + (z - z_i) ** 2 >= (3 * W) ** 2:
                    assert rho[a, b] == 0.0
                    continue
                d2 = r * r + r_i * r_i - 2 * r * r_i * np.cos(phi) + (z - z_i) ** 2
                ring = np.trapz(np.exp(-d2 / (2 * W * W)), phi) / (2 * np.pi)
                ref = (2 * np.pi / WEDGE) * (2 * np.pi * W * W) ** -1.5 * ring / (1 - np.exp(-4.5))
                assert rho[a, b] == pytest.approx(ref, rel=1e-9), (r, z)


@pytest.mark.parametrize("kernel,spacing,tol", [("gauss", W / 10, 1e-3), ("lucy", W / 4, 1e-3), ("bin", W, 1e-12)])
def test_kernel_normalisation_for_one_particle(kernel, spacing, tol):
    """sum Phi Theta r dr dz = 1 away from the grid edges (docs/PHYSICS.md §6.6.3)."""
    x = np.array([[31.37e-3 * np.cos(0.4), 31.37e-3 * np.sin(0.4), 9.71e-3]])
    n = int(round(8e-3 / spacing)) + 1
    avg = averager(r_min=27.37e-3, r_max=35.37e-3, nr=n, z_min=5.7e-3, z_max=13.7e-3, nz=n, kernel=kernel)
    avg.accumulate_arrays(x, np.zeros((1, 3)), np.array([5e-4]), np.array([2.5]), 0.0)
    assert volume_integral(avg, avg.fields()["density"]) == pytest.approx(2.5, rel=tol)


# ---- contact stress ------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["normal", "full"])
def test_contact_stress_integrates_to_force_times_branch(two_spheres, mode):
    """sum sigma dV = f (x) r_ij (binning integrates the branch exactly; at phi = 0 the (r, phi, z)
    basis is (x, y, z)); "normal" keeps only (f.n) n."""
    avg = averager(kernel="bin", stress_forces=mode)
    t = two_spheres
    avg.accumulate_arrays(t["position"], t["velocity"], t["radius"], t["mass"], 0.0, contacts=t["contacts"])
    total = volume_integral(avg, avg.fields()["sigma_contact"])
    f = t["force"] if mode == "full" else np.dot(t["force"], t["normal"]) * t["normal"]
    np.testing.assert_allclose(total, np.outer(f, t["branch"]), rtol=1e-12, atol=1e-18)


def test_compressed_contact_gives_positive_pressure(two_spheres):
    avg = averager()
    t = two_spheres
    avg.accumulate_arrays(t["position"], t["velocity"], t["radius"], t["mass"], 0.0, contacts=t["contacts"])
    p = avg.fields()["p"]
    assert p.min() >= 0.0 and p.max() > 0.0
    assert volume_integral(avg, p) == pytest.approx(
        np.dot(t["force"], t["branch"]) / 3, rel=2e-2
    )  # Gaussian on a grid of spacing w


# ---- the two hosts give the same bits ----------------------------------------------------------


def test_numpy_host_and_engine_give_identical_fields():
    scene = ye.Scene()
    m = scene.add_material(ye.HystereticAdhesiveMat())
    scene.wedge = WEDGE
    scene.add_wall(ye.Wall.plane_z(0.0, side=+1, material=m))
    scene.add_wall(ye.Wall.cylinder(20e-3, side=+1, material=m))
    scene.add_wall(ye.Wall.cylinder(50e-3, side=-1, material=m))
    rng = np.random.default_rng(5)
    k = 0
    for layer in range(4):
        for r in np.arange(21.5e-3, 49e-3, 2.6e-3):
            n_phi = int(WEDGE * r / 2.6e-3)
            for phi in (np.arange(n_phi) + 0.5) * WEDGE / n_phi:
                x = (r * np.cos(phi), r * np.sin(phi), 1.2e-3 + 2.6e-3 * layer)
                scene.add_sphere(
                    x, radius=1e-3 * rng.uniform(0.8, 1.2), material=m, kind="fixed" if k % 37 == 0 else "free"
                )
                k += 1
    scene.dt = scene.critical_dt()
    scene.engines = [
        ye.ForceResetter(),
        ye.VerletCollider(),
        ye.InteractionLoop(),
        ye.GravityEngine(),
        ye.NewtonIntegrator(damping=0.0),
        ye.KinematicMotion(),
    ]
    scene.run(int(0.03 / scene.dt))  # fallen and colliding
    engine = averager(every_steps=1)
    scene.engines = list(scene.engines) + [engine]
    t = scene.time
    scene.run(1)  # the engine takes its snapshot after this step's integration, at time t
    assert engine.n_snapshots == 1
    contacts = scene.contacts()
    assert len(contacts["id_i"]) > 20 and set(np.unique(contacts["partner"])) >= {0, 2}
    host = averager()
    assert host.accumulate_arrays(
        scene.positions,
        scene.velocities,
        scene.radii,
        scene.masses,
        t,
        kind=scene.kinds,
        ids=scene.ids,
        contacts=contacts,
    )
    a, b = engine.fields(), host.fields()
    for key in DOCUMENTED:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


# ---- restart, files ------------------------------------------------------------------------------


@pytest.mark.parametrize("t_end", [3.0, math.inf])
def test_state_round_trip_through_npz_continues_bitwise(small_packing, tmp_path, t_end):
    sp = small_packing

    def snap(avg, t):
        vel = sp["velocity"] * (1 + 0.1 * t)
        avg.accumulate_arrays(sp["position"], vel, sp["radius"], sp["mass"], t, contacts=sp["contacts"])

    straight = averager(t_end=t_end, n_blocks=2)
    for t in range(3):
        snap(straight, t)
    first = averager(t_end=t_end, n_blocks=2)
    snap(first, 0)
    np.savez(tmp_path / "state.npz", **first.get_state())
    with np.load(tmp_path / "state.npz", allow_pickle=False) as npz:
        state = {k: npz[k] for k in npz.files}
    resumed = averager(t_end=t_end, n_blocks=2)
    resumed.set_state(state)
    for t in (1, 2):
        snap(resumed, t)
    a, b = straight.fields(), resumed.fields()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    with pytest.raises(ye.ParameterError, match="width"):
        averager(width=2e-3).set_state(state)


def test_run_fields_are_written_atomically_and_read_by_the_analysis(small_packing, tmp_path):
    sp = small_packing
    avg = averager()
    avg.accumulate_arrays(sp["position"], sp["velocity"], sp["radius"], sp["mass"], 0.0, contacts=sp["contacts"])
    paths = fields_io.write_run_fields(tmp_path, avg)
    assert sorted(os.listdir(tmp_path)) == ["fields.npz", "fields.vts"]  # no temporaries left
    back = fields_io.load_fields_npz(paths["npz"])
    f = avg.fields()
    assert set(back) == set(f)
    for key in f:
        np.testing.assert_array_equal(back[key], f[key], err_msg=key)
    # The contract with analysis/: load_run accepts the file.
    import json
    import analysis.rundir as analysis_rundir

    cfg = dict(
        kc_ratio=0.0,
        material=dict(density=2000.0),
        geometry=dict(r_inner=0.02, r_split=0.04, r_outer=0.05),
        mean_radius=1e-3,
        f_rotation=0.01,
    )
    (tmp_path / "config.json").write_text(json.dumps(cfg))
    run = analysis_rundir.load_run(tmp_path)
    np.testing.assert_array_equal(run.fields["p"], f["p"])
    assert run.metadata["kernel"] == "gauss"


def test_fields_vts_holds_the_same_values(small_packing, tmp_path):
    import vtkmodules.vtkIOXML as vtk_xml
    from vtkmodules.util.numpy_support import vtk_to_numpy

    sp = small_packing
    avg = averager()
    avg.accumulate_arrays(sp["position"], sp["velocity"], sp["radius"], sp["mass"], 0.0, contacts=sp["contacts"])
    f = avg.fields()
    for i, path in enumerate((tmp_path / "a.vts", tmp_path / "b.vts")):
        if i == 0:
            avg.write_vts(path)
        else:
            ye.write_fields_vts(path, fields_io.load_fields_npz(fields_io.save_fields_npz(tmp_path / "fields.npz", f)))
        reader = vtk_xml.vtkXMLStructuredGridReader()
        reader.SetFileName(str(path))
        reader.Update()
        grid = reader.GetOutput()
        assert grid.GetDimensions() == (31, 1, 21)
        pd = grid.GetPointData()
        # VTK order: r fastest, then z.
        p = vtk_to_numpy(pd.GetArray("p [Pa]")).reshape(21, 31).T
        np.testing.assert_array_equal(p, f["p"])
        sigma = vtk_to_numpy(pd.GetArray("sigma [Pa]")).reshape(21, 31, 3, 3).transpose(1, 0, 2, 3)
        np.testing.assert_array_equal(sigma, f["sigma"])
        pts = vtk_to_numpy(grid.GetPoints().GetData()).reshape(21, 31, 3)
        np.testing.assert_allclose(pts[0, :, 0], f["r"])
        np.testing.assert_allclose(pts[:, 0, 2], f["z"])
        assert pd.GetArray("velocity [m/s]").GetNumberOfComponents() == 3
        assert grid.GetFieldData().GetAbstractArray("kernel").GetValue(0) == "gauss"


# ---- window and validation -----------------------------------------------------------------------


def test_snapshots_outside_the_window_are_ignored(two_spheres):
    t = two_spheres
    avg = averager(t_start=1.0, t_end=2.0)
    args = (t["position"], t["velocity"], t["radius"], t["mass"])
    assert not avg.accumulate_arrays(*args, 0.5)
    assert avg.accumulate_arrays(*args, 1.5)
    assert not avg.accumulate_arrays(*args, 2.5)
    assert avg.n_snapshots == 1


def test_parameter_errors_name_the_parameter_and_come_all_at_once():
    with pytest.raises(ye.ParameterError) as e:
        averager(width=-1)
    assert "ToroidalAverager.width = -1 is invalid: must be > 0" in str(e.value)
    assert isinstance(e.value, ValueError)
    with pytest.raises(ye.ParameterError) as e:
        averager(width=0, nr=2, kernel="tophat", stress_forces="tangential", n_blocks=1)
    msg = str(e.value)
    for part in ("width = 0", "nr = 2", "kernel = 'tophat'", "stress_forces = 'tangential'", "n_blocks = 1"):
        assert part in msg
    with pytest.raises(ye.ParameterError, match="r_min = 0 is invalid: must be > 0 for kernel"):
        averager(r_min=0.0, kernel="lucy")
    with pytest.raises(ye.ParameterError, match="every_steps"):
        averager().every_steps = 0


def test_array_inputs_are_checked(two_spheres):
    t = two_spheres
    avg = averager()
    with pytest.raises(ye.ParameterError, match="velocity"):
        avg.accumulate_arrays(t["position"], np.zeros((3, 3)), t["radius"], t["mass"], 0.0)
    with pytest.raises(ye.ParameterError, match=r"kind\[1\] = 7"):
        avg.accumulate_arrays(t["position"], t["velocity"], t["radius"], t["mass"], 0.0, kind=np.array([0, 7]))
    bad = dict(t["contacts"])
    del bad["normal"]
    with pytest.raises(ye.ParameterError, match="normal"):
        avg.accumulate_arrays(t["position"], t["velocity"], t["radius"], t["mass"], 0.0, contacts=bad)
    no_wedge = averager(wedge=None)
    assert no_wedge.wedge is None
    with pytest.raises(ye.ParameterError, match="wedge"):
        no_wedge.accumulate_arrays(t["position"], t["velocity"], t["radius"], t["mass"], 0.0, contacts=empty_contacts())
    assert avg.n_snapshots == 0
