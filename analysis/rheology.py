"""Element tests (periodic simple shear, ``scenarios/simple_shear.py``): loading, series and μ(I) fits.

A set of element-test run directories is grouped into series of the same material and protocol
(every parameter except the rate and the run length); each series with at least
``MIN_RATES_FOR_MU_FIT`` inertial numbers gets the two usual fits of the μ(I) rheology
(docs/PHYSICS.md §11):

- μ(I) = μ_s + (μ_2 − μ_s)/(1 + I_0/I)  (Jop, Forterre & Pouliquen 2006; ``jop``);
- μ(I) = μ_0 + a I^α                     (``power``);

and φ(I) = φ_0 − b I from ``MIN_RATES_FOR_PHI_FIT`` rates on (da Cruz et al. 2005). Weighted least
squares with the runs' block errors (absolute: the errors are the runs' own), parameter errors
from the covariance, χ²/dof reported. A split-bottom analysis (``yield_locus.csv`` and
``summary.json`` of ``python3 -m analysis``) can be laid over it at the same inertial number:
its local I is converted to the element test's engineering shear rate du_x/dy (×2 when the
split-bottom strain rate carries the ½ of docs/PHYSICS.md §5).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

from .errors import AnalysisInputError

MIN_RATES_FOR_MU_FIT = 4  # three parameters and at least one degree of freedom
MIN_RATES_FOR_PHI_FIT = 3  # two parameters and at least one degree of freedom
#: parameters that set the rate or the length of a run, not the material or the protocol
RATE_KEYS = {
    "shear_rate",
    "inertial_number",
    "strain",
    "steady_strain",
    "sample_strain",
    "n_blocks",
    "checkpoint_strain",
    "threads",
    "seed",
}
#: parameters a run configured before they existed lacks, with the value it ran with (the same as
#: scenarios/splitbottom/parameters.py PARAMETERS_ADDED_LATER; a test keeps them equal)
PARAMETERS_ADDED_LATER = dict(normal_model="hysteretic", noncontact_adhesion=0.0, noncontact_range=0.0)


def series_parameters(params: dict) -> dict:
    """The parameters that make a series: the run's without RATE_KEYS, the parameters added later
    filled in, and the servo by its gain g [1/(Pa s)] (servo_rate/p0, or 1/(K servo_time) with
    K = k1/(2<a>) in a run configured before servo_rate: the same servo at the same gain)."""
    m = {k: v for k, v in params.items() if k not in RATE_KEYS}
    for k, v in PARAMETERS_ADDED_LATER.items():
        m.setdefault(k, v)
    if "servo_rate" in m or "servo_time" in m:
        if "servo_rate" in m:
            gain = m["servo_rate"] / m["pressure"]
        else:
            gain = 1.0 / (m["k1"] / (2 * m["mean_radius"]) * m["servo_time"])
        m.pop("servo_rate", None)
        m.pop("servo_time", None)
        m["servo_gain"] = float(f"{gain:.6g}")
    return m


#: parameters named in a series label when they differ between series
LABEL_KEYS = (
    ("friction", "μp"),
    ("kc_ratio", "kc/kp"),
    ("pressure", "p0 [Pa]"),
    ("n_particles", "N"),
    ("k1", "k1"),
    ("kp", "kp"),
    ("gamma_n", "γn"),
    ("phi_f", "φf"),
    ("dt", "dt"),
    ("control", "control"),
)


@dataclass
class ElementRun:
    """One finished element test: its parameters and steady-state statistics."""

    path: Path
    host: str
    params: dict
    inertial_number: float
    mu: float
    mu_err: float
    mu_yy: float
    mu_yy_err: float
    phi: float
    phi_err: float
    p: float
    coordination: float
    strain_end: float

    @property
    def name(self) -> str:
        return self.path.name


def _stat(summary: dict, key: str, where: Path) -> tuple[float, float]:
    try:
        v = summary[key]
        return float(v["mean"]), float(v["stderr"])
    except (KeyError, TypeError, ValueError):
        raise AnalysisInputError(f"summary.json: missing or malformed '{key}' in {where}") from None


def load_element_run(path) -> ElementRun:
    """Reads config.json and summary.json of a finished ``simple_shear`` run directory."""
    d = Path(path)
    if not d.is_dir():
        raise AnalysisInputError(f"run directory: {d} does not exist")
    try:
        cfg = json.loads((d / "config.json").read_text())
        summary = json.loads((d / "summary.json").read_text())
    except FileNotFoundError as e:
        raise AnalysisInputError(
            f"{Path(e.filename).name}: not found in {d} (not a finished " "element test)"
        ) from None
    except json.JSONDecodeError as e:
        raise AnalysisInputError(f"config.json/summary.json: not JSON in {d} ({e.msg})") from None
    if cfg.get("scenario") != "simple_shear":
        raise AnalysisInputError(f"config.json: scenario is {cfg.get('scenario')!r}, not " f"'simple_shear', in {d}")
    mu, mu_err = _stat(summary, "mu", d)
    mu_yy, mu_yy_err = _stat(summary, "mu_yy", d)
    phi, phi_err = _stat(summary, "phi", d)
    p, _ = _stat(summary, "p", d)
    z, _ = _stat(summary, "coordination", d)
    inertial = summary.get("inertial_number")
    if not isinstance(inertial, (int, float)) or not inertial > 0:
        raise AnalysisInputError(f"summary.json: missing or malformed 'inertial_number' in {d}")
    return ElementRun(
        path=d,
        host=str(cfg.get("host", "yade_ext")),
        params=dict(cfg.get("parameters", {})),
        inertial_number=float(inertial),
        mu=mu,
        mu_err=mu_err,
        mu_yy=mu_yy,
        mu_yy_err=mu_yy_err,
        phi=phi,
        phi_err=phi_err,
        p=p,
        coordination=z,
        strain_end=float(summary.get("strain_end", math.nan)),
    )


@dataclass
class Fit:
    """A weighted least-squares fit: parameter values and standard errors, χ²/dof."""

    model: str
    form: str
    params: dict
    errors: dict
    chi2_dof: float
    cov: np.ndarray = field(repr=False)

    def at(self, inertial: float) -> tuple[float, float]:
        """The fitted value at I and its standard error (covariance propagated linearly)."""
        names = list(self.params)
        x = np.array([self.params[n] for n in names])
        f0 = MODELS[self.model][0](inertial, *x)
        grad = np.zeros(len(x))
        for i in range(len(x)):
            h = 1e-6 * max(abs(x[i]), 1e-12)
            xp = x.copy()
            xp[i] += h
            grad[i] = (MODELS[self.model][0](inertial, *xp) - f0) / h
        return float(f0), float(math.sqrt(max(0.0, grad @ self.cov @ grad)))


def _jop(i, mu_s, mu_2, i_0):
    return mu_s + (mu_2 - mu_s) / (1.0 + i_0 / i)


def _power(i, mu_0, a, alpha):
    return mu_0 + a * np.power(i, alpha)


def _linear(i, phi_0, b):
    return phi_0 - b * i


#: model name -> (function, parameter names, formula)
MODELS = {
    "jop": (_jop, ("mu_s", "mu_2", "I_0"), "μ = μ_s + (μ_2 − μ_s)/(1 + I_0/I)"),
    "power": (_power, ("mu_0", "a", "alpha"), "μ = μ_0 + a I^α"),
    "phi_linear": (_linear, ("phi_0", "b"), "φ = φ_0 − b I"),
}


def fit_model(model: str, inertial, values, errors) -> Fit | None:
    """Weighted fit of one of ``MODELS``; None when it does not converge."""
    fn, names, form = MODELS[model]
    x, y, s = (np.asarray(a, dtype=float) for a in (inertial, values, errors))
    s = np.where(s > 0, s, max(float(np.max(s)), 1e-12))
    if model == "jop":
        p0, bounds = [y.min() - 0.01, y.max() + 0.1, float(np.median(x))], ([-1, -1, 1e-9], [5, 5, 10])
    elif model == "power":
        p0, bounds = [y.min() - 0.01, 0.5, 0.5], ([-1, -10, 0.01], [5, 10, 3])
    else:
        p0, bounds = [y.max(), 0.0], ([-np.inf, -np.inf], [np.inf, np.inf])
    try:
        popt, pcov = curve_fit(fn, x, y, p0=p0, sigma=s, absolute_sigma=True, bounds=bounds, maxfev=20000)
    except (RuntimeError, ValueError):
        return None
    if not np.all(np.isfinite(pcov)):
        return None
    dof = len(x) - len(names)
    chi2 = float(np.sum(((fn(x, *popt) - y) / s) ** 2))
    return Fit(
        model=model,
        form=form,
        params=dict(zip(names, map(float, popt))),
        errors=dict(zip(names, map(float, np.sqrt(np.diag(pcov))))),
        chi2_dof=chi2 / dof if dof > 0 else math.nan,
        cov=pcov,
    )


@dataclass
class Series:
    """Element tests of one material and protocol at several inertial numbers."""

    key: tuple
    host: str
    params: dict
    runs: list
    label: str = ""
    fits: dict = field(default_factory=dict)

    @property
    def inertial(self) -> np.ndarray:
        return np.array([r.inertial_number for r in self.runs])


def group_runs(runs: list[ElementRun]) -> list[Series]:
    """Series of runs that differ only in their rate and length (``RATE_KEYS``), sorted by I;
    labels name the parameters that differ between series."""
    groups: dict[tuple, Series] = {}
    for r in runs:
        material = series_parameters(r.params)
        key = (r.host,) + tuple(sorted((k, json.dumps(v)) for k, v in material.items()))
        groups.setdefault(key, Series(key=key, host=r.host, params=material, runs=[])).runs.append(r)
    series = list(groups.values())
    for s in series:
        s.runs.sort(key=lambda r: r.inertial_number)
        n_rates = len({round(math.log10(r.inertial_number), 3) for r in s.runs})
        if n_rates >= MIN_RATES_FOR_MU_FIT:
            for m in ("jop", "power"):
                s.fits[m] = fit_model(m, s.inertial, [r.mu for r in s.runs], [r.mu_err for r in s.runs])
        if n_rates >= MIN_RATES_FOR_PHI_FIT:
            s.fits["phi_linear"] = fit_model(
                "phi_linear", s.inertial, [r.phi for r in s.runs], [r.phi_err for r in s.runs]
            )
    differing = [
        (k, sym) for k, sym in LABEL_KEYS if len({json.dumps(s.params.get(k)) for s in series}) > 1 or k == "friction"
    ]
    hosts = {s.host for s in series}
    for s in series:
        parts = ([s.host] if len(hosts) > 1 else []) + [f"{sym} = {s.params.get(k)}" for k, sym in differing]
        s.label = ", ".join(parts)
    series.sort(key=lambda s: s.label)
    return series


@dataclass
class SplitBottomBand:
    """The yield-locus bins of a split-bottom analysis at the element test's inertial number."""

    path: Path
    inertial_eng: np.ndarray  # local I with the engineering shear rate (element-test convention)
    p: np.ndarray
    mu_local: np.ndarray
    mu_macro: float
    mu_macro_err: float
    correlation_factor: float
    half_assumed: bool
    kc_ratio: float = 0.0
    friction: float | None = None  # the split-bottom material's contact friction (None: not recorded)

    def near_pressure(self, p0: float) -> dict:
        """Mean μ_local and I of the bins with p in [p0/√2, √2 p0]; the error is the standard
        error of the mean × the kernel correlation factor (neighbouring bins are not independent)."""
        m = (self.p >= p0 / math.sqrt(2)) & (self.p <= p0 * math.sqrt(2))
        n = int(m.sum())
        if n < 2:
            return dict(n=n, mu=math.nan, mu_err=math.nan, inertial=math.nan)
        err = float(self.mu_local[m].std(ddof=1) / math.sqrt(n) * self.correlation_factor)
        return dict(
            n=n,
            mu=float(self.mu_local[m].mean()),
            mu_err=err,
            inertial=float(np.median(self.inertial_eng[m])),
            p_range=(p0 / math.sqrt(2), p0 * math.sqrt(2)),
        )


