"""Tests of the VTK export (yade_ext/io, docs/PARAVIEW.md).

Every file type the recorder writes is read back with VTK's own Python module (Debian
python3-vtk9) and compared with the scene: positions, radii, kinds, contacts, wall geometry, and
the .pvd collections. The displacement per second is checked against a kinematic particle, whose
tangential speed r*Omega is known independently of the recorder.
"""
import math
import os
import shutil
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", ".."))
import yade_ext as ye  # noqa: E402

# Debian python3-vtk9 (scripts/bootstrap.sh installs it): a hard requirement, never skipped.
import vtkmodules.vtkIOXML as vtk_xml  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

RADIUS = 1e-3  # [m]
R_IN, R_OUT = 8e-3, 24e-3  # cylinder walls [m]
WEDGE = math.pi / 2  # [rad]
OMEGA = 2.0  # rotating wall particle and outer wall [rad/s]

PARTICLE_ARRAYS = {
    "id": 1,
    "group": 1,
    "radius [m]": 1,
    "mass [kg]": 1,
    "velocity [m/s]": 3,
    "angular_velocity [rad/s]": 3,
    "displacement_per_second [m/s]": 1,
}
CONTACT_ARRAYS = {
    "id_i": 1,
    "id_j": 1,
    "partner": 1,
    "adhesive": 1,
    "normal_force [N]": 1,
    "overlap [m]": 1,
    "max_overlap [m]": 1,
    "force [N]": 3,
}
WALL_CELL_ARRAYS = {"wall_index": 1, "wall_type": 1, "side": 1, "angular_velocity [rad/s]": 1}


def make_scene():
    """A settled-looking heap in a quarter-ring wedge: free spheres overlapping each other and the
    bottom plate (so there are particle, wall-particle and wall contacts), one static and one
    rotating wall particle, a bottom plane, an inner and a rotating outer cylinder."""
    scene = ye.Scene()
    m = scene.add_material(ye.HystereticAdhesiveMat(adhesion_stiffness=50))
    scene.wedge = WEDGE
    scene.add_wall(ye.Wall.plane_z(0.0, side=+1, material=m))
    scene.add_wall(ye.Wall.cylinder(R_IN, side=+1, material=m))
    scene.add_wall(ye.Wall.cylinder(R_OUT, side=-1, material=m, angular_velocity=OMEGA))
    positions = []
    for r in (12e-3, 13.9e-3, 15.8e-3):
        for phi in (0.5, 0.64, 0.78):
            positions.append((r * math.cos(phi), r * math.sin(phi), 0.97 * RADIUS))
    scene.add_spheres(np.array(positions), np.full(len(positions), RADIUS), material=m)
    # A second layer resting on the first.
    scene.add_sphere(position=(13e-3 * math.cos(0.57), 13e-3 * math.sin(0.57), 2.6 * RADIUS), radius=RADIUS, material=m)
    scene.add_sphere(
        position=(20e-3 * math.cos(1.2), 20e-3 * math.sin(1.2), RADIUS), radius=RADIUS, material=m, kind="fixed"
    )
    # A mobile sphere touching the static one (a wall-particle contact).
    scene.add_sphere(
        position=(20e-3 * math.cos(1.105), 20e-3 * math.sin(1.105), 0.97 * RADIUS), radius=RADIUS, material=m
    )
    scene.add_sphere(
        position=(20e-3 * math.cos(0.3), 20e-3 * math.sin(0.3), RADIUS),
        radius=RADIUS,
        material=m,
        kind="kinematic",
        angular_velocity=OMEGA,
    )
    scene.dt = scene.critical_dt()
    return scene


def base_engines():
    return [
        ye.ForceResetter(),
        ye.VerletCollider(skin=2e-4),
        ye.InteractionLoop(),
        ye.GravityEngine(),
        ye.NewtonIntegrator(damping=0.0),
        ye.KinematicMotion(),
    ]


def read(path):
    reader = vtk_xml.vtkXMLPolyDataReader() if str(path).endswith(".vtp") else vtk_xml.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    data = reader.GetOutput()
    assert data.GetNumberOfPoints() > 0 or data.GetNumberOfCells() == 0
    return data


