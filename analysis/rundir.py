"""Reading a run directory (docs/RUN_DIRECTORY.md is the only contract).

``load_run(path)`` reads ``config.json``, ``fields.npz`` and, when present,
``run_stats.json`` and ``particles.npz``, validates what the analysis needs and
returns a :class:`Run`. Everything is SI; cylindrical (r, phi, z), z = 0 at the top of
the bottom plate, stress compression positive.
"""

import json
import math
import os
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .errors import AnalysisInputError

#: fields.npz keys the analysis cannot do without (all (nr, nz) except r, z).
REQUIRED_FIELDS = ("r", "z", "volume_fraction", "density", "omega", "strain_rate", "p", "tau")
#: optional (nr, nz) fields that are used when present.
OPTIONAL_FIELDS = (
    "v_phi",
    "v_r",
    "v_z",
    "p_err",
    "tau_err",
    "omega_err",
    "strain_rate_err",
    "density_err",
    "volume_fraction_err",
)
#: 0-d metadata keys copied when present.
METADATA_KEYS = (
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
#: config.json keys (dotted for nested) the analysis needs.
REQUIRED_CONFIG = (
    "kc_ratio",
    "material.density",
    "geometry.r_inner",
    "geometry.r_split",
    "geometry.r_outer",
    "mean_radius",
    "f_rotation",
)
#: optional config.json geometry keys that must be numbers when present.
OPTIONAL_GEOMETRY = ("wedge_deg", "wall_layer_thickness", "bottom_layer_height")
REQUIRED_PARTICLES = ("position", "radius", "kind", "displacement_per_second")
#: metadata keys that must be numbers when present (the others are text or flags).
NUMERIC_METADATA = ("t_start", "t_end", "n_snapshots", "width", "cutoff", "wedge_angle", "n_blocks")

#: particles.npz ``kind`` codes (docs/RUN_DIRECTORY.md); the engine's BodyKind values
#: (Free, Fixed, Kinematic: ``yade_ext.BODY_KINDS``), and those of every host's run directory.
KIND_MOBILE, KIND_STATIC_WALL, KIND_ROTATING_WALL = 0, 1, 2

#: reference drive of the paper: f_o = 0.01 1/s [docs/PHYSICS.md §3.5].
PAPER_F_ROTATION = 0.01


@dataclass
class Run:
    """One run directory, read and validated.

    Attributes:
        path: the run directory.
        config: config.json as a dict.
        fields: (nr, nz) arrays from fields.npz plus ``r`` (nr,) and ``z`` (nz,) [SI].
        metadata: 0-d metadata of fields.npz as Python scalars/strings.
        run_stats: run_stats.json as a dict, or None when absent.
        particles: particles.npz arrays, or None when absent.
        notes: remarks gathered while loading (absent optional files etc.).
    """

    path: str
    config: dict
    fields: dict
    metadata: dict
    run_stats: Optional[dict]
    particles: Optional[dict]
    notes: list = field(default_factory=list)

    # --- convenience accessors (all SI) ---
    @property
    def r(self):
        """Radial grid coordinates [m], shape (nr,)."""
        return self.fields["r"]

    @property
    def z(self):
        """Vertical grid coordinates [m], shape (nz,)."""
        return self.fields["z"]

    @property
    def geometry(self):
        """Dict with r_inner, r_split, r_outer [m] (and wedge_deg when given)."""
        return self.config["geometry"]

    @property
    def omega_drive(self):
        """Angular velocity of the driven outer parts, 2 pi f_rotation [rad/s]."""
        return 2.0 * math.pi * float(self.config["f_rotation"])

    @property
    def drive_ratio(self):
        """Drive relative to the paper's f_o = 0.01 1/s [1]."""
        return float(self.config["f_rotation"]) / PAPER_F_ROTATION

    @property
    def mean_radius(self):
        """Mean particle radius <a> [m]."""
        return float(self.config["mean_radius"])

    @property
    def material_density(self):
        """Particle material density rho_p [kg/m^3]."""
        return float(self.config["material"]["density"])

    @property
    def kc_ratio(self):
        """Adhesion stiffness ratio kc/kp [1]."""
        return float(self.config["kc_ratio"])

    @property
    def width(self):
        """Coarse-graining width w [m]: fields.npz ``width``, else config averaging.width,
        else the mean radius."""
        w = self.metadata.get("width")
        if w is None:
            w = (self.config.get("averaging") or {}).get("width")
        if w is None or not np.isfinite(float(w)) or float(w) <= 0:
            w = self.mean_radius
        return float(w)

    @property
    def strain_rate_half(self):
        """True when the strain_rate field carries the 1/2 of docs/PHYSICS.md §5 (default True)."""
        v = self.metadata.get("strain_rate_half")
        return True if v is None else bool(v)

    @property
    def kernel(self):
        """Name of the coarse-graining kernel (metadata or config), '' if unknown."""
        k = self.metadata.get("kernel")
        if k is None:
            k = (self.config.get("averaging") or {}).get("kernel", "")
        return str(k)

    @property
    def host(self):
        """'yade_ext' or 'yade' (config.json ``host``, run_stats ``host``), else ''."""
        h = self.config.get("host")
        if h is None and self.run_stats:
            h = self.run_stats.get("host")
        return str(h) if h is not None else ""

    @property
    def name(self):
        """Base name of the run directory."""
        return os.path.basename(os.path.normpath(self.path))


def _load_json(path, required):
    if not os.path.isfile(path):
        if required:
            raise AnalysisInputError(f"{os.path.basename(path)}: file not found: {path}")
        return None
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, ValueError) as exc:  # JSONDecodeError, UnicodeDecodeError, int digits
        raise AnalysisInputError(f"{os.path.basename(path)}: cannot be read as JSON ({exc}): {path}") from None
    except RecursionError:
        raise AnalysisInputError(
            f"{os.path.basename(path)}: cannot be read as JSON (nested too deeply): " f"{path}"
        ) from None
    if not isinstance(data, dict):
        raise AnalysisInputError(f"{os.path.basename(path)}: top level must be a JSON object: {path}")
    return data


