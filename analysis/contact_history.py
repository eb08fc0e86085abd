"""Adhesion state of a run's contacts, from its checkpoint: how close each contact's largest
overlap δ_max is to the plastic limit δ*, and the pull-off force that δ_max gives.

Why: the adhesive strength of the bed is carried by the contacts' pull-off forces, which the
Luding law makes grow with δ_max until δ_max reaches δ* (docs/PHYSICS.md §0.1, §2.2, §2.4). Whether the
deep contacts sit at that cap explains how the yield locus of an adhesive run bends
(docs/RESULTS.md, kc/kp = 0.2).

Per contact between two free particles (wall particles and analytic walls excluded), Luding 2008 as in
docs/PHYSICS.md §2.2:

    a12  = 2 a_i a_j / (a_i + a_j)
    δ*   = kp / (kp − k1) · φ_f · a12                     (plastic limit)
    δ̂    = min(δ_max, δ*)
    k2   = k1 + (kp − k1) δ̂ / δ*
    f_adh = kc (k2 − k1) δ̂ / (k2 + kc)                    (largest attractive force, §2.4)

and its cap kc kp φ_f a12 / (kp + kc) (δ_max ≥ δ*). Contacts are classed by the height z of
their midpoint, optionally restricted to a radial range.

Command line::

    /usr/bin/python3 -m analysis.contact_history RUN_DIR [--z-edges-mm 0,10,20,30,45]
        [--r-range-mm 50,95]

reads ``RUN_DIR/config.json`` (``material.*``) and ``RUN_DIR/checkpoint/state.npz`` and prints
a Markdown table. Bad input: one line on stderr, exit status 2.
"""

import argparse
import math
import os
import sys

import numpy as np

from .errors import AnalysisInputError
from .rundir import _load_json

EXIT_BAD_INPUT = 2
FREE = 0  # BodyKind::Free (yade_ext/core/snapshot.hpp)
MATERIAL_KEYS = ("loading_stiffness", "unloading_stiffness_max", "adhesion_stiffness", "plasticity_depth")
STATE_KEYS = ("position", "radius", "kind", "history_id_i", "history_id_j", "history_max_overlap")


def pull_off_force(max_overlap, a12, k1, kp, kc, plasticity_depth):
    """Largest attractive force [N] of contacts compressed to ``max_overlap`` (arrays, SI), from the
    engine's own law (``yade_ext.pull_off_force``, the kernel's un/reloading branch).

    Returns (f_adh, delta_star, cap): the pull-off force, the plastic limit δ* and the pull-off
    force at δ_max ≥ δ* (docs/PHYSICS.md §2.2 and §2.4). Without adhesion (kc = 0) f_adh = cap = 0;
    without plasticity (kp = k1) also δ* = inf.
    """
    import yade_ext as ye  # the compiled module: analysing contact histories needs the build

    mat = ye.HystereticAdhesiveMat(
        loading_stiffness=float(k1),
        unloading_stiffness_max=float(kp),
        adhesion_stiffness=float(kc),
        plasticity_depth=float(plasticity_depth),
    )
    dmax, a12 = np.broadcast_arrays(np.asarray(max_overlap, dtype=float), np.asarray(a12, dtype=float))
    out = ye.pull_off_force(mat, np.ascontiguousarray(dmax), np.ascontiguousarray(a12))
    return out["force"], out["plastic_limit"], out["cap"]


def _material(run_dir):
    config = _load_json(os.path.join(run_dir, "config.json"), required=False)
    if config is None:
        raise AnalysisInputError(f"config.json: not found in {run_dir}")
    material = config.get("material")
    if not isinstance(material, dict):
        raise AnalysisInputError(f"config.json: no 'material' table in {run_dir}")
    values = {}
    for key in MATERIAL_KEYS:
        v = material.get(key)
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise AnalysisInputError(
                f"config.json: material.{key} = {v!r} in {run_dir}; " "must be a finite number >= 0"
            )
        values[key] = float(v)
    return values


def _state(run_dir):
    path = os.path.join(run_dir, "checkpoint", "state.npz")
    if not os.path.isfile(path):
        raise AnalysisInputError(
            f"checkpoint/state.npz: not found in {run_dir} (a run keeps "
            "its last checkpoint; restore a carried run first)"
        )
    with np.load(path, allow_pickle=False) as raw:
        missing = [k for k in STATE_KEYS if k not in raw.files]
        if missing:
            raise AnalysisInputError(f"checkpoint/state.npz: missing key '{missing[0]}' in {run_dir}")
        state = {k: np.asarray(raw[k]) for k in STATE_KEYS}
    n = len(state["radius"])
    for key in ("history_id_i", "history_id_j"):
        ids = state[key]
        low = -math.inf if key == "history_id_j" else 0  # id_j < 0: an analytic wall
        if ids.size and (ids.min() < low or ids.max() >= n):
            raise AnalysisInputError(f"checkpoint/state.npz: {key} outside [0, {n}) in {run_dir}")
    return state


