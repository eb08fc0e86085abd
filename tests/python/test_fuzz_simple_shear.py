"""Fuzz test of scenarios/simple_shear.py's command line and configuration files, as
test_fuzz_cli.py does for the split-bottom scenario: every invalid flag value, config file and
--resume/--packing target is refused with exit status 2, one line that names the parameter (and
its allowed range), no traceback, and nothing written. Cases are generated from the scenario's own
parameter table with a fixed seed; the simulation entry points are replaced by failures, so that a
case that is not refused fails the test instead of running."""
from __future__ import annotations

import contextlib
import io
import json
import math
import random
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import simple_shear as ss  # noqa: E402

PY = "/usr/bin/python3"
SEED = 20261218
D = "@DIR@"  # replaced by the test's temporary directory


def invalid_texts(name: str, rng: random.Random) -> list[str]:
    _, _, typ, rng_, _ = ss.PARAM[name]
    if typ is str:
        return ["nonsense", "", rng.choice(rng_).upper() + "x"]
    lo, hi, lo_open, hi_open = rng_
    out = ["nan", "inf", "-inf", "abc", "", "1e400x"]
    out.append(f"{lo:g}" if lo_open else f"{lo - max(1.0, abs(lo)) * rng.uniform(0.01, 1):g}")
    if hi != math.inf:
        out.append(f"{hi:g}" if hi_open else f"{hi + max(1.0, abs(hi)) * rng.uniform(0.01, 1):g}")
    if typ is int:
        out.append(f"{lo + 1.5:g}")
    return out


def flag_cases(rng):
    out = ["--out", f"{D}/out"]
    return [
        (f"{name}={t!r}", ["--" + name.replace("_", "-"), t] + out, name)
        for name in ss.PARAM
        for t in invalid_texts(name, rng)
    ]


def config_cases(rng):
    cases = []
    for name in rng.sample(sorted(ss.PARAM), 10):
        typ = ss.PARAM[name][2]
        bad = "not a number" if typ is not str else 3.5
        cases.append((f"config-{name}-type", {"config.json": json.dumps({name: bad})}, name))
    cases += [
        ("config-unknown-key", {"config.json": json.dumps({"kpp": 1.0})}, "kpp"),
        ("config-not-json", {"config.json": "{garbage"}, "--config"),
        ("config-not-object", {"config.json": "[1, 2]"}, "--config"),
        ("config-bad-value", {"config.json": json.dumps({"pressure": -5})}, "pressure"),
    ]
    return [(k, ["--config", f"{D}/config.json", "--out", f"{D}/out"], files, name) for k, files, name in cases]


def cross_cases():
    out = ["--out", f"{D}/out"]
    return [
        ("two-rates", ["--shear-rate", "1", "--inertial-number", "0.01"] + out, "inertial_number"),
        ("steady-after-end", ["--strain", "1", "--steady-strain", "2"] + out, "steady_strain"),
        ("k1-above-kp", ["--k1", "600", "--kp", "500"] + out, "k1"),
        ("bad-preset", ["--preset", "nonsense"] + out, "preset"),
        ("resume-missing", ["--resume", f"{D}/nope"], "config.json"),
        ("resume-with-flags", ["--resume", f"{D}/nope", "--pressure", "10"], "--resume"),
        ("packing-missing", ["--packing", f"{D}/none.npz"] + out, "--packing"),
    ]


def generate():
    rng = random.Random(SEED)
    cases = [(k, argv, {}, name) for k, argv, name in flag_cases(rng)]
    cases += config_cases(rng)
    cases += [(k, argv, {}, name) for k, argv, name in cross_cases()]
    return cases


CASES = generate()


def _no_simulation(*a, **k):
    raise AssertionError("an input case reached the simulation: it was not invalid")


@pytest.fixture
def guarded(monkeypatch):
    monkeypatch.setattr(ss, "run", _no_simulation)  # (resume refuses bad targets before it simulates)


def materialise(files: dict, argv: list, d: Path) -> list[str]:
    for rel, content in files.items():
        (d / rel).write_text(content)
    return [a.replace(D, str(d)) for a in argv]


def check(rc, err: str, name: str):
    """Status 2, no traceback, and one error line naming the parameter. A value that argparse
    itself refuses ("-inf" reads as a flag) comes after argparse's usage lines, as in every
    argparse program; every other refusal is that one line alone."""
    assert rc == 2, f"exit status {rc!r}: {err!r}"
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert ": error: " in lines[-1], err
    if not lines[0].startswith("usage:"):
        assert len(lines) == 1, err
    flag = "--" + name.replace("_", "-")
    assert name in lines[-1] or flag in lines[-1], f"{name!r} not named: {lines[-1]!r}"


def test_the_generator_covers_every_parameter():
    named = {c[3] for c in CASES}
    assert set(ss.PARAM) <= named, set(ss.PARAM) - named
    assert len(CASES) >= 150, len(CASES)
    assert [c[0] for c in generate()] == [c[0] for c in CASES]  # deterministic


@pytest.mark.parametrize("kind,argv,files,name", CASES, ids=[f"{k:03d}-{c[0]}" for k, c in enumerate(CASES)])
def test_invalid_input_is_refused_cleanly(kind, argv, files, name, tmp_path, guarded):
    args = materialise(files, argv, tmp_path)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = ss.main(args)
        except SystemExit as e:  # argparse
            rc = e.code
    check(rc, err.getvalue(), name if not kind.startswith("config-not") else "--config")
    assert sorted(p.name for p in tmp_path.rglob("*")) == before, "a refused input wrote something"


SAMPLE = [CASES[k] for k in range(0, len(CASES), max(1, len(CASES) // 8))]


@pytest.mark.parametrize("kind,argv,files,name", SAMPLE, ids=[c[0] for c in SAMPLE])
def test_real_exit_status_in_a_subprocess(kind, argv, files, name, tmp_path):
    args = materialise(files, argv, tmp_path)
    res = subprocess.run(
        [PY, str(ROOT / "scenarios" / "simple_shear.py")] + args, cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    check(res.returncode, res.stderr, name if not kind.startswith("config-not") else "--config")
    assert not (tmp_path / "out").exists()