def _dotted(cfg, key):
    cur = cfg
    for part in key.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return None, False
        cur = cur[part]
    return cur, True


def _is_number(val):
    """True for a real number (int or float, not a bool, not text)."""
    return isinstance(val, (int, float, np.integer, np.floating)) and not isinstance(val, (bool, np.bool_))


def _check_config(cfg, path):
    problems = []
    for key in REQUIRED_CONFIG:
        val, ok = _dotted(cfg, key)
        if not ok:
            problems.append(f"missing key '{key}'")
            continue
        if not _is_number(val):
            problems.append(f"key '{key}' = {val!r} is not a number")
            continue
        try:
            fval = float(val)
        except OverflowError:  # a huge JSON integer
            problems.append(f"key '{key}' = {val!r} is not finite")
            continue
        if not math.isfinite(fval):
            problems.append(f"key '{key}' = {val!r} is not finite")
        elif key != "kc_ratio" and fval <= 0:
            problems.append(f"key '{key}' = {val!r} must be > 0")
    averaging = cfg.get("averaging")
    if averaging is not None and not isinstance(averaging, dict):
        problems.append(f"key 'averaging' = {averaging!r} must be an object")
    elif averaging is not None and averaging.get("width") is not None and not _is_number(averaging["width"]):
        problems.append(f"key 'averaging.width' = {averaging['width']!r} is not a number")
    geometry = cfg.get("geometry")
    for key in OPTIONAL_GEOMETRY:
        val = geometry.get(key) if isinstance(geometry, dict) else None
        if val is not None and not _is_number(val):
            problems.append(f"key 'geometry.{key}' = {val!r} is not a number")
    if not problems:
        g = cfg["geometry"]
        if not float(g["r_inner"]) < float(g["r_split"]) < float(g["r_outer"]):
            problems.append("geometry must satisfy r_inner < r_split < r_outer")
    if problems:
        raise AnalysisInputError(f"config.json: {'; '.join(problems)} in {path}")


def _scalar(value):
    arr = np.asarray(value)
    if arr.ndim != 0:
        return None
    item = arr.item()
    if isinstance(item, bytes):
        item = item.decode("utf-8", "replace")
    return item