def arrays(attributes):
    return {
        attributes.GetArrayName(k): vtk_to_numpy(attributes.GetArray(k)) for k in range(attributes.GetNumberOfArrays())
    }


def pvd_entries(path):
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def check_names_and_sizes(found, expected, n):
    assert set(expected) <= set(found), f"missing arrays: {set(expected) - set(found)}"
    for name, components in expected.items():
        want = (n,) if components == 1 else (n, components)
        assert found[name].shape == want, name


@pytest.fixture
def recorded(tmp_path):
    """10 steps with a binary recorder every 5 steps; returns (scene, recorder, directory)."""
    scene = make_scene()
    rec = ye.VTKRecorder(tmp_path / "vtk", every_steps=5)
    scene.engines = base_engines() + [rec]
    scene.run(10)
    return scene, rec, tmp_path / "vtk"


def test_series_files_and_collections(recorded):
    scene, rec, d = recorded
    assert rec.steps == [5, 10]
    for series, ext in (("particles", "vtu"), ("contacts", "vtu"), ("walls", "vtp")):
        entries = pvd_entries(d / f"{series}.pvd")
        assert [f for _, f in entries] == [f"{series}_000005.{ext}", f"{series}_000010.{ext}"]
        assert [t for t, _ in entries] == pytest.approx([5 * scene.dt, 10 * scene.dt], rel=1e-12)
        for _, f in entries:
            assert (d / f).is_file()
    # Atomic writes leave no temporary files behind.
    assert not [f for f in os.listdir(d) if f.startswith(".")]


def test_particles_match_scene(recorded):
    scene, _, d = recorded
    grid = read(d / "particles_000010.vtu")
    n = len(scene)
    assert grid.GetNumberOfPoints() == n and grid.GetNumberOfCells() == n
    pd = arrays(grid.GetPointData())
    check_names_and_sizes(pd, PARTICLE_ARRAYS, n)
    np.testing.assert_array_equal(vtk_to_numpy(grid.GetPoints().GetData()), scene.positions)
    np.testing.assert_array_equal(pd["radius [m]"], scene.radii)
    np.testing.assert_array_equal(pd["mass [kg]"], scene.masses)
    np.testing.assert_array_equal(pd["velocity [m/s]"], scene.velocities)
    np.testing.assert_array_equal(pd["angular_velocity [rad/s]"], scene.angular_velocities)
    np.testing.assert_array_equal(pd["id"], scene.ids)
    np.testing.assert_array_equal(pd["group"], scene.kinds)
    assert sorted(set(pd["group"])) == [0, 1, 2]
    assert grid.GetPointData().GetArray("group").GetDataTypeAsString() == "int"


def test_displacement_per_second(tmp_path):
    scene = make_scene()
    rec = ye.VTKRecorder(tmp_path, every_steps=4, contacts=False, walls=False)
    scene.engines = base_engines() + [rec]
    scene.run(4)
    first = arrays(read(tmp_path / "particles_000004.vtu").GetPointData())
    np.testing.assert_array_equal(first["displacement_per_second [m/s]"], 0.0)
    phi0, t0 = scene.phi_unwrapped, scene.time
    scene.run(4)
    dps = arrays(read(tmp_path / "particles_000008.vtu").GetPointData())["displacement_per_second [m/s]"]
    x = scene.positions
    r = np.hypot(x[:, 0], x[:, 1])
    expected = r * (scene.phi_unwrapped - phi0) / (scene.time - t0)
    np.testing.assert_allclose(dps, expected, rtol=1e-9, atol=1e-15)
    # Independent check: the rotating wall particle moves at r*Omega, the static one not at all.
    kinds = scene.kinds
    assert dps[kinds == 2][0] == pytest.approx(r[kinds == 2][0] * OMEGA, rel=1e-9)
    assert dps[kinds == 1][0] == 0.0


