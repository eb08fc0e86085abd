"""The stress-balance check (scenarios/stress_balance.py): the averager's coarse-grained stress
against the torque and the weight the walls carry, measured from the contact list.

Synthetic fields test the integrals exactly; one small sheared run tests the balance itself.
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from scenarios import stress_balance as bal  # noqa: E402

PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scenarios" / "stress_balance.py")


def grid_fields(sigma_of, rho=1500.0, r=(0.02, 0.06, 41), z=(0.0, 0.03, 31)):
    rr = np.linspace(*r)
    zz = np.linspace(*z)
    R, Z = np.meshgrid(rr, zz, indexing="ij")
    sigma = np.zeros(R.shape + (3, 3))
    for (a, b), f in sigma_of.items():
        sigma[..., a, b] = f(R, Z)
    return dict(r=rr, z=zz, sigma=sigma, density=np.full(R.shape, rho))


def test_field_torque_of_a_uniform_shear_stress_is_theta_R2_sigma_H():
    f = grid_fields({(1, 0): lambda R, Z: 7.0 + 0 * R})
    theta, R = math.radians(30), 0.0437  # between grid columns: linear interpolation
    assert bal.field_torque(f, theta, R) == pytest.approx(theta * R * R * 7.0 * 0.03, rel=1e-12)
    # the other index order is a separate component
    assert bal.field_torque(f, theta, R, (0, 1)) == 0.0


def test_field_torque_of_stress_falling_as_one_over_r_squared_is_the_same_at_every_radius():
    # σ_φr = T / (Θ r² H): the torque transmitted through every cylinder is T.
    theta, T, H = math.radians(30), 2.5e-3, 0.03
    f = grid_fields({(1, 0): lambda R, Z: T / (theta * R * R * H)}, r=(0.02, 0.06, 401))
    for R in (0.025, 0.04, 0.055):
        assert bal.field_torque(f, theta, R) == pytest.approx(T, rel=1e-4)


def test_field_vertical_of_a_hydrostatic_column_balances_its_weight():
    rho, g, H = 1500.0, bal.GRAVITY, 0.03
    f = grid_fields({(2, 2): lambda R, Z: rho * g * (H - Z)}, rho=rho)
    theta = math.radians(30)
    for z0 in (0.005, 0.0123, 0.02):
        up, weight = bal.field_vertical(f, theta, z0)
        expect = g * rho * (H - z0) * theta * 0.5 * (0.06**2 - 0.02**2)
        assert weight == pytest.approx(expect, rel=1e-12)
        assert up == pytest.approx(expect, rel=2e-3)  # trapezoid in r of σ r: exact; z0 interpolated


def test_wall_forces_take_the_force_on_the_mobile_particle_whichever_side_it_is():
    kinds = np.array([0, 0, 1, 2], dtype=np.uint8)  # ids 0, 1 mobile; 2 static; 3 rotating wall particle
    contacts = dict(
        id_i=np.array([0, 2, 0, 1]),
        id_j=np.array([1, 0, -1, 3]),
        point=np.array([[1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]], float),
        force=np.array([[9, 9, 9], [0, 1, 0], [0, 2, 0], [0, 3, 5]], float),
    )
    pts, fs = bal.wall_forces(contacts, kinds)
    # the mobile–mobile contact is left out; the wall-particle-first contact is turned round
    assert sorted(map(tuple, fs)) == sorted([(0, 2, 0), (0, 3, 5), (0, -1, 0)])
    s = bal.wall_sample(pts, fs, radii=np.array([10.0]), heights=np.array([-1.0]), width=1e-3)
    assert s["torque_total"] == pytest.approx(3 * 2 + 4 * 3 - 2 * 1)  # (c × F)_z = x F_y
    assert s["torque"][0] == pytest.approx(s["torque_total"])
    assert s["fz_above"][0] == pytest.approx(5.0)


def test_smooth_below_is_the_gaussian_step():
    assert bal.smooth_below(0.0, 0.0, 1.0) == pytest.approx(0.5)
    assert bal.smooth_below(-5.0, 0.0, 1.0) == pytest.approx(1.0)
    assert bal.smooth_below(1.0, 0.0, 1.0) == pytest.approx(0.5 * math.erfc(1 / math.sqrt(2)))


def test_mean_and_error_from_blocks():
    x = np.concatenate([np.full(10, 1.0), np.full(10, 3.0), np.full(10, 1.0), np.full(10, 3.0)])
    m, e = bal.mean_and_error(x[:, None])
    assert m[0] == pytest.approx(2.0)
    assert e[0] == pytest.approx(np.std([1, 3, 1, 3], ddof=1) / 2)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--radii", "5"], "--radii"),
        (["--radii", "abc"], "--radii"),
        (["--heights", "-1"], "--heights"),
        (["--param", "friction"], "NAME=VALUE"),
        (["--param", "nonsense=1"], "unknown"),
        (["--param", "friction=-1"], "friction"),
        (["--threads", "x"], "threads"),
    ],
)
def test_bad_input_is_refused_with_the_parameter_named(tmp_path, args, message):
    res = subprocess.run(
        [PY, SCRIPT, "--preset", "smoke", "--out", str(tmp_path / "o"), "--quiet"] + args,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2
    assert message in res.stderr
    assert not (tmp_path / "o").exists()  # nothing half-written


@pytest.fixture(scope="module")
def smoke_balance(tmp_path_factory):
    out = tmp_path_factory.mktemp("balance") / "run"
    # The smoke cell, frictionless contacts: the full and the paper's stress are the same tensor.
    res = subprocess.run(
        [PY, SCRIPT, "--preset", "smoke", "--out", str(out), "--quiet", "--threads", "0", "--param", "friction=0"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert res.returncode == 0, res.stderr
    return json.loads((out / "stress_balance.json").read_text())


def test_smoke_cell_weight_is_carried_by_the_stress_and_the_walls(smoke_balance):
    # Weight balance of the slab above z0: 1.2 % measured (20 snapshots of a short run).
    for e in smoke_balance["vertical"]:
        assert e["ratio"] == pytest.approx(1.0, abs=0.03), e
        # frictionless: the full stress is the paper's normal-force stress, up to the O(v dt) of
        # the contact normal that Scene.contacts() recomputes from the current positions
        assert e["stress_below"] == pytest.approx(e["stress_below_normal_forces"], rel=1e-3)


def test_smoke_cell_torque_through_the_cylinders_matches_the_wall_torque(smoke_balance):
    # The cylinder that carries the largest torque (5 % off in the smoke run; the quick preset
    # closes within 0.0-1.5 % at the cylinders through the band). Elsewhere the static inner wall
    # and bottom nearly cancel, and 20 snapshots of a small cell do not resolve the difference.
    e = max(smoke_balance["torque"], key=lambda e: abs(e["wall"]))
    assert e["ratio"] == pytest.approx(1.0, abs=0.15), e
    assert e["field"] == pytest.approx(e["field_normal_forces"], rel=1e-3)


def test_smoke_cell_radial_forces_balance(smoke_balance):
    # σ_rr on the cylinder faces, the hoop stress σ_φφ and the bottom's radial forces: ≤ 1.5 % of
    # the force on one face in the smoke run.
    for e in smoke_balance["radial"]:
        assert abs(e["relative_residual"]) < 0.05, e


def test_field_radial_of_a_lame_stress_field_is_in_equilibrium():
    # σ_rr = A + B/r², σ_φφ = A − B/r² solves d(r σ_rr)/dr = σ_φφ: no net force on any ring sector;
    # a uniform σ_rr alone (no hoop stress) pushes the sector inward by 2 sin(Θ/2) A H (R_b − R_a).
    A, B, H, theta = 300.0, 0.05, 0.03, math.radians(30)
    f = grid_fields({(0, 0): lambda R, Z: A + B / R**2, (1, 1): lambda R, Z: A - B / R**2}, r=(0.02, 0.06, 801))
    f["v_phi"] = np.zeros_like(f["density"])
    stress, centripetal, scale = bal.field_radial(f, theta, 0.025, 0.05)
    assert centripetal == 0.0
    assert abs(stress) < 1e-5 * scale
    g = grid_fields({(0, 0): lambda R, Z: A + 0 * R}, r=(0.02, 0.06, 801))
    g["v_phi"] = np.zeros_like(g["density"])
    stress, _, _ = bal.field_radial(g, theta, 0.025, 0.05)
    assert stress == pytest.approx(-2 * math.sin(theta / 2) * A * H * 0.025, rel=1e-9)


def test_field_radial_centripetal_force_of_a_rigid_rotation():
    rho, omega, theta, H = 1500.0, 0.3, math.radians(30), 0.03
    f = grid_fields({}, rho=rho, r=(0.02, 0.06, 801))
    R = np.linspace(0.02, 0.06, 801)[:, None] * np.ones((1, 31))
    f["v_phi"] = omega * R
    _, centripetal, _ = bal.field_radial(f, theta, 0.03, 0.05)
    expect = -2 * math.sin(theta / 2) * rho * omega**2 * H * (0.05**3 - 0.03**3) / 3
    assert centripetal == pytest.approx(expect, rel=1e-5)


def test_wall_sample_projects_forces_on_the_wedge_bisector():
    theta = math.radians(30)
    # A radial unit force at φ = Θ/2 counts fully; at φ = 0 by cos(Θ/2); a contact at φ = Θ + 0.1
    # (across the seam) is rotated into the wedge first.
    phis = np.array([theta / 2, 0.0, theta + 0.1])
    pts = np.column_stack([0.05 * np.cos(phis), 0.05 * np.sin(phis), np.zeros(3)])
    fs = np.column_stack([np.cos(phis), np.sin(phis), np.zeros(3)])
    s = bal.wall_sample(pts, fs, radii=np.array([1.0]), heights=np.array([1.0]), width=1e-3, wedge=theta)
    expect = 1.0 + math.cos(theta / 2) + math.cos(0.1 - theta / 2)
    assert s["f_bisector"][0] == pytest.approx(expect, rel=1e-12)
    assert s["torque"][0] == pytest.approx(0.0, abs=1e-15)


def test_momentum_rate_of_a_spinning_up_ring():
    # Two particles at r = 0.05 m and 0.08 m; between the snapshots (2 s apart) their v_phi grows by
    # 0.1 m/s: dL/dt inside R = 0.06 m counts only the inner one (and its spin).
    theta = math.radians(30)
    pos = np.array([[0.05, 0.0, 0.01], [0.08, 0.0, 0.02]])
    mass, radius = np.array([2.0, 3.0]), np.array([1e-3, 1e-3])
    zero = np.zeros((2, 3))
    first = bal.momentum_sample(pos, zero, zero, mass, radius, np.array([0.06]), np.array([0.015]), 1e-4, theta)
    vel = np.array([[0.0, 0.1, 0.0], [0.0, 0.1, 0.05]])
    spin = np.array([[0.0, 0.0, 4.0], [0.0, 0.0, 0.0]])
    last = bal.momentum_sample(pos, vel, spin, mass, radius, np.array([0.06]), np.array([0.015]), 1e-4, theta)
    rate = bal.momentum_rate(first, last, 1.0, 3.0)
    assert rate["torque"][0] == pytest.approx((2.0 * 0.05 * 0.1 + 0.4 * 2.0 * 1e-6 * 4.0) / 2.0)
    assert rate["fz_above"][0] == pytest.approx(3.0 * 0.05 / 2.0)
    # at φ = 0 the bisector is Θ/2 away: a tangential velocity has the component −v_phi sin(−Θ/2)
    assert rate["f_bisector"][0] == pytest.approx(2.0 * 0.1 * math.sin(theta / 2) / 2.0)
