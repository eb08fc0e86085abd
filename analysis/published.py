"""A run known only from its published files (``summary.json`` and ``yield_locus.csv`` in
``docs/results/<sweep>/kc_<x>/``), standing in a comparison and in the sweep tables when its run
directory is gone — a run directory outside the repository does not survive a fresh checkout
(as for the reduced kc/kp = 0 run).

It offers what :func:`analysis.compare.write_comparison` reads from an
:class:`analysis.pipeline.Analysis`: ``summary``, ``locus.used(key)`` and ``locus.origin`` (the
fit through the origin), ``band.slabs``. Nothing is recomputed: the numbers are the published ones.
"""

import csv
import json
import math
import os
from types import SimpleNamespace

import numpy as np

from .errors import AnalysisInputError

SUMMARY, LOCUS = "summary.json", "yield_locus.csv"


def _finite(x):
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


class PublishedLocus:
    """The locus points of yield_locus.csv (all of them were used in the fits) and the
    origin fit of summary.json."""

    def __init__(self, points, mu, mu_err):
        self.points = points
        self.points["used"] = np.ones(len(points.get("p", [])), dtype=bool)
        ok = _finite(mu)
        self.origin = SimpleNamespace(
            params={"mu": mu if ok else float("nan")}, errors={"mu": mu_err if _finite(mu_err) else float("nan")}, ok=ok
        )

    def used(self, key):
        return self.points[key][self.points["used"]]


class PublishedAnalysis:
    """summary, locus and band of one published run; ``path`` is its published directory."""

    def __init__(self, path, summary, locus, band):
        self.path, self.summary, self.locus, self.band = path, summary, locus, band
        self.kc_ratio = float(summary.get("kc_ratio") or 0.0)


def load_published(path):
    """Read a published run directory. Raises AnalysisInputError naming the file when a file is
    missing or unreadable."""
    sp, lp = os.path.join(path, SUMMARY), os.path.join(path, LOCUS)
    for p in (sp, lp):
        if not os.path.isfile(p):
            raise AnalysisInputError(f"{path}: not a published run ({os.path.basename(p)} is missing)")
    try:
        with open(sp) as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        raise AnalysisInputError(f"{sp}: unreadable ({e})")
    if not isinstance(summary, dict) or "kc_ratio" not in summary:
        raise AnalysisInputError(f"{sp}: not a run summary (no kc_ratio)")
    try:
        with open(lp, newline="") as f:
            rows = list(csv.DictReader(f))
        cols = rows[0].keys() if rows else ("p", "tau")
        points = {k: np.array([float(r[k]) for r in rows]) for k in cols}
    except (OSError, ValueError, KeyError, csv.Error) as e:
        raise AnalysisInputError(f"{lp}: unreadable ({type(e).__name__}: {e})")
    for k in ("p", "tau"):
        if k not in points:
            raise AnalysisInputError(f"{lp}: column {k!r} is missing")
    # centre_inside as analysis.band.ErfFit has it; summaries written before the slabs
    # carried "inside" count a successful fit as inside
    slabs = [
        SimpleNamespace(
            **{
                **dict(z=float("nan"), R_c=float("nan"), W=float("nan"), ok=False),
                **s,
                "centre_inside": bool(s.get("ok")) and s.get("inside", True) is not False,
            }
        )
        for s in summary.get("band_slabs") or []
        if isinstance(s, dict)
    ]
    locus = PublishedLocus(points, summary.get("mu_macro"), summary.get("mu_macro_err"))
    return PublishedAnalysis(path, summary, locus, SimpleNamespace(slabs=slabs))
