"""Mohr-circle (ring-shear-tester) constructions of analysis.mohr against hand-derived
cases. The reference values come from the textbook Mohr–Coulomb relations (independent of
the tangency construction the code uses):

* unconfined yield strength of tau = c + sigma tan(phi): sigma_c = 2 c tan(45 deg + phi/2)
  (Terzaghi's q_u); equal to 2 c cos(phi) / (1 - sin(phi));
* principal stresses on a Mohr–Coulomb line: sigma1 = sigma2 tan^2(45 + phi/2)
  + 2 c tan(45 + phi/2), and the circle with centre s has radius s sin(phi) + c cos(phi).
"""

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

from analysis import mohr  # noqa: E402
from analysis.output import jsonable  # noqa: E402

PHI = math.radians(30.0)
C = 100.0  # Pa


@pytest.fixture
def mc_line():
    return mohr.PolynomialLocus.linear(C, math.tan(PHI))


def test_unconfined_yield_strength_of_linear_locus(mc_line):
    # 2 c tan(60 deg) = 346.410 Pa; also 2 c cos(phi)/(1 - sin(phi))
    sigma_c, circle = mohr.unconfined_yield_strength(mc_line)
    assert sigma_c == pytest.approx(2 * C * math.tan(math.radians(60.0)), rel=1e-9)
    assert sigma_c == pytest.approx(346.4102, rel=1e-6)
    assert sigma_c == pytest.approx(2 * C * math.cos(PHI) / (1 - math.sin(PHI)), rel=1e-9)
    assert circle.sigma2 == pytest.approx(0.0, abs=1e-9)


def test_steady_state_circle_of_linear_locus(mc_line):
    sigma_pre = 1000.0
    circle = mohr.steady_state_circle(mc_line, sigma_pre)
    # tangency at sigma_pre: centre s = (sigma_pre + c sin cos) / cos^2 = 1391.068 Pa
    s = (sigma_pre + C * math.sin(PHI) * math.cos(PHI)) / math.cos(PHI) ** 2
    assert circle.center == pytest.approx(s, rel=1e-12)
    assert circle.center == pytest.approx(1391.068, rel=1e-6)
    assert circle.radius == pytest.approx(s * math.sin(PHI) + C * math.cos(PHI), rel=1e-12)
    k = math.tan(math.radians(60.0))
    assert circle.sigma1 == pytest.approx(circle.sigma2 * k * k + 2 * C * k, rel=1e-12)
    assert circle.sigma1 == pytest.approx(2173.205, rel=1e-6)
    assert circle.sigma2 == pytest.approx(608.931, rel=1e-5)


def test_ring_shear_tester_numbers_of_linear_locus(mc_line):
    q = mohr.ring_shear_tester(mc_line, 1000.0, bulk_density=1234.0)
    assert q["tau_pre"] == pytest.approx(C + 1000.0 * math.tan(PHI))
    assert q["ffc"] == pytest.approx(2173.205 / 346.4102, rel=1e-5)  # 6.2735
    assert q["flowability"] == "easy-flowing"
    # sin(phi_e) = R / s = 782.137 / 1391.068 -> 34.21 deg (> phi_lin: cohesion)
    assert q["phi_e_deg"] == pytest.approx(math.degrees(math.asin(782.1367 / 1391.0684)), rel=1e-6)
    assert q["phi_e_deg"] == pytest.approx(34.21, abs=0.01)
    assert q["phi_lin_deg"] == pytest.approx(30.0)
    assert q["cohesion"] == pytest.approx(C)
    assert q["tensile_strength"] == pytest.approx(C / math.tan(PHI))  # 173.2 Pa
    assert q["bulk_density"] == 1234.0


def test_locus_through_origin_has_no_unconfined_strength():
    loc = mohr.PolynomialLocus.through_origin(0.15)
    q = mohr.ring_shear_tester(loc, 300.0)
    assert q["sigma_c"] == 0.0
    assert math.isinf(q["ffc"])
    assert q["flowability"] == "free-flowing"
    # a cohesionless line: phi_e = phi_lin = atan(mu)
    assert q["phi_e_deg"] == pytest.approx(math.degrees(math.atan(0.15)), rel=1e-12)
    assert q["phi_lin_deg"] == pytest.approx(math.degrees(math.atan(0.15)), rel=1e-12)
    assert q["tensile_strength"] == 0.0
    assert jsonable(q)["ffc"] is None


def _brute_force_sigma_c(locus):
    """Circle centred at (R, 0) through the origin touching the curve: bisection on R of
    min distance(curve, centre) - R, the curve sampled densely."""
    s = np.linspace(0.0, 5000.0, 200001)
    t = locus.tau(s)
    lo, hi = 1e-6, 5000.0
    for _ in range(80):
        R = 0.5 * (lo + hi)
        gap = np.min(np.hypot(s - R, t)) - R
        lo, hi = (R, hi) if gap > 0 else (lo, R)
    return 2 * 0.5 * (lo + hi)