def _edges(text, name):
    try:
        values = [float(v) * 1e-3 for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be comma-separated numbers [mm]")
    if len(values) < 2 or any(not math.isfinite(v) for v in values) or any(b <= a for a, b in zip(values, values[1:])):
        raise argparse.ArgumentTypeError(f"{name} = {text!r}: needs at least two increasing " "finite numbers [mm]")
    return values


def adhesion_profile(run_dir, z_edges=(0.0, 0.01, 0.02, 0.03, 0.045), r_range=None):
    """Rows (dicts) per height class [z_lo, z_hi) of the free–free contacts of ``run_dir``.

    Keys: z_lo, z_hi [m], n_contacts, median_dmax_over_dstar, fraction_at_limit (δ_max ≥ δ*),
    mean_pull_off [N], mean_pull_off_over_cap. ``r_range`` (r_lo, r_hi) [m] restricts the
    contacts to that radial band (midpoint's distance from the axis).
    """
    mat = _material(run_dir)
    st = _state(run_dir)
    i, j = st["history_id_i"].astype(np.int64), st["history_id_j"].astype(np.int64)
    particles = j >= 0  # id_j = −1 − k: contact with analytic wall k (interactions.hpp)
    i, j, dmax = i[particles], j[particles], st["history_max_overlap"][particles]
    free = (st["kind"][i] == FREE) & (st["kind"][j] == FREE)
    i, j, dmax = i[free], j[free], dmax[free]
    rad, pos = st["radius"], st["position"]
    a12 = 2.0 * rad[i] * rad[j] / (rad[i] + rad[j])
    f_adh, dstar, cap = pull_off_force(
        dmax,
        a12,
        mat["loading_stiffness"],
        mat["unloading_stiffness_max"],
        mat["adhesion_stiffness"],
        mat["plasticity_depth"],
    )
    mid = 0.5 * (pos[i] + pos[j])  # the seam image only rotates about z: z and r are exact
    z, r = mid[:, 2], np.hypot(mid[:, 0], mid[:, 1])
    keep = np.ones(z.shape, bool)
    if r_range is not None:
        keep &= (r >= r_range[0]) & (r < r_range[1])
    rows = []
    for lo, hi in zip(z_edges[:-1], z_edges[1:]):
        m = keep & (z >= lo) & (z < hi)
        n = int(np.count_nonzero(m))
        with np.errstate(invalid="ignore", divide="ignore"):
            rows.append(
                {
                    "z_lo": lo,
                    "z_hi": hi,
                    "n_contacts": n,
                    "median_dmax_over_dstar": float(np.median(dmax[m] / dstar[m])) if n else math.nan,
                    "fraction_at_limit": float(np.mean(dmax[m] >= dstar[m])) if n else math.nan,
                    "mean_pull_off": float(np.mean(f_adh[m])) if n else math.nan,
                    "mean_pull_off_over_cap": float(np.mean(f_adh[m] / cap[m])) if n else math.nan,
                }
            )
    return rows


def format_table(rows):
    """Markdown table of :func:`adhesion_profile` rows (z in mm, forces in mN)."""
    out = [
        "| z [mm] | contacts | median δ_max/δ* | δ_max ≥ δ* | mean pull-off [mN] | " "pull-off / its cap |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        out.append(
            f"| {row['z_lo'] * 1e3:g}–{row['z_hi'] * 1e3:g} | {row['n_contacts']} | "
            f"{row['median_dmax_over_dstar']:.3f} | {row['fraction_at_limit']:.1%} | "
            f"{row['mean_pull_off'] * 1e3:.3f} | {row['mean_pull_off_over_cap']:.3f} |"
        )
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(
        prog="python3 -m analysis.contact_history",
        description="Adhesion state of a run's contacts from its checkpoint (δ_max against the "
        "plastic limit δ*, pull-off forces) by height class.",
    )
    p.add_argument("run", metavar="RUN_DIR")
    p.add_argument(
        "--z-edges-mm",
        type=lambda t: _edges(t, "--z-edges-mm"),
        default=[0.0, 0.01, 0.02, 0.03, 0.045],
        help="height classes [mm], comma-separated, increasing (default 0,10,20,30,45)",
    )
    p.add_argument(
        "--r-range-mm",
        type=lambda t: _edges(t, "--r-range-mm"),
        default=None,
        help="only contacts whose midpoint has R_LO <= r < R_HI [mm], e.g. 50,95",
    )
    args = p.parse_args(argv)
    if args.r_range_mm is not None and len(args.r_range_mm) != 2:
        p.error("--r-range-mm: needs exactly two numbers R_LO,R_HI [mm]")
    try:
        rows = adhesion_profile(args.run, args.z_edges_mm, args.r_range_mm)
    except AnalysisInputError as exc:
        print(f"analysis.contact_history: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