def _as_float(value, key, problems):
    """``value`` as a float array, or None with a problem naming ``key`` appended when it is
    not numeric (text, bytes, ...)."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "biuf":
        problems.append(f"key '{key}' is not numeric (dtype {arr.dtype})")
        return None
    try:
        return arr.astype(float)
    except (TypeError, ValueError):
        problems.append(f"key '{key}' is not numeric (dtype {arr.dtype})")
        return None


def _load_npz(path, required, what):
    """Open an npz file; returns a dict of arrays (no pickles allowed)."""
    name = os.path.basename(path)
    if not os.path.isfile(path):
        raise AnalysisInputError(f"{name}: file not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except Exception as exc:  # zip/format errors come in many types
        raise AnalysisInputError(f"{name}: cannot be read as .npz ({exc}): {path}") from None
    missing = [k for k in required if k not in data]
    if missing:
        keys = ", ".join(f"'{k}'" for k in missing)
        raise AnalysisInputError(f"{name}: missing key{'s' if len(missing) > 1 else ''} " f"{keys} ({what}) in {path}")
    return data


def _check_fields(raw, path):
    problems = []
    r = _as_float(raw["r"], "r", problems)
    z = _as_float(raw["z"], "z", problems)
    if problems:
        raise AnalysisInputError(f"fields.npz: {'; '.join(problems)} in {path}")
    if r.ndim != 1 or r.size < 3:
        problems.append(f"key 'r' must have shape (nr,) with nr >= 3, got {r.shape}")
    if z.ndim != 1 or z.size < 3:
        problems.append(f"key 'z' must have shape (nz,) with nz >= 3, got {z.shape}")
    if problems:
        raise AnalysisInputError(f"fields.npz: {'; '.join(problems)} in {path}")
    if not (np.all(np.diff(r) > 0) and np.all(np.diff(z) > 0)):
        raise AnalysisInputError(f"fields.npz: keys 'r' and 'z' must be strictly increasing " f"in {path}")
    shape = (r.size, z.size)
    fields = {"r": r, "z": z}
    for key in REQUIRED_FIELDS[2:] + OPTIONAL_FIELDS:
        if key not in raw:
            continue
        arr = np.asarray(raw[key])
        if arr.shape != shape:
            problems.append(f"key '{key}' has shape {arr.shape}, expected {shape}")
            continue
        val = _as_float(arr, key, problems)
        if val is not None:
            fields[key] = val
    if "sigma" in raw:
        arr = np.asarray(raw["sigma"])
        if arr.shape != shape + (3, 3):
            problems.append(f"key 'sigma' has shape {arr.shape}, expected {shape + (3, 3)}")
        else:
            val = _as_float(arr, "sigma", problems)
            if val is not None:
                fields["sigma"] = val
    metadata = {}
    for key in METADATA_KEYS:
        if key in raw:
            val = _scalar(raw[key])
            if key in NUMERIC_METADATA and val is not None and not _is_number(val):
                problems.append(f"metadata key '{key}' = {val!r} is not a number")
                continue
            metadata[key] = val
    if problems:
        raise AnalysisInputError(f"fields.npz: {'; '.join(problems)} in {path}")
    return fields, metadata


def _check_particles(raw, path):
    problems = []
    pos = _as_float(raw["position"], "position", problems)
    for key in ("radius", "kind", "displacement_per_second"):
        _as_float(raw[key], key, problems)
    if problems:
        raise AnalysisInputError(f"particles.npz: {'; '.join(problems)} in {path}")
    n = pos.shape[0] if pos.ndim == 2 else -1
    if pos.ndim != 2 or pos.shape[1] != 3:
        problems.append(f"key 'position' must have shape (N, 3), got {pos.shape}")
    for key in ("radius", "kind", "displacement_per_second"):
        if np.asarray(raw[key]).shape != (n,):
            problems.append(f"key '{key}' must have shape ({n},), got " f"{np.asarray(raw[key]).shape}")
    if problems:
        raise AnalysisInputError(f"particles.npz: {'; '.join(problems)} in {path}")
    out = {k: np.asarray(v) for k, v in raw.items()}
    out["position"] = pos
    return out


def load_run(path):
    """Read and validate a run directory.

    Args:
        path: the run directory (str or os.PathLike).

    Returns:
        :class:`Run`.

    Raises:
        AnalysisInputError: the directory, ``config.json`` or ``fields.npz`` is missing,
            a required key is absent or malformed, or an optional file is present but
            malformed. The message names the file and key.
    """
    path = os.fspath(path)
    if not os.path.isdir(path):
        raise AnalysisInputError(f"run directory not found: {path}")
    cfg = _load_json(os.path.join(path, "config.json"), required=True)
    _check_config(cfg, path)
    raw = _load_npz(os.path.join(path, "fields.npz"), REQUIRED_FIELDS, "time-averaged fields")
    fields, metadata = _check_fields(raw, path)
    notes = []
    stats = _load_json(os.path.join(path, "run_stats.json"), required=False)
    if stats is None:
        notes.append(
            "run_stats.json is absent: run statistics are not reported and the "
            "fill height is estimated from the volume-fraction field."
        )
        planned, reached = cfg.get("t_end"), metadata.get("t_end")
        step = (cfg.get("parameters") or {}).get("avg_interval", 0.0)
        if (
            isinstance(planned, (int, float))
            and isinstance(reached, (int, float))
            and isinstance(step, (int, float))
            and reached < planned - 0.5 * step
        ):
            notes.append(
                f"PRELIMINARY: the run is not finished (no run_stats.json); its fields are "
                f"averaged until t = {reached:.6g} s of the planned t_end = {planned:.6g} s."
            )
    ppath = os.path.join(path, "particles.npz")
    particles = None
    if os.path.isfile(ppath):
        particles = _check_particles(_load_npz(ppath, REQUIRED_PARTICLES, "final particle " "state"), path)
    else:
        notes.append("particles.npz is absent: the particle views (Fig. 1 style) are " "skipped.")
    return Run(
        path=path, config=cfg, fields=fields, metadata=metadata, run_stats=stats, particles=particles, notes=notes
    )