def load_split_bottom(path) -> SplitBottomBand:
    """Reads yield_locus.csv and summary.json of an analysed split-bottom run."""
    d = Path(path)
    try:
        summary = json.loads((d / "summary.json").read_text())
        with open(d / "yield_locus.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    except FileNotFoundError as e:
        raise AnalysisInputError(
            f"--split-bottom: {Path(e.filename).name} not found in {d} (run " "python3 -m analysis on it first)"
        ) from None
    if not rows or "inertial_number" not in rows[0] or "mu_local" not in rows[0]:
        raise AnalysisInputError(
            f"--split-bottom: yield_locus.csv in {d} has no locus points with " "inertial_number and mu_local"
        )
    half = summary.get("strain_rate_half")
    factor = 2.0 if half in (None, True) else 1.0
    col = {k: np.array([float(r[k]) for r in rows]) for k in ("inertial_number", "p", "mu_local")}
    return SplitBottomBand(
        path=d,
        inertial_eng=factor * col["inertial_number"],
        p=col["p"],
        mu_local=col["mu_local"],
        mu_macro=float(summary["mu_macro"]),
        mu_macro_err=float(summary["mu_macro_err"]),
        correlation_factor=float(summary.get("locus_correlation_factor", 1.0)),
        half_assumed=half is None,
        kc_ratio=float(summary.get("kc_ratio") or 0.0),
        friction=(summary.get("material") or {}).get("static_friction"),
    )
