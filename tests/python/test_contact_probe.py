"""The kernel probes from Python reproduce the analytic quasi-static cycle (docs/PHYSICS.md §2.10).

Expected values are closed forms worked out from the three straight branches of the law, for two
spheres of radius a = 1 mm (a12 = 1 mm), k1 = 100 N/m, kp = 500 N/m, φf = 0.05:
δ* = kp/(kp − k1) φf a12 = 6.25e-5 m; for δmax = δa = δ*/2, k2 = 300 N/m and δ0 = (2/3) δa.
"""
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
import yade_ext as ye  # noqa: E402

A = 1e-3
FLOW = 6.25e-5
PEAK = FLOW / 2
K2, DELTA0 = 300.0, 2.0 / 3.0 * PEAK


def path(vertices, step):
    """Piecewise-linear overlaps through the vertices (hit exactly), steps of at most `step`."""
    out = [np.array([vertices[0]])]
    for a, b in zip(vertices[:-1], vertices[1:]):
        n = max(1, math.ceil(abs(b - a) / step))
        out.append(a + (b - a) * np.arange(1, n + 1) / n)
    return np.concatenate(out)


@pytest.fixture
def two_spheres():
    """Two 1 mm spheres of the paper's material, without viscosity; kc set per test."""

    def make(kc=0.0, **kw):
        return ye.HystereticAdhesiveMat(adhesion_stiffness=kc, normal_viscosity=0.0, **kw)

    return make


def test_quasi_static_cycle_without_adhesion(two_spheres):
    d = path([0, PEAK, 0], PEAK / 1000)
    fn, dmax = ye.normal_force_path(two_spheres(0), d, A, A)
    top = int(np.argmax(d))
    load, unload = slice(1, top + 1), slice(top, None)
    np.testing.assert_allclose(fn[load], 100 * d[load], rtol=1e-12)  # k1 δ
    above = unload.start + np.nonzero(d[unload] > DELTA0 * (1 + 1e-9))[0]
    below = unload.start + np.nonzero(d[unload] < DELTA0 * (1 - 1e-9))[0]
    np.testing.assert_allclose(fn[above], K2 * (d[above] - DELTA0), rtol=1e-9, atol=1e-15)
    assert np.all(fn[below] == 0)
    np.testing.assert_allclose(dmax[: top + 1], d[: top + 1])  # δmax follows virgin loading
    assert dmax[-1] == 0  # history erased at δ = 0


def test_adhesive_cycle_minimum_and_dissipated_work(two_spheres):
    kc = 200.0
    d = path([0, PEAK, 0], PEAK / 20000)
    fn, _ = ye.normal_force_path(two_spheres(kc), d, A, A)
    delta_min = K2 * DELTA0 / (K2 + kc)  # where k2 (δ − δ0) meets −kc δ: 1.25e-5 m
    assert fn.min() == pytest.approx(-kc * delta_min, rel=1e-3)
    # Loop = triangle (0,0), (δa, k1 δa), (δmin, −kc δmin): area ½ δa δmin (k1 + kc).
    work = np.sum(0.5 * (fn[1:] + fn[:-1]) * np.diff(d))
    assert work == pytest.approx(0.5 * PEAK * delta_min * (100 + kc), rel=2e-4)
    assert work == pytest.approx(0.5 * (100 * PEAK + kc * delta_min) * DELTA0, rel=2e-4)
    assert abs(fn[-2]) <= kc * d[-2] * (1 + 1e-12)  # f → 0 with δ on −kc δ


def test_reload_after_adhesive_branch(two_spheres):
    kc, delta_b = 200.0, 6.25e-6
    # The line through (δb, −kc δb) of the family k2(δm)(δ − (1 − k1/k2)δm), k2 = k1 + K δm:
    # K δm² − K δb δm − (k1 + kc) δb = 0.
    K = 400 / FLOW
    delta_m = 0.5 * (delta_b + math.sqrt(delta_b**2 + 4 * (100 + kc) * delta_b / K))
    d = path([0, PEAK, delta_b, 0.99 * delta_m], PEAK / 20000)
    fn, dmax = ye.normal_force_path(two_spheres(kc), d, A, A)
    start = int(np.argmax(d)) + int(np.argmin(d[np.argmax(d) :])) + 1
    line = -kc * delta_b + (100 + K * delta_m) * (d[start:] - delta_b)
    assert np.abs(fn[start:] - line).max() < 1e-3 * kc * delta_b
    assert dmax[-1] == pytest.approx(delta_m, rel=1e-3)


