"""The split-bottom scenario's parameters: one table (name, unit, type, range, doc) read by the
command line, the validation, --help and config.json; the presets; the --config reader."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np


INF = float("inf")
PARAMETERS = [
    # name, unit, type, (lo, hi, lo_open, hi_open), doc
    ("kc_ratio", "1", float, (0, INF, False, False), "adhesion stiffness kc / kp"),
    ("kp", "N/m", float, (0, INF, True, False), "maximum unloading stiffness (the paper's k2)"),
    ("k1", "N/m", float, (0, INF, True, False), "plastic loading stiffness (k1 <= kp)"),
    ("kt", "N/m", float, (0, INF, True, False), "tangential stiffness"),
    ("phi_f", "1", float, (0, 1, True, False), "plasticity depth"),
    ("friction", "1", float, (0, INF, False, False), "Coulomb friction coefficient mu_s = mu_d"),
    ("gamma_n", "kg/s", float, (0, INF, False, False), "normal viscosity"),
    ("gamma_t", "kg/s", float, (0, INF, False, False), "tangential viscosity"),
    ("density", "kg/m^3", float, (0, INF, True, False), "particle density"),
    ("n_particles", "1", int, (1, 10_000_000, False, False), "number of mobile particles N"),
    (
        "fill_height",
        "m",
        float,
        (0, INF, False, False),
        "filling height H (0 = use n_particles; else N is estimated from H)",
    ),
    ("mean_radius", "m", float, (0, INF, True, False), "mean particle radius <a>"),
    ("polydispersity", "1", float, (0, 1, False, True), "radii uniform in [1-p, 1+p] <a> (0.5 gives [0.5, 1.5] <a>)"),
    ("wedge", "deg", float, (0, 360, True, False), "opening angle Theta of the periodic wedge"),
    ("r_inner", "m", float, (0, INF, True, False), "inner cylinder radius R_i"),
    ("r_split", "m", float, (0, INF, True, False), "split radius R_s"),
    ("r_outer", "m", float, (0, INF, True, False), "outer cylinder radius R_o"),
    ("f_rotation", "1/s", float, (0, INF, True, False), "rotation frequency f_o of the outer parts"),
    ("dt", "s", float, (0, INF, False, False), "time step (0 = critical_dt/50 of the stiffest law)"),
    ("t_end", "s", float, (0, INF, True, False), "end of the shear run"),
    ("t_avg_start", "s", float, (0, INF, False, False), "start of the averaging window"),
    ("avg_interval", "s", float, (0, INF, True, False), "time between averaging snapshots"),
    ("cg_width", "m", float, (0, INF, False, False), "coarse-graining width w (0 = <a>)"),
    ("cg_kernel", "", str, ("gauss", "lucy", "bin"), "coarse-graining kernel"),
    (
        "sensitivity",
        "1",
        int,
        (0, 1, False, False),
        "1 = also average with w/2 and 2w and over each half of the window (sensitivity/<name>/); " "costs < 1 %",
    ),
    ("checkpoint_interval", "s", float, (0, INF, True, False), "simulated time between checkpoints"),
    ("vtk_interval", "s", float, (0, INF, False, False), "simulated time between VTK files (0 = none)"),
    ("settle_ratio", "1", float, (0, INF, True, False), "settling ends when E_kin/E_el < this"),
    ("settle_max_time", "s", float, (0, INF, True, False), "longest settling time"),
    (
        "coulomb_reference",
        "",
        str,
        ("shifted", "absolute"),
        "Coulomb limit mu*max(0, f_n + kc delta) (shifted, Luding 2008) or mu*|f_n| (absolute, YADE)",
    ),
    (
        "normal_model",
        "",
        str,
        ("hysteretic", "linear"),
        "normal contact model: hysteretic (Luding 2008: k1, kp, kc, phi_f) or linear spring-dashpot "
        "f_n = kp delta + gamma_n delta_dot (no adhesion or plasticity: kc_ratio 0, coulomb_reference shifted)",
    ),
    (
        "noncontact_adhesion",
        "N/m",
        float,
        (0, INF, False, False),
        "non-contact adhesion c_nc: attraction c_nc a12 at contact, falling linearly to 0 at the gap "
        "noncontact_range (docs/PHYSICS.md section 2.11; 0 = off; set both or neither)",
    ),
    ("noncontact_range", "m", float, (0, INF, False, False), "gap s_c up to which the non-contact adhesion acts"),
    ("seed", "1", int, (0, 2**63 - 1, False, False), "random seed"),
    (
        "threads",
        "1",
        int,
        (0, 1024, False, False),
        "OpenMP threads (0 = chosen at run time from the measured step rate, 1 to all cores; "
        "results are the same bits)",
    ),
]
PARAM = {p[0]: p for p in PARAMETERS}

# Paper defaults (docs/PHYSICS.md §0.2).
PAPER = dict(
    kc_ratio=0.0,
    kp=500.0,
    k1=100.0,
    kt=20.0,
    phi_f=0.05,
    friction=0.01,
    gamma_n=2e-3,
    gamma_t=5e-4,
    density=2000.0,
    n_particles=34518,
    fill_height=0.0,
    mean_radius=1.1e-3,
    polydispersity=0.5,
    wedge=90.0,
    r_inner=0.01466667,
    r_split=0.085,
    r_outer=0.110,
    f_rotation=0.01,
    dt=2e-6,
    t_end=60.0,
    t_avg_start=20.0,
    avg_interval=0.1,
    cg_width=0.0,
    cg_kernel="gauss",
    sensitivity=0,
    checkpoint_interval=2.0,
    vtk_interval=0.0,
    settle_ratio=1e-4,
    settle_max_time=3.0,
    coulomb_reference="shifted",
    normal_model="hysteretic",
    noncontact_adhesion=0.0,
    noncontact_range=0.0,
    seed=1,
    threads=0,
)
#: Parameters a run directory written before they existed lacks, with the value such a run had
#: (--resume and the analysis read its config.json with these filled in).
PARAMETERS_ADDED_LATER = dict(normal_model="hysteretic", noncontact_adhesion=0.0, noncontact_range=0.0)
PRESETS = {
    # CI: pipeline check only (small cell, fast drive, a few seconds).
    "smoke": dict(
        PAPER,
        n_particles=500,
        wedge=20.0,
        r_inner=0.02,
        r_split=0.045,
        r_outer=0.06,
        f_rotation=0.1,
        dt=5e-6,
        t_end=0.6,
        t_avg_start=0.2,
        avg_interval=0.02,
        checkpoint_interval=0.2,
        settle_max_time=0.6,
        settle_ratio=1e-3,
    ),
    # ./run.sh default: a smaller ring (R_i, R_s, R_o = 30, 60, 80 mm), 15° wedge, H ≈ 20 mm,
    # 5× drive (I < 1e-2 in the band); a recognisable yield locus in a few minutes.
    "quick": dict(
        PAPER,
        n_particles=1300,
        wedge=15.0,
        r_inner=0.03,
        r_split=0.06,
        r_outer=0.08,
        f_rotation=0.05,
        dt=4e-6,
        t_end=8.0,
        t_avg_start=3.0,
        avg_interval=0.05,
        checkpoint_interval=1.0,
        settle_max_time=1.0,
    ),
    # docs/PHYSICS.md §3.6: 30° wedge, full height, 2× drive.
    "reduced": dict(
        PAPER,
        n_particles=11506,
        wedge=30.0,
        f_rotation=0.02,
        dt=4e-6,
        t_end=30.0,
        t_avg_start=10.0,
        avg_interval=0.1,
        checkpoint_interval=1.0,
        sensitivity=1,
    ),
    # The paper: 90° wedge, N = 34518, f_o = 0.01/s, 60 s; the averaging window [20, 60] s and, with
    # the sensitivity averagers, its halves [20, 40] and [40, 60] s (the paper's "typically 40-60 s"
    # read as the window t in [40, 60] s); a checkpoint (and a row of energy.csv) every 0.5 s.
    # dt = 4 µs as quick and reduced (the time-step study, docs/RESULTS.md "The time step").
    "paper": dict(PAPER, dt=4e-6, sensitivity=1, checkpoint_interval=0.5),
}


class ConfigError(ValueError):
    """Invalid configuration: the message names the parameter and the allowed range."""


def _describe(spec):
    name, unit, typ, rng, _ = spec
    if typ is str:
        return "one of " + ", ".join(repr(x) for x in rng)
    lo, hi, lo_open, hi_open = rng
    if hi == INF:
        return ("> " if lo_open else ">= ") + f"{lo:g}"
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def check_table(cfg: dict, table) -> list[str]:
    """The range and type checks of the parameter table `table` (entries as in PARAMETERS) on a
    configuration: one message per invalid or missing value, naming it and its allowed range.
    Shared with scenarios/simple_shear.py, so that both scenarios word their refusals alike."""
    errors = []
    for spec in table:
        name, unit, typ, rng, _ = spec
        if name not in cfg:
            errors.append(f"{name} is missing")
            continue
        v = cfg[name]
        if typ is str:
            if v not in rng:
                errors.append(f"{name} = {v!r} is invalid: must be {_describe(spec)}")
            continue
        if typ is int and (isinstance(v, bool) or not isinstance(v, (int, np.integer))):
            if not (isinstance(v, float) and v.is_integer()):
                errors.append(f"{name} = {v!r} is invalid: must be an integer {_describe(spec)}")
                continue
        try:
            x = float(v)
        except (TypeError, ValueError):
            errors.append(f"{name} = {v!r} is invalid: must be a number {_describe(spec)}")
            continue
        lo, hi, lo_open, hi_open = rng
        ok = math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)
        if not ok:
            errors.append(f"{name} = {v!r} is invalid: must be {_describe(spec)}" + (f" [{unit}]" if unit else ""))
    return errors


def validate(cfg: dict) -> None:
    """Raise ConfigError listing every invalid value of a resolved configuration."""
    errors = check_table(cfg, PARAMETERS)
    if not errors:
        if cfg["k1"] > cfg["kp"]:
            errors.append(f"k1 = {cfg['k1']} is invalid: must be <= kp = {cfg['kp']}")
        errors += linear_model_errors(cfg, cfg["kc_ratio"])
        errors += noncontact_errors(cfg)
        if cfg["noncontact_range"] > 2 * cfg["mean_radius"]:
            errors.append(
                f"noncontact_range = {cfg['noncontact_range']!r} m is invalid: must be <= 2 mean_radius = "
                f"{2 * cfg['mean_radius']:g} m (the pair lists grow as the cube of the reach)"
            )
        if not (cfg["r_inner"] < cfg["r_split"] < cfg["r_outer"]):
            errors.append(
                f"geometry r_inner = {cfg['r_inner']}, r_split = {cfg['r_split']}, "
                f"r_outer = {cfg['r_outer']} is invalid: must satisfy r_inner < r_split < r_outer"
            )
        a_max = cfg["mean_radius"] * (1 + cfg["polydispersity"])
        if cfg["r_outer"] - cfg["r_inner"] < 12 * a_max:
            errors.append(
                f"r_outer - r_inner = {cfg['r_outer'] - cfg['r_inner']:g} m is invalid: must be "
                f">= 12 largest radii = {12 * a_max:g} m"
            )
        if cfg["t_avg_start"] >= cfg["t_end"]:
            errors.append(f"t_avg_start = {cfg['t_avg_start']} is invalid: must be < t_end = {cfg['t_end']}")
        elif cfg["sensitivity"] and cfg["t_end"] - cfg["t_avg_start"] <= cfg["avg_interval"]:
            # sensitivity_variants: each half of the window must hold a snapshot
            errors.append(
                f"t_end - t_avg_start = {cfg['t_end'] - cfg['t_avg_start']:g} s is invalid with sensitivity = 1: "
                f"must be > avg_interval = {cfg['avg_interval']:g} s (each half of the window needs a snapshot)"
            )
        arc = math.radians(cfg["wedge"]) * cfg["r_inner"]
        if cfg["wedge"] < 360 and arc < 4 * a_max:
            errors.append(
                f"wedge = {cfg['wedge']} deg is invalid: the arc at r_inner ({arc:g} m) must be "
                f">= 4 largest radii ({4 * a_max:g} m)"
            )
        if cfg["dt"] > 0:
            limit = critical_dt_estimate(cfg) / 5
            if cfg["dt"] > limit:
                errors.append(
                    f"dt = {cfg['dt']:g} s is invalid: must be <= {limit:.3g} s, the stability limit "
                    f"t_c/5 of the lightest pair (default t_c/50 = {limit / 10:.3g} s)"
                )
    if errors:
        raise ConfigError("; ".join(errors))


def critical_dt_estimate(cfg: dict) -> float:
    """Contact duration t_c = pi / sqrt(kp / m12) of the two smallest particles (docs/PHYSICS.md §3.4)."""
    a_min = cfg["mean_radius"] * (1 - cfg["polydispersity"])
    m12 = 0.5 * cfg["density"] * 4.0 / 3.0 * math.pi * a_min**3
    return math.pi / math.sqrt(cfg["kp"] / m12)


def resolve(preset: str, overrides: dict) -> dict:
    if preset not in PRESETS:
        raise ConfigError(f"preset = {preset!r} is invalid: must be one of {', '.join(PRESETS)}")
    cfg = dict(PRESETS[preset])
    cfg.update({k: v for k, v in overrides.items() if v is not None})
    cfg["preset"] = preset
    validate(cfg)
    return cfg


def noncontact_errors(cfg: dict) -> list[str]:
    """The non-contact adhesion needs both its strength and its range (or neither)."""
    c, s = cfg.get("noncontact_adhesion", 0.0), cfg.get("noncontact_range", 0.0)
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 0 for v in (c, s)):
        return []  # reported by the range check
    if (c > 0) != (s > 0):
        zero, other = (
            ("noncontact_range", "noncontact_adhesion") if c > 0 else ("noncontact_adhesion", "noncontact_range")
        )
        return [f"{zero} = 0 is invalid with {other} = {cfg[other]!r}: must be > 0 (set both, or neither)"]
    return []


def linear_model_errors(cfg: dict, kc_ratio: float) -> list[str]:
    """The linear spring-dashpot has no adhesion and refers its Coulomb limit to max(0, f_n)."""
    if cfg.get("normal_model", "hysteretic") != "linear":
        return []
    errors = []
    if kc_ratio != 0:
        errors.append(f"kc_ratio = {kc_ratio!r} is invalid with normal_model = 'linear': must be 0 (no adhesion)")
    if cfg["coulomb_reference"] != "shifted":
        errors.append(
            f"coulomb_reference = {cfg['coulomb_reference']!r} is invalid with normal_model = 'linear': "
            "must be 'shifted' (mu*max(0, f_n))"
        )
    return errors


def parse_overrides(ns) -> dict:
    over = {}
    for name, unit, typ, rng, _ in PARAMETERS:
        v = getattr(ns, name)
        if v is None:
            continue
        try:
            over[name] = typ(v) if typ is not int else int(float(v)) if float(v).is_integer() else float("nan")
        except ValueError:
            raise ConfigError(
                f"{name} (--{name.replace('_', '-')}) = {v!r} is invalid: must be "
                f"{'a number ' if typ is not str else ''}{_describe(PARAM[name])}"
            )
        if typ is int and isinstance(over[name], float):
            raise ConfigError(
                f"{name} (--{name.replace('_', '-')}) = {v!r} is invalid: must be an integer "
                f"{_describe(PARAM[name])}"
            )
    return over


def read_config_file(path: str, params: dict | None = None) -> dict:
    """Parameters from a JSON file: an object whose keys are parameter names (or a full config.json,
    whose 'parameters' object is used). Unknown keys and wrong types are refused."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as e:
        raise ConfigError(f"--config {path}: cannot read it ({e.strerror or e})")
    except (ValueError, RecursionError) as e:
        raise ConfigError(f"--config {path}: not valid JSON ({type(e).__name__}: {e})")
    if isinstance(data, dict) and isinstance(data.get("parameters"), dict):
        data = data["parameters"]
    if not isinstance(data, dict):
        raise ConfigError(f"--config {path}: must hold a JSON object of parameters")
    params = PARAM if params is None else params  # (simple_shear.py passes its own table)
    allowed = set(params) | {"preset"}
    unknown = sorted(k for k in data if k not in allowed)
    if unknown:
        raise ConfigError(
            f"--config {path}: unknown parameter(s) {', '.join(map(repr, unknown))}; allowed: "
            + ", ".join(sorted(allowed))
        )
    out = {}
    for k, v in data.items():
        if k == "preset":
            out[k] = v
            continue
        typ = params[k][2]
        ok = isinstance(v, str) if typ is str else isinstance(v, (int, float)) and not isinstance(v, bool)
        if not ok:
            raise ConfigError(
                f"--config {path}: {k} = {v!r} is invalid: must be "
                f"{'a string' if typ is str else 'a number'} {_describe(params[k])}"
            )
        out[k] = v
    return out