@pytest.mark.parametrize("coef", [(50.0, 0.3, 1e-4), (50.0, 0.5, -2e-5), (20.0, 0.2, 0.0)])
def test_unconfined_yield_strength_of_curved_locus(coef):
    loc = mohr.PolynomialLocus(coef, "test")
    sigma_c, _ = mohr.unconfined_yield_strength(loc)
    assert sigma_c == pytest.approx(_brute_force_sigma_c(loc), rel=1e-4)


def test_upward_bending_locus_through_origin():
    # tau = mu p + b p^2 (adhesive runs): no strength at p = 0 -> sigma_c = 0
    loc = mohr.PolynomialLocus.quadratic(0.15, 2e-4)
    assert mohr.unconfined_yield_strength(loc)[0] == 0.0
    c, m = mohr.linearised_locus(loc, 400.0)
    assert m == pytest.approx(0.15 + 2 * 2e-4 * 400.0)
    assert c == pytest.approx(-2e-4 * 400.0**2)  # negative: no tensile strength
    assert mohr.tensile_strength(c, m) == 0.0


@pytest.mark.parametrize(
    "ffc,name",
    [
        (0.5, "not flowing"),
        (1.5, "very cohesive"),
        (3.0, "cohesive"),
        (7.0, "easy-flowing"),
        (20.0, "free-flowing"),
        (math.inf, "free-flowing"),
        (float("nan"), "undefined"),
        (2.0, "cohesive"),
        (10.0, "free-flowing"),
    ],
)
def test_jenike_flowability_classes(ffc, name):
    assert mohr.flowability_class(ffc) == name


def test_invalid_inputs():
    with pytest.raises(ValueError, match="must be > 0"):
        mohr.steady_state_circle(mohr.PolynomialLocus.linear(-10.0, 0.1), 10.0)
    assert math.isinf(mohr.flow_function(100.0, 0.0))
    assert math.isnan(mohr.flow_function(100.0, float("nan")))


def _linear_locus(c, c_err, m=0.3):
    from types import SimpleNamespace
    from analysis.locus import Fit

    return SimpleNamespace(
        linear=Fit(
            "tau = c + m p",
            {"intercept": c, "slope": m},
            {"intercept": c_err, "slope": 0.01},
            {"intercept": c_err, "slope": 0.01},
            0.9,
            16,
        )
    )


def test_ffc_of_an_insignificant_cohesion_is_only_a_lower_bound():
    """c = 1.2 ± 184 Pa (a 16-point fit of a free-flowing run): no class, ffc > σ1/σ_c(c + 2σ)."""
    from analysis.consolidation import ffc_range

    sigma1 = 400.0
    r = ffc_range(_linear_locus(1.2, 184.0), "linear", sigma1, 81.0)
    assert r["ffc_determined"] is False and math.isinf(r["ffc_upper"])
    sigma_c_hi, _ = mohr.unconfined_yield_strength(mohr.PolynomialLocus.linear(1.2 + 2 * 184.0, 0.3))
    assert r["ffc_lower"] == pytest.approx(sigma1 / sigma_c_hi)
    assert r["flowability"] == f"undetermined (ffc > {r['ffc_lower']:.3g})"
    assert mohr.ffc_text(81.0, r["ffc_lower"], r["ffc_upper"], False).startswith("> ")


def test_ffc_range_of_a_significant_cohesion_brackets_the_value():
    from analysis.consolidation import ffc_range

    sigma1 = 400.0
    r = ffc_range(_linear_locus(100.0, 10.0), "linear", sigma1, float("nan"))
    sc = {c: mohr.unconfined_yield_strength(mohr.PolynomialLocus.linear(c, 0.3))[0] for c in (80.0, 100.0, 120.0)}
    assert r["ffc_determined"] is True and "flowability" not in r
    assert r["ffc_lower"] == pytest.approx(sigma1 / sc[120.0]) and r["ffc_upper"] == pytest.approx(sigma1 / sc[80.0])
    assert r["ffc_lower"] < sigma1 / sc[100.0] < r["ffc_upper"]
    # a lower bound above 10 decides the class even without a significant cohesion
    r = ffc_range(_linear_locus(0.5, 1.0, m=0.2), "linear", 400.0, 900.0)
    assert r["ffc_determined"] is False and r["flowability"] == "free-flowing"
    assert ffc_range(_linear_locus(100.0, 10.0), "origin", sigma1, 3.0) == {}