def test_contacts_match_scene(recorded):
    scene, _, d = recorded
    c = scene.contacts()
    n = len(c["id_i"])
    partners = set(c["partner"].tolist())
    assert {0, 1, 2} <= partners, "the scene should have every partner kind"
    grid = read(d / "contacts_000010.vtu")
    assert grid.GetNumberOfCells() == n
    assert grid.GetNumberOfPoints() == 2 * n
    cd = arrays(grid.GetCellData())
    check_names_and_sizes(cd, CONTACT_ARRAYS, n)
    np.testing.assert_array_equal(cd["id_i"], c["id_i"])
    np.testing.assert_array_equal(cd["id_j"], c["id_j"])
    np.testing.assert_array_equal(cd["partner"], c["partner"])
    np.testing.assert_array_equal(cd["normal_force [N]"], c["normal_force"])
    np.testing.assert_array_equal(cd["overlap [m]"], c["overlap"])
    np.testing.assert_array_equal(cd["force [N]"], c["force"])
    np.testing.assert_array_equal(cd["adhesive"], (c["normal_force"] < 0).astype(int))
    # Lines: centre of i to centre of j, or to the contact point for an analytic wall.
    pts = vtk_to_numpy(grid.GetPoints().GetData())
    for k in range(n):
        ids = grid.GetCell(k).GetPointIds()
        assert grid.GetCellType(k) == 3  # VTK_LINE
        a, b = pts[ids.GetId(0)], pts[ids.GetId(1)]
        np.testing.assert_array_equal(a, c["position_i"][k])
        end = c["point"][k] if c["partner"][k] == 2 else c["position_j"][k]
        np.testing.assert_array_equal(b, end)


def test_walls_geometry(recorded):
    scene, _, d = recorded
    poly = read(d / "walls_000010.vtp")
    cd = arrays(poly.GetCellData())
    check_names_and_sizes(cd, WALL_CELL_ARRAYS, poly.GetNumberOfCells())
    assert sorted(set(cd["wall_index"].tolist())) == [0, 1, 2]
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    extent = ye.wall_extent(scene)
    assert extent["r_min"] == R_IN and extent["r_max"] == R_OUT
    assert extent["z_min"] == 0.0  # the floor plane, not the particles (they overlap it)
    assert extent["z_max"] == pytest.approx(scene.positions[:, 2].max() + RADIUS)
    for w, wall in enumerate(scene.walls):
        cells = np.flatnonzero(cd["wall_index"] == w)
        ids = sorted(
            {poly.GetCell(int(k)).GetPointId(m) for k in cells for m in range(poly.GetCell(int(k)).GetNumberOfPoints())}
        )
        p = pts[ids]
        r = np.hypot(p[:, 0], p[:, 1])
        phi = np.arctan2(p[:, 1], p[:, 0])
        assert phi.min() == pytest.approx(0.0, abs=1e-12)
        assert phi.max() == pytest.approx(WEDGE, rel=1e-12)
        if wall.type == "plane_z":
            np.testing.assert_allclose(p[:, 2], wall.position)
            assert r.min() == pytest.approx(R_IN) and r.max() == pytest.approx(R_OUT)
        else:
            np.testing.assert_allclose(r, wall.position, rtol=1e-12)
            assert p[:, 2].min() == extent["z_min"] and p[:, 2].max() == extent["z_max"]
        assert set(cd["angular_velocity [rad/s]"][cells]) == {wall.angular_velocity}
    # Polygon normals (right-hand rule) point into the material, like the "Normals" array.
    normals = vtk_to_numpy(poly.GetPointData().GetNormals())
    for k in range(poly.GetNumberOfCells()):
        ids = poly.GetCell(k).GetPointIds()
        a, b, c = (pts[ids.GetId(m)] for m in range(3))
        n = np.cross(b - a, c - b)
        assert np.dot(n, normals[ids.GetId(0)]) > 0
    # The rotating outer wall carries its surface velocity Omega e_z x x.
    vel = vtk_to_numpy(poly.GetPointData().GetArray("velocity [m/s]"))
    outer = poly.GetCell(int(np.flatnonzero(cd["wall_index"] == 2)[0])).GetPointId(0)
    np.testing.assert_allclose(vel[outer], OMEGA * np.array([-pts[outer][1], pts[outer][0], 0]))