def parse_ratios(text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise ConfigError(f"--kc-ratios = {text!r} is invalid: must be comma-separated numbers >= 0")
    if not vals or any(not math.isfinite(v) or v < 0 for v in vals):
        raise ConfigError(f"--kc-ratios = {text!r} is invalid: must be comma-separated numbers >= 0")
    names = [f"kc_{v:g}" for v in vals]
    if len(set(names)) != len(names):  # two values, one run directory
        raise ConfigError(f"--kc-ratios = {text!r} is invalid: the values must differ (in 6 significant digits)")
    return vals


def preset_and_overrides(ns, argv, ignore=(), overrides=None, reader=None, presets=None) -> tuple[str, dict]:
    """The preset and the parameter overrides of a command line: --config FILE's entries (without the
    keys in `ignore`), its "preset" unless --preset was given, and the flags over both. `overrides`,
    `reader` and `presets` are a scenario's flag parser, --config reader and presets (by default this
    scenario's: parse_overrides, read_config_file, PRESETS)."""
    over = (overrides or parse_overrides)(ns)
    presets = PRESETS if presets is None else presets
    preset = ns.preset
    if ns.config:
        from_file = (reader or read_config_file)(ns.config)
        for k in ignore:
            from_file.pop(k, None)
        if "preset" in from_file and not any(a == "--preset" or a.startswith("--preset=") for a in argv):
            preset = from_file["preset"]
        from_file.pop("preset", None)
        from_file.update(over)
        over = from_file
    if not isinstance(preset, str):
        raise ConfigError(f"preset = {preset!r} is invalid: must be one of {', '.join(presets)}")
    return preset, over
