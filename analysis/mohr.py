"""Ring-shear-tester quantities from a critical-state (steady-state) locus: Mohr circles.

Pure functions, stress compression positive, all stresses in [Pa], angles in [rad] unless
the name ends in ``_deg``. The locus tau(sigma) is treated as the yield locus of a ring
shear tester, with sigma the normal stress on the shear plane. From a split-bottom run we
only have the critical-state locus |tau|(p) with p the mean pressure, so every number here
is "from the critical-state locus" and identifies p with sigma — an approximation,
labelled as such in the report.

Constructions (Schulze, *Powders and Bulk Solids*, ch. 3; Jenike's flow function):

* consolidation (steady-state) Mohr circle: through the steady-state point
  (sigma_pre, tau(sigma_pre)) and tangent to the locus. Since the point lies on the locus
  the circle touches it there: its centre is on the normal to the locus,
  sigma_m = sigma_pre + tau tau', radius R = tau sqrt(1 + tau'^2); sigma_1,2 = sigma_m +- R;
* unconfined yield strength sigma_c: the circle through the origin (sigma_2 = 0) tangent
  to the locus, sigma_c = its sigma_1 = 2R. For the linear locus tau = c + sigma tan(phi)
  this is sigma_c = 2 c cos(phi) / (1 - sin(phi)); for a locus through the origin it is 0;
* flow function ffc = sigma_1 / sigma_c (inf when sigma_c = 0) and Jenike's classes;
* effective angle of internal friction phi_e: the line through the origin tangent to the
  consolidation circle, sin(phi_e) = R / sigma_m;
* linearised locus at the consolidation level: the tangent of the locus at sigma_pre, with
  angle phi_lin = atan(tau'), cohesion tau_c = its intercept at sigma = 0 and tensile
  strength sigma_t = tau_c / tan(phi_lin) (it cuts tau = 0 at sigma = -sigma_t); for a
  linear locus this is the locus itself.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

#: Jenike's flowability classes: (upper bound of ffc, name), checked in order.
FLOWABILITY_CLASSES = (
    (1.0, "not flowing"),
    (2.0, "very cohesive"),
    (4.0, "cohesive"),
    (10.0, "easy-flowing"),
    (math.inf, "free-flowing"),
)


@dataclass(frozen=True)
class PolynomialLocus:
    """Yield locus tau(sigma) = sum_k a_k sigma^k.

    ``coefficients`` = (a_0 [Pa], a_1 [1], a_2 [1/Pa], ...); ``name`` describes the form.
    """

    coefficients: tuple
    name: str = "polynomial"

    @classmethod
    def linear(cls, cohesion, slope):
        """tau = cohesion [Pa] + slope [1] * sigma."""
        return cls((float(cohesion), float(slope)), "linear")

    @classmethod
    def through_origin(cls, mu):
        """tau = mu [1] * sigma."""
        return cls((0.0, float(mu)), "through origin")

    @classmethod
    def quadratic(cls, mu, b, cohesion=0.0):
        """tau = cohesion [Pa] + mu [1] sigma + b [1/Pa] sigma^2."""
        return cls((float(cohesion), float(mu), float(b)), "quadratic")

    def tau(self, sigma):
        """Shear stress on the locus [Pa] at normal stress sigma [Pa]."""
        return np.polynomial.polynomial.polyval(sigma, self.coefficients)

    def slope(self, sigma):
        """d tau / d sigma [1] at sigma [Pa]."""
        der = np.polynomial.polynomial.polyder(self.coefficients)
        return np.polynomial.polynomial.polyval(sigma, der)


@dataclass(frozen=True)
class MohrCircle:
    """Mohr circle with centre ``center`` and ``radius`` on the sigma axis [Pa]."""

    center: float
    radius: float

    @property
    def sigma1(self):
        """Major principal stress [Pa]."""
        return self.center + self.radius

    @property
    def sigma2(self):
        """Minor principal stress [Pa]."""
        return self.center - self.radius


def steady_state_circle(locus, sigma_pre):
    """Consolidation Mohr circle through (sigma_pre, tau(sigma_pre)), tangent to the locus.

    Args:
        locus: :class:`PolynomialLocus`; sigma_pre: consolidation normal stress [Pa].

    Returns:
        :class:`MohrCircle`.

    Raises:
        ValueError: tau(sigma_pre) <= 0 (no circle).
    """
    t = float(locus.tau(sigma_pre))
    if not t > 0:
        raise ValueError(f"locus tau({sigma_pre:g} Pa) = {t:g} Pa must be > 0")
    s = float(locus.slope(sigma_pre))
    return MohrCircle(center=sigma_pre + t * s, radius=t * math.sqrt(1.0 + s * s))


def unconfined_yield_strength(locus, sigma_max=1e12):
    """Unconfined yield strength sigma_c [Pa]: Mohr circle through the origin tangent to
    the locus.

    The tangency point sigma_t solves sigma_t + tau tau' = tau sqrt(1 + tau'^2) (the normal
    at the tangency point passes through the centre at distance R from the origin);
    sigma_c = 2 tau(sigma_t) sqrt(1 + tau'(sigma_t)^2). A locus with tau(0) <= 0 (through or
    below the origin) gives 0.

    Args:
        locus: :class:`PolynomialLocus`.
        sigma_max: search limit for the tangency point [Pa].

    Returns:
        (sigma_c, circle): sigma_c [Pa] (NaN if no tangency point is found below
        sigma_max) and the :class:`MohrCircle` (None when sigma_c is 0 or NaN).
    """
    t0 = float(locus.tau(0.0))
    if t0 <= 0:
        return 0.0, None

    def g(s):
        t, d = float(locus.tau(s)), float(locus.slope(s))
        return s + t * d - t * math.sqrt(1.0 + d * d)

    hi = max(t0, 1e-12)
    while g(hi) <= 0:
        if hi > sigma_max or float(locus.tau(hi)) <= 0:
            return float("nan"), None
        hi *= 2.0
    s_t = optimize.brentq(g, 0.0, hi, xtol=1e-12 * hi, rtol=1e-14, maxiter=500)
    t, d = float(locus.tau(s_t)), float(locus.slope(s_t))
    radius = t * math.sqrt(1.0 + d * d)
    return 2.0 * radius, MohrCircle(center=radius, radius=radius)


def effective_friction_angle(circle):
    """Effective angle of internal friction phi_e [rad]: sin(phi_e) = R / sigma_m."""
    if not circle.center > 0:
        return float("nan")
    return math.asin(min(1.0, circle.radius / circle.center))


def linearised_locus(locus, sigma_pre):
    """Tangent of the locus at sigma_pre: (cohesion tau_c [Pa], slope tan(phi_lin) [1])."""
    s = float(locus.slope(sigma_pre))
    return float(locus.tau(sigma_pre)) - s * sigma_pre, s


def tensile_strength(cohesion, slope):
    """Tensile strength sigma_t [Pa] of the line tau = cohesion + slope sigma.

    The magnitude of its intercept with tau = 0 on the tensile side, cohesion / slope;
    0 when cohesion <= 0 (the line cuts the axis on the compressive side) and NaN when
    slope <= 0.
    """
    if cohesion <= 0:
        return 0.0
    if not slope > 0:
        return float("nan")
    return cohesion / slope


def flow_function(sigma1, sigma_c):
    """ffc = sigma_1 / sigma_c [1]; inf when sigma_c == 0, NaN when undefined."""
    if not (math.isfinite(sigma1) and math.isfinite(sigma_c)) or sigma_c < 0:
        return float("nan")
    if sigma_c == 0:
        return math.inf
    return sigma1 / sigma_c


def flowability_class(ffc):
    """Jenike's class of ffc: ffc < 1 'not flowing', 1-2 'very cohesive', 2-4 'cohesive',
    4-10 'easy-flowing', > 10 (and inf) 'free-flowing'; 'undefined' for NaN."""
    if ffc is None or math.isnan(ffc):
        return "undefined"
    for upper, name in FLOWABILITY_CLASSES:
        if ffc < upper:
            return name
    return FLOWABILITY_CLASSES[-1][1]


def ffc_text(ffc, lower=None, upper=None, determined=None):
    """ffc for a table: '∞', 'v (lo–hi)' with the range from the cohesion's error, or '> lo'
    when the cohesion is not significant (analysis.consolidation.ffc_range)."""

    def num(x):
        return "∞" if x is not None and math.isinf(x) else ("–" if x is None or math.isnan(x) else f"{x:.3g}")

    if ffc is None:  # JSON null: infinite
        return "∞"
    if determined is False:
        return f"> {num(lower)} (c not significant)"
    if lower is not None and upper is not None:
        return f"{num(ffc)} ({num(lower)}–{num(upper)})"
    return num(ffc)


def ring_shear_tester(locus, sigma_pre, bulk_density=float("nan")):
    """All ring-shear-tester numbers at one consolidation level.

    Args:
        locus: :class:`PolynomialLocus` (the critical-state locus).
        sigma_pre: consolidation (pre-shear) normal stress [Pa].
        bulk_density: bulk density at that level [kg/m^3], copied into the result.

    Returns:
        dict with sigma_pre, tau_pre, sigma1, sigma2, sigma_c, tensile_strength, cohesion
        [Pa]; ffc [1] (inf when sigma_c = 0); flowability (Jenike class); phi_e_deg,
        phi_lin_deg [deg]; bulk_density [kg/m^3].
    """
    circle = steady_state_circle(locus, sigma_pre)
    sigma_c, _ = unconfined_yield_strength(locus)
    cohesion, slope = linearised_locus(locus, sigma_pre)
    ffc = flow_function(circle.sigma1, sigma_c)
    return {
        "sigma_pre": float(sigma_pre),
        "tau_pre": float(locus.tau(sigma_pre)),
        "sigma1": circle.sigma1,
        "sigma2": circle.sigma2,
        "sigma_c": sigma_c,
        "ffc": ffc,
        "flowability": flowability_class(ffc),
        "phi_e_deg": math.degrees(effective_friction_angle(circle)),
        "phi_lin_deg": math.degrees(math.atan(slope)),
        "cohesion": cohesion,
        "tensile_strength": tensile_strength(cohesion, slope),
        "bulk_density": float(bulk_density),
    }