def test_binary_and_ascii_agree(tmp_path):
    out = {}
    for binary in (True, False):
        scene = make_scene()
        d = tmp_path / ("bin" if binary else "ascii")
        scene.engines = base_engines() + [ye.VTKRecorder(d, every_steps=6, binary=binary)]
        scene.run(6)
        for name in ("particles_000006.vtu", "contacts_000006.vtu", "walls_000006.vtp"):
            text = (d / name).read_bytes()
            if binary:
                assert b'format="appended"' in text and b'encoding="raw"' in text
                assert b'format="ascii"' not in text
            else:
                assert b'format="ascii"' in text and b"<AppendedData" not in text
        out[binary] = {
            name: read(d / name) for name in ("particles_000006.vtu", "contacts_000006.vtu", "walls_000006.vtp")
        }
    for name, data in out[True].items():
        other = out[False][name]
        assert data.GetNumberOfPoints() == other.GetNumberOfPoints()
        np.testing.assert_allclose(
            vtk_to_numpy(data.GetPoints().GetData()), vtk_to_numpy(other.GetPoints().GetData()), rtol=1e-15
        )
        for getter in ("GetPointData", "GetCellData"):
            a, b = arrays(getattr(data, getter)()), arrays(getattr(other, getter)())
            assert a.keys() == b.keys()
            for key in a:
                np.testing.assert_allclose(a[key], b[key], rtol=1e-15, err_msg=key)


def test_binary_is_smaller(tmp_path):
    scene = make_scene()
    ye.write_particles_vtu(scene, tmp_path / "b.vtu")
    ye.write_particles_vtu(scene, tmp_path / "a.vtu", binary=False)
    assert (tmp_path / "b.vtu").stat().st_size < (tmp_path / "a.vtu").stat().st_size


def test_record_initial_state_and_optional_series(tmp_path):
    scene = make_scene()
    rec = ye.VTKRecorder(str(tmp_path), every_steps=3, contacts=False, walls=False)
    rec.record(scene)  # the initial state, before the first step
    scene.engines = base_engines() + [rec]
    scene.run(7)
    assert rec.steps == [0, 3, 6]
    assert [f for _, f in pvd_entries(tmp_path / "particles.pvd")] == [
        "particles_000000.vtu",
        "particles_000003.vtu",
        "particles_000006.vtu",
    ]
    assert pvd_entries(tmp_path / "particles.pvd")[0][0] == 0.0
    assert not list(tmp_path.glob("contacts*")) and not list(tmp_path.glob("walls*"))
    # Writing a step again replaces its entry.
    rec.record(scene)
    rec.record(scene)
    assert rec.steps == [0, 3, 6, 7]


def test_append_keeps_earlier_entries(tmp_path):
    scene = make_scene()
    scene.engines = base_engines() + [ye.VTKRecorder(tmp_path, every_steps=2)]
    scene.run(4)
    checkpoint = scene.get_state()
    scene.run(2)  # writes step 6, then the run "crashes"
    # Resumed from the checkpoint at step 4: entries 2 and 4 are kept, 6 and 8 are (re)written.
    resumed = make_scene()
    resumed.set_state(checkpoint)
    rec = ye.VTKRecorder(tmp_path, every_steps=2, append=True)
    resumed.engines = base_engines() + [rec]
    resumed.run(4)
    assert rec.steps == [2, 4, 6, 8]
    for series in ("particles", "contacts", "walls"):
        entries = pvd_entries(tmp_path / f"{series}.pvd")
        assert [t for t, _ in entries] == pytest.approx([k * scene.dt for k in (2, 4, 6, 8)])
    # Without append a new recorder starts a new collection.
    fresh = ye.VTKRecorder(tmp_path, every_steps=2)
    fresh.record(resumed)
    assert [f for _, f in pvd_entries(tmp_path / "particles.pvd")] == ["particles_000008.vtu"]