def test_limit_branch_loading_and_unloading(two_spheres):
    d = path([0, 1.6 * FLOW, 1.2 * FLOW, 1.9 * FLOW, 1.1 * FLOW], FLOW / 500)
    fn, _ = ye.normal_force_path(two_spheres(0), d, A, A)
    first = int(np.argmax(d >= FLOW))
    np.testing.assert_allclose(fn[first:], 500 * (d[first:] - 0.05 * A), rtol=1e-10)
    np.testing.assert_allclose(fn[:first], 100 * d[:first], rtol=1e-12)


def test_wall_contact_has_double_contact_radius(two_spheres):
    # radius_j = inf: a12 = 2a, so δ* = 1.25e-4 m and δ0 → φf · 2a = 1e-4 m beyond it.
    d = path([0, 1.5 * 2 * FLOW, 0], FLOW / 500)
    fn, _ = ye.normal_force_path(two_spheres(0), d, A, math.inf)
    top = int(np.argmax(d))
    beyond = top + np.nonzero(d[top:] > 1e-4)[0]
    np.testing.assert_allclose(fn[beyond], 500 * (d[beyond] - 1e-4), rtol=1e-10)
    assert np.all(np.isfinite(fn))
    virgin = slice(1, int(np.argmax(d > 2 * FLOW)))  # below δ* = 2 FLOW: k1 δ
    np.testing.assert_allclose(fn[virgin], 100 * d[virgin], rtol=1e-12)


def test_viscous_term_is_linear_in_the_approach_rate():
    mat = ye.HystereticAdhesiveMat(adhesion_stiffness=200, normal_viscosity=2e-3)
    still = ye.HystereticAdhesiveMat(adhesion_stiffness=200, normal_viscosity=0)
    d = path([0, PEAK, 0.2 * PEAK], PEAK / 500)
    rate = np.gradient(d) / 1e-6
    fn, _ = ye.normal_force_path(mat, d, A, A, 1e-6, rate)
    f0, _ = ye.normal_force_path(still, d, A, A, 1e-6, rate)
    inside = d > 0
    np.testing.assert_allclose(fn[inside] - f0[inside], 2e-3 * rate[inside], rtol=1e-9, atol=1e-16)


def test_contact_probe_coulomb_sliding_and_swap():
    kc, mu = 100.0, 0.3
    mat = ye.HystereticAdhesiveMat(
        adhesion_stiffness=kc, static_friction=mu, dynamic_friction=mu, normal_viscosity=0, tangential_viscosity=0
    )
    delta = PEAK
    # Load along the line of centres, then shear sphere i along x at 1 m/s at constant overlap.
    d_load = path([0, delta], delta / 200)[1:]
    n_shear = 400
    z = np.concatenate([2 * A - d_load, np.full(n_shear, 2 * A - delta)])
    xi = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    xj = np.zeros_like(xi)
    vi = np.zeros_like(xi)
    vi[len(d_load) :, 0] = 1.0
    r = ye.contact_probe(mat, A, A, xi, xj, 1e-6, velocities_i=vi)
    assert r["overlap"] == pytest.approx(np.concatenate([d_load, np.full(n_shear, delta)]))
    fn = r["normal_force"][-1]
    assert fn == pytest.approx(100 * delta)
    ft = np.linalg.norm(r["tangential_force"][-1])
    assert ft == pytest.approx(mu * (fn + kc * delta), rel=1e-12)  # shifted Coulomb reference
    assert r["tangential_force"][-1][0] < 0  # opposes the slip
    # i ↔ j swap: the force on the other sphere is exactly opposite.
    s = ye.contact_probe(mat, A, A, xj, xi, 1e-6, velocities_j=vi)
    np.testing.assert_allclose(s["force"], -r["force"], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(s["torque_i"], r["torque_j"], rtol=1e-12, atol=1e-21)


def test_probe_input_errors(two_spheres):
    mat = two_spheres(0)
    with pytest.raises(ye.ParameterError, match="radius_i = 0 is invalid: must be > 0"):
        ye.normal_force_path(mat, [1e-5], 0.0, A)
    with pytest.raises(ye.ParameterError, match="dt = -1 is invalid"):
        ye.normal_force_path(mat, [1e-5], A, A, -1.0)
    with pytest.raises(ye.ParameterError, match=r"overlaps\[1\].*must be < the smaller radius"):
        ye.normal_force_path(mat, [1e-5, 2e-3], A, A)
    with pytest.raises(ye.ParameterError, match="approach_velocities has 1 entries, expected 2"):
        ye.normal_force_path(mat, [1e-5, 2e-5], A, A, 1e-6, [0.0])
    with pytest.raises(ye.ParameterError, match="not finite"):
        ye.normal_force_path(mat, [1e-5, math.nan], A, A)
    with pytest.raises(TypeError):
        ye.normal_force_path("steel", [1e-5], A, A)
