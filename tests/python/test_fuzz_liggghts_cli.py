"""Fuzz test of the LIGGGHTS host's command line (scenarios/liggghts/split_bottom_liggghts.py).

For every parameter flag it shares with split_bottom.py, values that are invalid by construction
(NaN, ±inf, text, empty, just outside each finite bound, a fraction for an integer, an unknown
choice), and for its own flags (--np, --hostfile, --packing, --preset, --out) the same kind of
values, plus the split_bottom.py flags that have no meaning for LIGGGHTS. Called in-process, with
the functions that would settle a packing or start LIGGGHTS replaced by ones that fail the test.
Every case must exit with status 2, print one line on stderr that names the parameter (argparse's
own refusals: a usage line and an error line naming the flag), and write nothing.
"""
from __future__ import annotations

import json
import math
import random
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scenarios"))
sys.path.insert(0, str(ROOT / "scenarios" / "liggghts"))
import split_bottom as sb  # noqa: E402
import split_bottom_liggghts as sl  # noqa: E402

PROG = "split_bottom_liggghts.py: error: "
BASE = [
    "--preset",
    "smoke",
    "--wedge",
    "90",
    "--r-inner",
    "0.005",
    "--r-split",
    "0.015",
    "--r-outer",
    "0.025",
    "--quiet",
]


def bad_values(spec) -> list[str]:
    name, unit, typ, rng, _ = spec
    if typ is str:
        return ["bogus", "", "GAUSS " + str(rng[0])]
    lo, hi, lo_open, hi_open = rng
    vals = ["nan", "inf", "-inf", "abc", "", "1e400"]
    if math.isfinite(lo):
        vals.append(repr(lo) if lo_open else repr(lo - 1.0 if typ is int else lo - 0.5 * max(abs(lo), 1e-3)))
    if math.isfinite(hi):
        vals.append(repr(hi) if hi_open else repr(hi + 1.0 if typ is int else hi + 0.5 * max(abs(hi), 1.0)))
    if typ is int:
        vals.append("1.5")
    return vals


def cases():
    out = []
    for spec in sb.PARAMETERS:
        if spec[0] in sl.NOT_HERE:
            continue
        flag = "--" + spec[0].replace("_", "-")
        for v in bad_values(spec):
            out.append((f"{spec[0]}={v!r}", [flag, v], spec[0]))
    for v in ("0", "-2", "1025", "1.5", "two", "", " 2x"):
        out.append((f"np={v!r}", ["--np", v], "np"))
    out.append(("hostfile-missing", ["--np", "2", "--hostfile", "{d}/no_such_file"], "hostfile"))
    out.append(("hostfile-one-rank", ["--np", "1", "--hostfile", "{d}/hosts"], "hostfile"))
    out.append(("packing-missing", ["--packing", "{d}/none.npz"], "packing"))
    out.append(("packing-not-npz", ["--packing", "{d}/hosts"], "packing"))
    out.append(("packing-other-parameters", ["--packing", "{d}/other.npz"], "packing"))
    out.append(("preset-unknown", ["--preset", "papers"], "preset"))
    out.append(("out-is-a-file", ["--out", "{d}/hosts"], "out"))
    out.append(("wedge-not-a-divisor", ["--wedge", "70"], "wedge"))
    for name in sl.NOT_HERE:  # split_bottom.py's, not this host's
        out.append((f"not-here-{name}", ["--" + name.replace("_", "-"), "1"], name.replace("_", "-")))
    # A seeded sample of two bad flags at once: the first refusal names one of them.
    rng = random.Random(24)
    singles = [c for c in out if not c[0].startswith(("not-here", "hostfile", "packing", "out-"))]
    for k in range(12):
        a, b = rng.sample(singles, 2)
        if a[2] != b[2]:
            out.append((f"pair{k}:{a[0]}+{b[0]}", a[1] + b[1], (a[2], b[2])))
    return out


CASES = cases()


@pytest.fixture
def case_dir(tmp_path, monkeypatch):
    (tmp_path / "hosts").write_text("localhost slots=2\n")
    other = dict(
        sb.unpack_state(
            {
                "packing_key": json.dumps({"n_particles": 7}),
                "time": 0.0,
                "dt": 1e-6,
                "wedge": 0.1,
                "fill_height": 0.0,
                "wall_layer_thickness": 0.0,
                "bottom_layer_height": 0.0,
                "step": 0,
                "state_version": 1,
            }
        )
    )
    np.savez(
        tmp_path / "other.npz",
        packing_key=np.array(json.dumps({"n_particles": 7})),
        **{k: np.asarray(v) for k, v in other.items()},
    )

    def forbidden(*a, **k):
        raise AssertionError("an invalid command line started work")

    monkeypatch.setattr(sl, "run", forbidden)
    monkeypatch.setattr(sb, "packing_for", forbidden)
    monkeypatch.setattr(sl, "command", lambda n, h=None: ["liggghts"])  # present or not: refused first
    return tmp_path


@pytest.mark.parametrize("argv,names", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_an_invalid_command_line_exits_2_naming_the_parameter_and_writes_nothing(case_dir, argv, names, capsys):
    before = sorted(p.name for p in case_dir.iterdir())
    argv = [a.replace("{d}", str(case_dir)) for a in argv]
    out = case_dir / "run"
    code = None
    try:
        code = sl.main(BASE + argv + ([] if "--out" in argv else ["--out", str(out)]))
    except SystemExit as e:  # argparse
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    names = names if isinstance(names, tuple) else (names,)
    names = names + tuple(n.replace("_", "-") for n in names)  # argparse names the flag
    if lines and lines[0].startswith("usage:"):
        assert any(n in lines[-1] for n in names) and "error:" in lines[-1], lines
    else:
        assert len(lines) == 1 and lines[0].startswith(PROG), lines
        assert any(n in lines[0] for n in names), lines
    assert sorted(p.name for p in case_dir.iterdir()) == before