def test_one_shot_writers(tmp_path):
    scene = make_scene()
    dps = np.linspace(0, 1e-3, len(scene))
    ye.write_particles_vtu(scene, tmp_path / "p.vtu", displacement_per_second=dps)
    got = arrays(read(tmp_path / "p.vtu").GetPointData())
    np.testing.assert_array_equal(got["displacement_per_second [m/s]"], dps)
    ye.write_contacts_vtu(scene, tmp_path / "c.vtu", binary=False)
    assert read(tmp_path / "c.vtu").GetNumberOfCells() == 0  # no step yet: no contacts
    ye.write_walls_vtp(scene, tmp_path / "w.vtp", r_range=(0.0, 0.03), z_range=(0.0, 0.01), segments_per_turn=16)
    poly = read(tmp_path / "w.vtp")
    # Quarter turn at 16 segments per turn: 4 segments per wall; the plane reaching the axis is a
    # fan of triangles.
    cd = arrays(poly.GetCellData())
    assert list(np.bincount(cd["wall_index"])) == [4, 4, 4]
    plane = [k for k in range(poly.GetNumberOfCells()) if cd["wall_index"][k] == 0]
    assert {poly.GetCell(k).GetNumberOfPoints() for k in plane} == {3}
    entries = [(0.0, "a&b.vtu"), (1.5e-5, 'q"uote.vtu')]
    ye.write_pvd(tmp_path / "x.pvd", entries)
    assert ye.read_pvd(tmp_path / "x.pvd") == entries
    assert pvd_entries(tmp_path / "x.pvd") == entries
    assert ye.read_pvd(tmp_path / "missing.pvd") == []


def test_full_ring_closes(tmp_path):
    scene = make_scene()
    scene.wedge = 0.0  # not periodic: walls drawn over the full turn
    ye.write_walls_vtp(scene, tmp_path / "w.vtp", segments_per_turn=32)
    poly = read(tmp_path / "w.vtp")
    cd = arrays(poly.GetCellData())
    assert list(np.bincount(cd["wall_index"])) == [32, 32, 32]
    # A closed ring shares its first column: 32 columns of 2 points per wall, no duplicate seam.
    assert poly.GetNumberOfPoints() == 3 * 64


def test_bad_input(tmp_path):
    with pytest.raises(ye.ParameterError, match=r"VTKRecorder\.every_steps = 0 is invalid: must be >= 1"):
        ye.VTKRecorder(tmp_path, every_steps=0)
    rec = ye.VTKRecorder(tmp_path, every_steps=1)
    with pytest.raises(ye.ParameterError, match=r"VTKRecorder\.every_steps = -3 is invalid"):
        rec.every_steps = -3
    assert rec.every_steps == 1
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    with pytest.raises(
        ye.ParameterError, match=r"VTKRecorder\.directory = '.*a_file' is " r"invalid: exists and is not a directory"
    ):
        ye.VTKRecorder(blocker, every_steps=1)
    with pytest.raises(
        ye.ParameterError, match=r"VTKRecorder\.directory = '.*a_file/sub' is " r"invalid: cannot create it"
    ):
        ye.VTKRecorder(blocker / "sub", every_steps=1)
    # Every problem at once.
    with pytest.raises(ye.ParameterError) as e:
        ye.VTKRecorder(blocker / "sub", every_steps=0)
    assert "every_steps = 0" in str(e.value) and "directory" in str(e.value)
    assert issubclass(ye.ParameterError, ValueError)
    scene = make_scene()
    with pytest.raises(ye.ParameterError, match=r"write_particles_vtu: path = .* is invalid"):
        ye.write_particles_vtu(scene, tmp_path / "no_such_dir" / "p.vtu")
    with pytest.raises(ye.ParameterError, match=r"displacement_per_second must have shape"):
        ye.write_particles_vtu(scene, tmp_path / "p.vtu", displacement_per_second=np.zeros(2))
    with pytest.raises(ye.ParameterError, match=r"segments_per_turn = 2 is invalid"):
        ye.write_walls_vtp(scene, tmp_path / "w.vtp", segments_per_turn=2)
    with pytest.raises(ye.ParameterError, match=r"z_min < z_max"):
        ye.write_walls_vtp(scene, tmp_path / "w.vtp", z_range=(1.0, 1.0))


def test_write_failure_during_run(tmp_path):
    """A directory that disappears during the run (or a full disk) stops the run with an OSError
    naming the file, instead of silently losing output."""
    scene = make_scene()
    d = tmp_path / "gone"
    scene.engines = base_engines() + [ye.VTKRecorder(d, every_steps=1)]
    shutil.rmtree(d)
    with pytest.raises(ye.VTKWriteError, match=r"cannot write '.*particles_000001\.vtu'"):
        scene.run(1)
    assert issubclass(ye.VTKWriteError, OSError)
