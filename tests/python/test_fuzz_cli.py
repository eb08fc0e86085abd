"""Fuzz test of the command lines and configuration files.

Several hundred invalid command lines and configuration files for scenarios/split_bottom.py
(flags, ``--config FILE`` JSON, ``--resume DIR`` run directories), scenarios/contact_loop.py and
``python3 -m analysis``, generated deterministically (seeded ``random.Random``): wrong types, NaN
and infinities, negative and out-of-range values, unknown, ambiguous and misspelt flags, missing
values, garbage and truncated JSON, wrong JSON types, unknown keys, inconsistent geometry, a time
step above the stability limit, broken run directories.

Every case is invalid by construction (a case that could be valid gets one field forced
invalid), so nothing may start a simulation; as a safety net the functions that would start one
are replaced by ones that fail the test. For every case:

* the exit status is 2 (argparse errors raise SystemExit(2));
* nothing escapes as an exception (no traceback) and stderr has no "Traceback";
* stderr explains the failure: a line with ": error: " naming the offending parameter, flag,
  key or file;
* nothing is written: the case's directory (with --out inside it, and any run directory or
  configuration file) is exactly as before.

The CLIs are called in-process (fast); a sample of cases is rerun as real subprocesses to check
the real exit status. Cases that show known robustness bugs are collected in ``KNOWN_BUGS`` and
marked xfail(strict=True): when the bug is fixed they XPASS and fail, so move them to the cases
(``fixed_bug_cases`` holds those already fixed).
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import random
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import contact_loop as cl  # noqa: E402
import split_bottom as sb  # noqa: E402
from analysis import cli as analysis_cli  # noqa: E402

PY = "/usr/bin/python3"
SEED = 20_100_010
D = "{d}"  # placeholder for the case's directory in argv


@dataclass(frozen=True)
class Case:
    cli: str  # "split_bottom" | "contact_loop" | "analysis"
    kind: str  # what is wrong (for the test id)
    argv: tuple
    expect: tuple  # groups of alternatives: every group must have one alternative in stderr
    files: tuple = ()  # (relative path, bytes | None = directory) created before the call

    def key(self):
        return (self.cli, self.argv, self.files)


def groups(*names):
    """expect from names; a tuple inside means 'any of these'."""
    return tuple(n if isinstance(n, tuple) else (n,) for n in names)


def npz_bytes(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def js(obj) -> bytes:
    return json.dumps(obj).encode()


# ------------------------------------------------------------------------------------------------
# split_bottom.py
# ------------------------------------------------------------------------------------------------
FLAG = {name: "--" + name.replace("_", "-") for name in sb.PARAM}
ALL_SB_FLAGS = [a for act in sb.build_parser()._actions for a in act.option_strings if a.startswith("--")]
GARBAGE = ["abc", "1.0.0", "1e", "0x1g", "", " ", "1,5", "½", "True", "None", "[1]", "1 2", "5 m", "--", "nan%"]


def sb_out():
    return ("--out", f"{D}/out")


def invalid_values(name, rng):
    """Values of parameter `name` that are invalid on their own: (text for the flag, JSON value
    or None when the text has no JSON counterpart)."""
    _, _, typ, rng_, _ = sb.PARAM[name]
    out = []
    if typ is str:
        for v in ("", "Gauss", "box", rng_[0] + " ", rng_[0].upper(), ",".join(rng_), "none"):
            out.append((v, v))
        return out
    lo, hi, lo_open, hi_open = rng_
    out += [("nan", math.nan), ("inf", math.inf), ("-inf", -math.inf), ("NaN", math.nan), ("1e400", None)]
    if lo_open:
        out.append((repr(float(lo)) if typ is float else str(int(lo)), lo))
    below = lo - 10 ** rng.uniform(-6, 3)
    out.append((repr(below), below))
    if typ is int:
        below_i = int(math.floor(lo)) - rng.randint(1, 1000)
        out.append((str(below_i), below_i))
        frac = rng.randint(1, 100) + rng.choice([0.5, 0.25, 0.1])
        out.append((repr(frac), frac))
    if hi != math.inf:
        if hi_open:
            out.append((repr(hi) if typ is float else str(int(hi)), hi))
        above = hi + 10 ** rng.uniform(-3, 3) if typ is float else int(hi) + rng.randint(1, 10**6)
        out.append((repr(above) if typ is float else str(above), above))
    for g in rng.sample(GARBAGE, 3):
        out.append((g, g))
    return out


def other_valid_flags(rng, exclude, k):
    """k flags with per-parameter valid values (taken from the presets)."""
    names = [n for n in sb.PARAM if n not in exclude]
    out = []
    for n in rng.sample(names, k):
        v = sb.PRESETS[rng.choice(list(sb.PRESETS))][n]
        out += [FLAG[n], str(v)]
    return out


def sb_flag_cases(rng):
    cases = []
    for name in sb.PARAM:
        for text, _ in invalid_values(name, rng):
            preset = rng.choice(list(sb.PRESETS))
            form = rng.random()
            if form < 0.5 or text.startswith("-") and form < 0.8:  # "--x=--" too (was a known bug)
                flag = [f"{FLAG[name]}={text}"]
            else:
                flag = [FLAG[name], text]
            extra = other_valid_flags(rng, {name}, rng.randint(0, 2))
            argv = ["--preset", preset, *extra, *flag]
            cases.append(Case("split_bottom", f"flag-{name}", tuple(argv) + sb_out(), groups((name, FLAG[name]))))
    return cases


def base_cfg(preset, **over):
    cfg = dict(sb.PRESETS[preset])
    cfg.update(over)
    cfg["preset"] = preset
    return cfg


def cross_parameter_sets(rng, n_each):
    """(overrides, expected groups): each valid parameter by parameter, inconsistent together."""
    out = []
    for _ in range(n_each):
        p = rng.choice(list(sb.PRESETS))
        kp = rng.uniform(50, 1000)
        out.append((p, dict(kp=kp, k1=kp * rng.uniform(1.01, 10)), groups("k1", "kp")))
        ri = rng.uniform(0.01, 0.08)
        out.append(
            (
                p,
                dict(r_inner=ri, r_split=ri * rng.uniform(0.2, 1.0), r_outer=ri * rng.uniform(3, 6)),
                groups("r_inner < r_split < r_outer"),
            )
        )
        ro = rng.uniform(0.05, 0.2)
        out.append(
            (
                p,
                dict(r_inner=ro * rng.uniform(0.05, 0.3), r_split=ro * rng.uniform(1.0, 2.0), r_outer=ro),
                groups("r_inner < r_split < r_outer"),
            )
        )
        c = base_cfg(p)
        a_max = c["mean_radius"] * (1 + c["polydispersity"])
        ri = rng.uniform(0.02, 0.05)
        ro = ri + a_max * rng.uniform(3, 11.5)
        out.append(
            (
                p,
                dict(r_inner=ri, r_split=0.5 * (ri + ro), r_outer=ro, wedge=360.0),
                groups("r_outer - r_inner", "12 largest radii"),
            )
        )
        te = rng.uniform(0.1, 10)
        out.append((p, dict(t_end=te, t_avg_start=te * rng.uniform(1.0, 3.0)), groups("t_avg_start", "t_end")))
        wedge = math.degrees(4 * a_max / c["r_inner"]) * rng.uniform(0.05, 0.95)
        out.append((p, dict(wedge=wedge), groups("wedge", "arc")))
        kp = rng.uniform(100, 5000)
        c = base_cfg(p, kp=kp, k1=kp / 5)
        limit = sb.critical_dt_estimate(c) / 5
        out.append((p, dict(kp=kp, k1=kp / 5, dt=limit * 10 ** rng.uniform(0.05, 3)), groups("dt", "stability limit")))
    for p, over, _ in out:  # invalid by construction: check it
        with pytest.raises(sb.ConfigError):
            sb.validate(base_cfg(p, **over))
    return out


def sb_cross_cases(rng):
    cases = []
    for k, (p, over, exp) in enumerate(cross_parameter_sets(rng, 4)):
        if k % 2 == 0:
            argv = ["--preset", p]
            for n, v in over.items():
                argv += [f"{FLAG[n]}={v!r}"]
            cases.append(Case("split_bottom", "cross-flags", tuple(argv) + sb_out(), exp))
        else:
            cases.append(
                Case(
                    "split_bottom",
                    "cross-config",
                    ("--preset", p, "--config", f"{D}/c.json") + sb_out(),
                    exp,
                    (("c.json", js(over)),),
                )
            )
    return cases


def unknown_flag_names(rng, n):
    names, seen = [], set()
    letters = "abcdefghijklmnopqrstuvwxyz"
    fixed = [
        "--n_particles",
        "--kc_ratio",
        "--r-inner2",
        "--wedges",
        "--presets",
        "--dt2",
        "--outdir",
        "--config-file",
        "--Kp",
        "--KC-RATIO",
        "--resume-from",
        "--thread-count",
        "--seed_",
    ]
    while len(names) < n:
        cand = fixed.pop() if fixed else "--" + "".join(rng.choice(letters + "-") for _ in range(rng.randint(3, 12)))
        if cand in seen or cand.endswith("-") or any(f.startswith(cand) for f in ALL_SB_FLAGS):
            continue  # a prefix of a real flag is an accepted abbreviation
        seen.add(cand)
        names.append(cand)
    return names


def ambiguous_prefixes():
    out = []
    for p in ("--k", "--kc", "--r", "--t", "--c", "--s", "--g", "--r-", "--t-", "--settle", "--cg", "--f", "--p"):
        hits = [f for f in ALL_SB_FLAGS if f.startswith(p)]
        if len(hits) >= 2 and p not in ALL_SB_FLAGS:
            out.append(p)
    return out


def sb_argparse_cases(rng):
    cases = []
    for flag in unknown_flag_names(rng, 18):
        tail = [] if rng.random() < 0.5 else [rng.choice(["1", "0.5", "smoke", "x"])]
        cases.append(Case("split_bottom", "unknown-flag", ("--preset", "smoke", flag, *tail) + sb_out(), groups(flag)))
    for p in ambiguous_prefixes():
        cases.append(Case("split_bottom", "ambiguous-flag", (p, "1") + sb_out(), groups(p)))
    names = rng.sample(list(sb.PARAM), 10)
    for n in names:  # missing value: the flag is followed by another flag
        cases.append(
            Case("split_bottom", "missing-value", ("--preset", "smoke", FLAG[n], "--quiet") + sb_out(), groups(FLAG[n]))
        )
    for f in ("--preset", "--out", "--config", "--resume", "--kc-ratios", rng.choice(list(FLAG.values()))):
        cases.append(Case("split_bottom", "missing-value-at-end", ("--quiet", f), groups(f)))
    for junk in ("smoke", "results/x", "-", "kp=500"):
        cases.append(Case("split_bottom", "positional", (junk,) + sb_out(), groups(junk)))
    cases.append(Case("split_bottom", "store-true-with-value", ("--quiet=1",) + sb_out(), groups("--quiet")))
    return cases


def sb_misc_cases(rng):
    cases = []
    for text in ("abc", ",", "0,,x", "nan", "0,inf", "-1", "0;0.2", "1 2", "0x10", "0.1,-0.2", "inf"):
        form = ("--kc-ratios", text) if not text.startswith("-") else (f"--kc-ratios={text}",)
        cases.append(Case("split_bottom", "kc-ratios", ("--preset", "smoke", *form) + sb_out(), groups("--kc-ratios")))
    for p in ("nonsense", "", "SMOKE", "smoke ", "paper2", "quick,smoke", "Quick"):
        cases.append(Case("split_bottom", "preset", ("--preset", p) + sb_out(), groups("preset")))
    # An --out that is an existing file.
    cases.append(
        Case(
            "split_bottom",
            "out-is-file",
            ("--preset", "smoke", "--n-particles", "0", "--out", f"{D}/f"),
            groups("n_particles"),
            (("f", b"x"),),
        )
    )
    cases.append(
        Case(
            "split_bottom",
            "out-is-file",
            ("--preset", "smoke", "--out", f"{D}/f"),
            groups(("--out", "not a directory")),
            (("f", b"x"),),
        )
    )
    return cases


def cfg_case(kind, content, expect, extra=(), name="c.json"):
    files = ((name, content),) if content is not None else ()
    return Case(
        "split_bottom", kind, ("--preset", "smoke", *extra, "--config", f"{D}/{name}") + sb_out(), expect, files
    )


def sb_config_cases(rng):
    cases = []
    file_expect = groups("--config", "c.json")
    # Files that are not JSON objects of parameters.
    cases.append(
        Case(
            "split_bottom", "config-missing", ("--config", f"{D}/nope.json") + sb_out(), groups("--config", "nope.json")
        )
    )
    cases.append(
        Case(
            "split_bottom",
            "config-directory",
            ("--config", f"{D}/cfgdir") + sb_out(),
            groups("--config", "cfgdir"),
            (("cfgdir", None),),
        )
    )
    texts = [
        b"",
        b" ",
        b"\xff\xfe{}",
        b'\xef\xbb\xbf{"kp": 500}',
        b"{",
        b"}",
        b'{"kp": 500,}',
        b"{'kp': 500}",
        b'{"kp": 500 // comment\n}',
        b'{"kp": }',
        b"[]",
        b"[1, 2]",
        b'"smoke"',
        b"42",
        b"null",
        b"true",
        b'{"parameters": 5}',
        b'{"parameters": []}',
        b"\x00\x01\x02",
        b'{"kp": 500}{"kp": 1}',
        b"NaN",
    ]
    for t in texts:
        exp = groups("--config", "c.json", "parameters") if b"parameters" in t else file_expect
        cases.append(cfg_case("config-not-an-object", t, exp))
    for _ in range(6):  # random bytes that do not parse as an object
        while True:
            b = bytes(rng.randrange(256) for _ in range(rng.randint(1, 48)))
            try:
                if isinstance(json.loads(b.decode("utf-8")), dict):
                    continue
            except (ValueError, UnicodeDecodeError):
                pass
            break
        cases.append(cfg_case("config-random-bytes", b, file_expect))
    full = json.dumps({k: v for k, v in sb.PRESETS["smoke"].items()})
    for _ in range(5):  # truncated JSON
        cut = rng.randint(1, len(full) - 2)
        cases.append(cfg_case("config-truncated", full[:cut].encode(), file_expect))
    # Unknown keys.
    near = [
        "kc-ratio",
        "KP",
        "n_particle",
        "radius",
        "dt_",
        "Preset",
        "",
        "kc_ratios",
        "out",
        "resume",
        "mean radius",
        "r_inner ",
        "threads\u200b",
    ]
    for k in near + ["".join(rng.choice("abcdefghijk_") for _ in range(rng.randint(2, 9))) for _ in range(4)]:
        if k in sb.PARAM or k == "preset":
            continue
        cases.append(cfg_case("config-unknown-key", js({"kp": 500.0, k: 1}), groups("unknown parameter", repr(k))))
    # Wrong JSON types.
    numeric = [n for n in sb.PARAM if sb.PARAM[n][2] is not str]
    for n in rng.sample(numeric, 12):
        v = rng.choice(["500", True, False, None, [1.0], {"v": 1}, "1e-3", ""])
        cases.append(cfg_case("config-wrong-type", js({n: v}), groups(n)))
    for n in ("cg_kernel", "coulomb_reference"):
        for v in (1, None, True, ["gauss"], {"k": "gauss"}):
            cases.append(cfg_case("config-wrong-type", js({n: v}), groups(n)))
    # NaN, infinities, overflow, out-of-range values as JSON numbers.
    for n in rng.sample(numeric, 10):
        lit = rng.choice(["NaN", "Infinity", "-Infinity", "1e400", "-1e400"])
        cases.append(cfg_case("config-nonfinite", f'{{"{n}": {lit}}}'.encode(), groups(n)))
    for n in numeric:
        vals = [
            v
            for _, v in invalid_values(n, rng)
            if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        ]
        v = rng.choice(vals)
        cases.append(cfg_case("config-out-of-range", js({n: v}), groups(n)))
    # The preset key.
    for p in ("nonsense", 5, None, ["smoke"], {}, "", True):
        cases.append(
            Case(
                "split_bottom",
                "config-preset",
                ("--config", f"{D}/c.json") + sb_out(),
                groups("preset"),
                (("c.json", js({"preset": p})),),
            )
        )
    # A full config.json form with a bad parameter.
    for n in rng.sample(numeric, 4):
        v = rng.choice([v for _, v in invalid_values(n, rng) if isinstance(v, (int, float)) and math.isfinite(v)])
        params = dict(sb.PRESETS["smoke"], **{n: v})
        cases.append(cfg_case("config-full-form", js({"host": "yade_ext", "parameters": params}), groups(n)))
    # File and flags together: a valid file with a bad flag, a bad file with a bad flag.
    for n in rng.sample(numeric, 5):
        text = rng.choice([t for t, _ in invalid_values(n, rng)])
        cases.append(
            cfg_case("config-valid-flag-bad", js({"kc_ratio": 0.2}), groups((n, FLAG[n])), extra=(f"{FLAG[n]}={text}",))
        )
    for n in rng.sample(numeric, 4):
        cases.append(cfg_case("config-bad-flag-bad", js({n: -1.5}), groups((n, FLAG[n])), extra=(f"{FLAG[n]}=nan",)))
    cases.append(cfg_case("config-duplicate-key", b'{"kp": 500, "kp": -1}', groups("kp")))
    return cases


def run_dir_files(params=None, kc=0.0, checkpoint=b"x", config=None, extra=()):
    cfg = sb.resolve("smoke", {})
    good = sb.run_config_json(cfg, kc, {})
    if params is not None:
        good["parameters"].update(params)
    files = [("run/config.json", config if config is not None else js(good))]
    if checkpoint is not None:
        files.append(("run/checkpoint/state.npz", checkpoint))
    return tuple(files) + tuple(extra)


def good_state_npz_truncated():
    return npz_bytes(
        checkpoint_version=np.array(sb.CHECKPOINT_VERSION), time=np.array(0.1), position=np.zeros((50, 3))
    )[:-40]


def sb_resume_cases(rng):
    R = ("--resume", f"{D}/run", "--quiet")
    cases = [
        Case("split_bottom", "resume-missing-dir", ("--resume", f"{D}/nope"), groups("config.json")),
        Case("split_bottom", "resume-empty-dir", R, groups("config.json"), (("run", None),)),
        Case("split_bottom", "resume-config-garbage", R, groups("config.json"), run_dir_files(config=b"{garbage")),
        Case("split_bottom", "resume-config-not-utf8", R, groups("config.json"), run_dir_files(config=b"\xff\xfe")),
        Case(
            "split_bottom",
            "resume-config-no-kc",
            R,
            groups("config.json"),
            run_dir_files(config=js({"parameters": sb.PRESETS["smoke"]})),
        ),
        Case(
            "split_bottom",
            "resume-config-no-parameters",
            R,
            groups("config.json"),
            run_dir_files(config=js({"kc_ratio": 0.0})),
        ),
        # (a run directory without a checkpoint is not bad input: --resume starts it again,
        # tests/python/test_resume_any_phase.py)
        Case(
            "split_bottom",
            "resume-checkpoint-is-dir",
            R,
            groups("checkpoint/state.npz"),
            run_dir_files(checkpoint=None, extra=(("run/checkpoint/state.npz", None),)),
        ),
        Case("split_bottom", "resume-checkpoint-empty", R, groups("state.npz"), run_dir_files(checkpoint=b"")),
        Case(
            "split_bottom",
            "resume-checkpoint-garbage",
            R,
            groups("state.npz"),
            run_dir_files(checkpoint=b"PK\x03\x04" + bytes(rng.randrange(256) for _ in range(64))),
        ),
        Case(
            "split_bottom",
            "resume-checkpoint-truncated",
            R,
            groups("state.npz"),
            run_dir_files(checkpoint=good_state_npz_truncated()),
        ),
        Case(
            "split_bottom",
            "resume-checkpoint-foreign",
            R,
            groups("state.npz", "version"),
            run_dir_files(checkpoint=npz_bytes(foo=np.arange(3))),
        ),
        Case("split_bottom", "resume-bad-threads", R + ("--threads", "-1"), groups("threads"), run_dir_files()),
        Case("split_bottom", "resume-bad-t-end", R + ("--t-end", "nan"), groups("t_end"), run_dir_files()),
        Case("split_bottom", "resume-bad-flag-value", R + ("--kp", "abc"), groups("kp"), run_dir_files()),
    ]
    for n in rng.sample([n for n in sb.PARAM if sb.PARAM[n][2] is not str], 6):
        v = rng.choice([v for _, v in invalid_values(n, rng) if isinstance(v, (int, float)) and math.isfinite(v)])
        cases.append(Case("split_bottom", "resume-config-bad-parameter", R, groups(n), run_dir_files(params={n: v})))
    cases.append(
        Case(
            "split_bottom",
            "resume-config-inconsistent",
            R,
            groups("r_inner < r_split < r_outer"),
            run_dir_files(params=dict(r_split=0.07)),
        )
    )
    return cases


# ------------------------------------------------------------------------------------------------
# contact_loop.py
# ------------------------------------------------------------------------------------------------
def cl_out():
    return ("--out", f"{D}/out/loop.csv", "--no-plot")


def contact_loop_cases(rng):
    cases = []
    for opt in ("--radius", "--speed", "--dt"):
        for v in ("0", "-1", "nan", "inf", "-inf", "abc", "", "1e-3m"):
            arg = (f"{opt}={v}",) if rng.random() < 0.5 or v.startswith("-") else (opt, v)
            cases.append(Case("contact_loop", f"{opt[2:]}", arg + cl_out(), groups(opt)))
    cases.append(Case("contact_loop", "too-many-steps", ("--dt", "1e-15") + cl_out(), groups("--dt")))
    cases.append(Case("contact_loop", "too-many-steps", ("--speed", "1e-12") + cl_out(), groups("--speed")))
    for p in ("0", "", "0,abc", "0,0.6", "0,-1.5", "nan,0", "0;0.1", "0,inf", "0,,0.1", "0.1", "a,b,c", "0,0.05,9"):
        cases.append(Case("contact_loop", "path", (f"--path={p}",) + cl_out(), groups("--path")))
    bad = {
        "--kp": ["-1", "0", "nan", "inf"],
        "--k1": ["-1", "0", "600"],
        "--kc": ["-1", "nan"],
        "--phi-f": ["0", "1.5", "-0.1"],
        "--gamma-n": ["-1", "inf"],
        "--kt": ["-2", "nan"],
        "--mu": ["-1", "nan"],
        "--gamma-t": ["-1e-3", "inf"],
        "--density": ["0", "-2000", "nan"],
    }
    for opt, vals in bad.items():
        for v in vals:
            cases.append(Case("contact_loop", f"material{opt}", (f"{opt}={v}",) + cl_out(), groups(opt)))
    for opt in rng.sample(list(bad), 4):
        cases.append(
            Case("contact_loop", "material-garbage", (opt, rng.choice(["abc", "1,2", "x1"])) + cl_out(), groups(opt))
        )
    for v in ("foo", "", "Shifted"):
        cases.append(
            Case(
                "contact_loop",
                "coulomb-reference",
                ("--coulomb-reference", v) + cl_out(),
                groups("--coulomb-reference"),
            )
        )
    for f in ("--bogus", "--radius2", "--paths", "--kc_ratio"):
        cases.append(Case("contact_loop", "unknown-flag", (f, "1") + cl_out(), groups(f)))
    for f in ("--kp", "--path", "--dt"):
        cases.append(Case("contact_loop", "missing-value", cl_out() + (f,), groups(f)))
    return cases


# ------------------------------------------------------------------------------------------------
# python3 -m analysis
# ------------------------------------------------------------------------------------------------
ANA_CFG = dict(
    kc_ratio=0.0,
    material=dict(density=2000.0),
    geometry=dict(r_inner=0.02, r_split=0.045, r_outer=0.06),
    mean_radius=1.1e-3,
    f_rotation=0.1,
)


def ana_fields(**over):
    f = dict(r=np.linspace(0.02, 0.06, 5), z=np.linspace(0.0, 0.02, 4))
    for k in ("volume_fraction", "density", "omega", "strain_rate", "p", "tau"):
        f[k] = np.ones((5, 4))
    f.update(over)
    return {k: v for k, v in f.items() if v is not None}


def ana_run(cfg=ANA_CFG, fields=None, extra=()):
    files = [("run/config.json", cfg if isinstance(cfg, bytes) else js(cfg))]
    if fields is not False:
        files.append(("run/fields.npz", fields if isinstance(fields, bytes) else npz_bytes(**(fields or ana_fields()))))
    return tuple(files) + tuple(extra)


def ana_out():
    return ("--out", f"{D}/out", "--no-figures", "-q")


def analysis_cases(rng):
    cases = []
    run = (f"{D}/run",)
    for opt, vals in {
        "--nu-surface": ["0", "1", "2", "-0.5", "nan", "abc", "inf"],
        "--gamma-dot-c": ["0", "-1", "nan", "inf", "abc"],
        "--wall-margin": ["-1", "nan", "inf", "abc"],
        "--mu-reference": ["0", "-1", "nan"],
        "--depths": ["0", "1", "1.5", "abc", "nan"],
    }.items():
        for v in vals:
            cases.append(Case("analysis", f"flag{opt}", run + (f"{opt}={v}",) + ana_out(), groups(opt)))
    cases.append(Case("analysis", "depths-one-bad", run + ("--depths", "0.5", "x") + ana_out(), groups("--depths")))
    cases.append(Case("analysis", "rst-locus", run + ("--rst-locus", "cubic") + ana_out(), groups("--rst-locus")))
    for f in ("--bogus", "--outdir", "--no-figure-s", "--gamma_dot_c"):
        cases.append(Case("analysis", "unknown-flag", run + (f,) + ana_out(), groups(f)))
    cases.append(Case("analysis", "missing-value", run + ("--no-figures", "--out"), groups("--out")))
    cases.append(Case("analysis", "no-run-dir", ana_out(), groups("RUN_DIR")))
    cases.append(Case("analysis", "compare-one", ("--compare", f"{D}/run") + ana_out(), groups("--compare")))
    cases.append(
        Case("analysis", "labels-count", (f"{D}/a", f"{D}/b", "--labels", "x") + ana_out(), groups("--labels"))
    )
    # Broken run directories.
    cases.append(Case("analysis", "dir-missing", (f"{D}/nope",) + ana_out(), groups("nope")))
    cases.append(Case("analysis", "dir-is-file", (f"{D}/f",) + ana_out(), groups("run directory"), (("f", b"x"),)))
    cases.append(Case("analysis", "dir-empty", run + ana_out(), groups("config.json"), (("run", None),)))
    for cfgb in (b"{", b"[]", b"\xff", b"null", b'"x"'):
        cases.append(Case("analysis", "config-garbage", run + ana_out(), groups("config.json"), ana_run(cfg=cfgb)))
    for key in ("kc_ratio", "mean_radius", "f_rotation"):
        for v in (None, "abc", math.nan, -1.0, [1]):
            if key == "kc_ratio" and v == -1.0:
                continue  # kc_ratio may be any finite number for the analysis
            c = dict(ANA_CFG, **{key: v})
            cases.append(
                Case("analysis", "config-bad-key", run + ana_out(), groups("config.json", key), ana_run(cfg=c))
            )
    c = dict(ANA_CFG)
    del c["material"]
    cases.append(Case("analysis", "config-missing-key", run + ana_out(), groups("material.density"), ana_run(cfg=c)))
    c = dict(ANA_CFG, geometry=dict(r_inner=0.05, r_split=0.045, r_outer=0.06))
    cases.append(
        Case("analysis", "config-geometry", run + ana_out(), groups("r_inner < r_split < r_outer"), ana_run(cfg=c))
    )
    cases.append(Case("analysis", "fields-missing", run + ana_out(), groups("fields.npz"), ana_run(fields=False)))
    for fb in (b"", b"garbage", b"PK\x03\x04xx"):
        cases.append(Case("analysis", "fields-garbage", run + ana_out(), groups("fields.npz"), ana_run(fields=fb)))
    for k in rng.sample(["volume_fraction", "density", "omega", "strain_rate", "p", "tau", "r", "z"], 4):
        cases.append(
            Case(
                "analysis",
                "fields-missing-key",
                run + ana_out(),
                groups("fields.npz", k),
                ana_run(fields=ana_fields(**{k: None})),
            )
        )
    for over, word in (
        (dict(r=np.ones((2, 3))), "'r'"),
        (dict(z=np.array([0.0, 1.0])), "'z'"),
        (dict(r=np.array([0.05, 0.04, 0.03, 0.02, 0.01])), "'r'"),
        (dict(tau=np.ones((4, 5))), "'tau'"),
        (dict(p=np.full((5, 4), "x")), "'p'"),
        (dict(sigma=np.ones((5, 4, 3))), "'sigma'"),
    ):
        cases.append(
            Case(
                "analysis",
                "fields-bad-array",
                run + ana_out(),
                groups("fields.npz", word),
                ana_run(fields=ana_fields(**over)),
            )
        )
    part = npz_bytes(
        position=np.zeros((3, 2)), radius=np.ones(3), kind=np.zeros(3), displacement_per_second=np.zeros(3)
    )
    cases.append(
        Case(
            "analysis",
            "particles-bad",
            run + ana_out(),
            groups("particles.npz"),
            ana_run(extra=(("run/particles.npz", part),)),
        )
    )
    cases.append(
        Case(
            "analysis",
            "particles-missing-key",
            run + ana_out(),
            groups("particles.npz", "radius"),
            ana_run(extra=(("run/particles.npz", npz_bytes(position=np.zeros((3, 3)))),)),
        )
    )
    for sb_ in (b"{", b"[1]"):
        cases.append(
            Case(
                "analysis",
                "run-stats-bad",
                run + ana_out(),
                groups("run_stats.json"),
                ana_run(extra=(("run/run_stats.json", sb_),)),
            )
        )
    return cases


# ------------------------------------------------------------------------------------------------
# Robustness bugs that were known (xfail strict) and are fixed: regular cases now (regressions).
# ------------------------------------------------------------------------------------------------
DEEP_JSON = b"[" * 100_000 + b"]" * 100_000


def fixed_bug_cases():
    R = ("--resume", f"{D}/run", "--quiet")
    smoke = sb.run_config_json(sb.resolve("smoke", {}), 0.0, {})
    return [
        # split_bottom.resume_run: config.json decoding caught only ValueError/KeyError.
        Case("split_bottom", "resume-config-top-level-list", R, groups("config.json"), run_dir_files(config=b"[1, 2]")),
        Case(
            "split_bottom",
            "resume-config-kc-null",
            R,
            groups("config.json"),
            run_dir_files(config=js(dict(smoke, kc_ratio=None))),
        ),
        Case(
            "split_bottom",
            "resume-config-kc-bool",
            R,
            groups("config.json", "kc_ratio"),
            run_dir_files(config=js(dict(smoke, kc_ratio=True))),
        ),
        Case(
            "split_bottom",
            "resume-config-parameters-list",
            R,
            groups("config.json"),
            run_dir_files(config=js(dict(smoke, parameters=[1, 2]))),
        ),
        Case("split_bottom", "resume-config-deeply-nested", R, groups("config.json"), run_dir_files(config=DEEP_JSON)),
        # split_bottom.resume_run: the checkpoint's arrays were decoded outside any try.
        Case(
            "split_bottom",
            "resume-checkpoint-missing-keys",
            R,
            groups("state.npz"),
            run_dir_files(checkpoint=npz_bytes(checkpoint_version=np.array(sb.CHECKPOINT_VERSION))),
        ),
        Case(
            "split_bottom",
            "resume-checkpoint-version-array",
            R,
            groups("state.npz"),
            run_dir_files(checkpoint=npz_bytes(checkpoint_version=np.arange(3))),
        ),
        Case(
            "split_bottom",
            "resume-checkpoint-version-text",
            R,
            groups("state.npz"),
            run_dir_files(checkpoint=npz_bytes(checkpoint_version=np.array("abc"))),
        ),
        # split_bottom: RecursionError (a RuntimeError) was reported as a blow-up, exit 3.
        cfg_case("config-deeply-nested", DEEP_JSON, groups("--config", "c.json")),
        # split_bottom: --kc-ratios "" was ignored (a single run started) instead of refused.
        Case(
            "split_bottom",
            "kc-ratios-empty",
            ("--preset", "smoke", "--kc-ratios", "") + sb_out(),
            groups("--kc-ratios"),
        ),
        # argparse (Python 3.11) turns "--flag=--" into the value [] (not a string): split_bottom
        # then failed with a TypeError traceback, and an empty list is falsy, so "--config=--" /
        # "--resume=--" were silently ignored and a run of the default preset started (and
        # "--out=--" wrote to the default results/ folder).
        Case("split_bottom", "flag-equals-double-dash", ("--preset", "smoke", "--kp=--") + sb_out(), groups("--kp")),
        Case(
            "split_bottom",
            "config-equals-double-dash",
            ("--preset", "smoke", "--config=--") + sb_out(),
            groups("--config"),
        ),
        Case("split_bottom", "resume-equals-double-dash", ("--resume=--", "--quiet") + sb_out(), groups("--resume")),
        Case("split_bottom", "out-equals-double-dash", ("--preset", "smoke", "--out=--"), groups("--out")),
        Case(
            "split_bottom",
            "kc-ratios-equals-double-dash",
            ("--preset", "smoke", "--kc-ratios=--") + sb_out(),
            groups("--kc-ratios"),
        ),
        # analysis: non-numeric arrays and metadata, deep JSON escaped as ValueError/RecursionError.
        Case(
            "analysis",
            "fields-r-text",
            (f"{D}/run",) + ana_out(),
            groups("fields.npz", "'r'"),
            ana_run(fields=ana_fields(r=np.array(list("abcde")))),
        ),
        Case(
            "analysis",
            "fields-sigma-text",
            (f"{D}/run",) + ana_out(),
            groups("fields.npz", "sigma"),
            ana_run(fields=ana_fields(sigma=np.full((5, 4, 3, 3), "x"))),
        ),
        Case(
            "analysis",
            "fields-width-text",
            (f"{D}/run",) + ana_out(),
            groups("fields.npz", "width"),
            ana_run(fields=ana_fields(width=np.array("abc"))),
        ),
        Case(
            "analysis",
            "particles-position-text",
            (f"{D}/run",) + ana_out(),
            groups("particles.npz", "position"),
            ana_run(
                extra=(
                    (
                        "run/particles.npz",
                        npz_bytes(
                            position=np.full((3, 3), "x"),
                            radius=np.ones(3),
                            kind=np.zeros(3),
                            displacement_per_second=np.zeros(3),
                        ),
                    ),
                )
            ),
        ),
        Case(
            "analysis", "config-deeply-nested", (f"{D}/run",) + ana_out(), groups("config.json"), ana_run(cfg=DEEP_JSON)
        ),
    ]


def resume_extra_cases():
    """With --resume the run's parameters come from its config.json: only --threads and --quiet
    may be given; any other parameter flag, --kc-ratios or --config is refused, naming it."""
    R = ("--resume", f"{D}/run", "--quiet")
    cases = [
        Case("split_bottom", "resume-with-t-end", R + ("--t-end", "0.5"), groups("t_end", "--resume"), run_dir_files()),
        Case("split_bottom", "resume-with-kp", R + ("--kp=500",), groups("kp", "--resume"), run_dir_files()),
        Case(
            "split_bottom",
            "resume-with-two",
            R + ("--threads", "2", "--seed", "3", "--dt", "1e-6"),
            groups("seed", "dt", "--resume"),
            run_dir_files(),
        ),
        Case(
            "split_bottom",
            "resume-with-kc-ratios",
            R + ("--kc-ratios", "0,0.1"),
            groups("--kc-ratios", "--resume"),
            run_dir_files(),
        ),
        Case(
            "split_bottom",
            "resume-with-config",
            R + ("--config", f"{D}/c.json"),
            groups("--config", "--resume"),
            run_dir_files(extra=(("c.json", js({"threads": 2})),)),
        ),
        # were silently ignored with --resume (fixed): --preset and --out are refused too
        Case("split_bottom", "resume-with-preset", R + ("--preset", "quick"), groups("--preset"), run_dir_files()),
        Case("split_bottom", "resume-with-out", R + sb_out(), groups("--out"), run_dir_files()),
    ]
    for c in cases:  # every flag named exists
        assert all(a.split("=")[0] in ALL_SB_FLAGS for a in c.argv if a.startswith("--")), c.argv
    return cases


# ------------------------------------------------------------------------------------------------
# Known robustness bugs: each documents a traceback, a wrong exit status or an input that is
# silently ignored (test_known_robustness_bugs_still_fail checks that they still show it).
# ------------------------------------------------------------------------------------------------
def known_bug_cases():
    return []


def generate_cases():
    rng = random.Random(SEED)
    cases = (
        sb_flag_cases(rng)
        + sb_cross_cases(rng)
        + sb_argparse_cases(rng)
        + sb_misc_cases(rng)
        + sb_config_cases(rng)
        + sb_resume_cases(rng)
        + contact_loop_cases(rng)
        + analysis_cases(rng)
        + resume_extra_cases()
        + fixed_bug_cases()
        # argparse (Python 3.11) turns "--kp=--" into []: refused with exit 2 (fixed)
        + [Case("contact_loop", "flag-equals-double-dash", ("--kp=--",) + cl_out(), groups("--kp"))]
    )
    return cases


CASES = generate_cases()
KNOWN_BUGS = known_bug_cases()


def case_id(c: Case, k: int) -> str:
    return f"{k:03d}-{c.cli}-{c.kind}"


# ------------------------------------------------------------------------------------------------
# Running a case
# ------------------------------------------------------------------------------------------------
def materialise(case: Case, d: Path):
    for rel, content in case.files:
        p = d / rel
        if content is None:
            p.mkdir(parents=True, exist_ok=True)
        else:
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(content)
    return [a.replace(D, str(d)) for a in case.argv]


def snapshot(d: Path) -> dict:
    out = {}
    for p in sorted(d.rglob("*")):
        st = p.stat()
        out[str(p.relative_to(d))] = (
            p.is_dir(),
            st.st_size,
            st.st_mtime_ns,
            p.read_bytes() if p.is_file() and st.st_size < 1 << 16 else None,
        )
    return out


def _no_simulation(*a, **k):
    raise AssertionError("an input case reached the simulation: it was not invalid")


@pytest.fixture
def guarded(monkeypatch):
    """Replace every entry into a simulation or an analysis by a failure."""
    monkeypatch.setattr(sb, "packing_for", _no_simulation)
    monkeypatch.setattr(sb.Run, "run", _no_simulation)
    monkeypatch.setattr(cl, "run_probe", _no_simulation)
    monkeypatch.setattr(analysis_cli, "analyse", _no_simulation)
    saved = list(sys.path)
    yield
    sys.path[:] = saved  # contact_loop.main prepends the repository on every call


MAINS = {"split_bottom": sb.main, "contact_loop": cl.main, "analysis": analysis_cli.main}


def call_in_process(case: Case, argv):
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = MAINS[case.cli](argv)
        except SystemExit as e:  # argparse: status 2
            rc = e.code
    return rc, err.getvalue()


def check_result(case: Case, rc, stderr: str):
    assert rc == 2, f"exit status {rc!r}, stderr: {stderr!r}"
    assert "Traceback" not in stderr, stderr
    assert any(": error: " in line for line in stderr.splitlines()), stderr
    for alternatives in case.expect:
        assert any(a in stderr for a in alternatives), (alternatives, stderr)


def run_case(case: Case, d: Path):
    argv = materialise(case, d)
    before = snapshot(d)
    rc, stderr = call_in_process(case, argv)
    check_result(case, rc, stderr)
    assert snapshot(d) == before, "a refused input wrote something"
    assert not (d / "out").exists()


# ------------------------------------------------------------------------------------------------
# Tests
# ------------------------------------------------------------------------------------------------
def test_the_generator_gives_enough_distinct_cases():
    keys = [c.key() for c in CASES + KNOWN_BUGS]
    assert len(set(keys)) == len(keys), "the generator repeats cases"
    n = {cli: sum(c.cli == cli for c in CASES) for cli in MAINS}
    assert n["split_bottom"] >= 200 and n["contact_loop"] >= 30 and n["analysis"] >= 30, n
    configs = sum(c.cli == "split_bottom" and "--config" in c.argv for c in CASES)
    assert configs >= 60, configs
    # Deterministic: the same seed gives the same cases.
    assert [c.key() for c in generate_cases()] == [c.key() for c in CASES]


@pytest.mark.parametrize("case", CASES, ids=[case_id(c, k) for k, c in enumerate(CASES)])
def test_invalid_input_is_refused_cleanly(case, tmp_path, guarded):
    run_case(case, tmp_path)


def test_known_robustness_bugs_still_fail(tmp_path, guarded):
    """Each case of KNOWN_BUGS (none at present) must still show its bug: once one is fixed, this
    fails and the case moves to the cases above. One test, not a parametrisation, so that an empty
    list is a pass and not a skipped test."""
    for k, case in enumerate(KNOWN_BUGS):
        (tmp_path / str(k)).mkdir()
        with pytest.raises(AssertionError):
            run_case(case, tmp_path / str(k))


SUBPROCESS_SAMPLE = [CASES[k] for k in np.linspace(0, len(CASES) - 1, 12).astype(int)]


@pytest.mark.parametrize("case", SUBPROCESS_SAMPLE, ids=[f"{c.cli}-{c.kind}" for c in SUBPROCESS_SAMPLE])
def test_real_exit_status_in_a_subprocess(case, tmp_path):
    argv = materialise(case, tmp_path)
    before = snapshot(tmp_path)
    cmd = {
        "split_bottom": [PY, str(ROOT / "scenarios" / "split_bottom.py")],
        "contact_loop": [PY, str(ROOT / "scenarios" / "contact_loop.py")],
        "analysis": [PY, "-m", "analysis"],
    }[case.cli]
    res = subprocess.run(cmd + argv, cwd=ROOT, capture_output=True, text=True, timeout=120)
    check_result(case, res.returncode, res.stderr)
    assert snapshot(tmp_path) == before
