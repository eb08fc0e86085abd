"""Regression tests: malformed run directories are refused by ``python3 -m analysis`` with exit
status 2 and one ``analysis: error:`` line naming the file and key, never a traceback.

Each case was a traceback (or a silently accepted bad value) found by tests/python/test_fuzz_cli.py.
"""
from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from analysis import load_run  # noqa: E402
from analysis.errors import AnalysisInputError  # noqa: E402

PY = "/usr/bin/python3"
NR, NZ = 5, 4
CFG = dict(
    kc_ratio=0.0,
    material=dict(density=2000.0),
    geometry=dict(r_inner=0.02, r_split=0.085, r_outer=0.11),
    mean_radius=0.001,
    f_rotation=0.01,
)


def fields(**over):
    f = dict(r=np.linspace(0.03, 0.1, NR), z=np.linspace(0.0, 0.03, NZ))
    for k in ("volume_fraction", "density", "omega", "strain_rate", "p", "tau"):
        f[k] = np.full((NR, NZ), 0.5)
    f.update(over)
    return f


def npz(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def particles(**over):
    p = dict(position=np.zeros((3, 3)), radius=np.ones(3), kind=np.zeros(3), displacement_per_second=np.zeros(3))
    p.update(over)
    return npz(**p)


def make_run(d: Path, cfg=CFG, flds=None, parts=None) -> Path:
    run = d / "run"
    run.mkdir()
    (run / "config.json").write_bytes(cfg if isinstance(cfg, bytes) else json.dumps(cfg).encode())
    (run / "fields.npz").write_bytes(npz(**(flds or fields())))
    if parts is not None:
        (run / "particles.npz").write_bytes(parts)
    return run


CASES = {
    "fields-r-text": (dict(flds=fields(r=np.array(list("abcde")))), "fields.npz", "'r'"),
    "fields-z-text": (dict(flds=fields(z=np.array(list("abcd")))), "fields.npz", "'z'"),
    "fields-z-bytes": (dict(flds=fields(z=np.array([b"a", b"b", b"c", b"d"]))), "fields.npz", "'z'"),
    "fields-sigma-text": (dict(flds=fields(sigma=np.full((NR, NZ, 3, 3), "x"))), "fields.npz", "'sigma'"),
    "fields-tau-text": (dict(flds=fields(tau=np.full((NR, NZ), "x"))), "fields.npz", "'tau'"),
    "fields-width-text": (dict(flds=fields(width=np.array("abc"))), "fields.npz", "'width'"),
    "fields-cutoff-bool": (dict(flds=fields(cutoff=np.array(True))), "fields.npz", "'cutoff'"),
    "particles-position-text": (dict(parts=particles(position=np.full((3, 3), "x"))), "particles.npz", "'position'"),
    "particles-radius-text": (dict(parts=particles(radius=np.array(["a", "b", "c"]))), "particles.npz", "'radius'"),
    "config-deeply-nested": (dict(cfg=b"[" * 100_000 + b"]" * 100_000), "config.json", "nested too deeply"),
    "config-huge-integer": (dict(cfg=b'{"kc_ratio": ' + b"9" * 5000 + b"}"), "config.json", "config.json"),
    "config-kc-ratio-true": (dict(cfg=dict(CFG, kc_ratio=True)), "config.json", "'kc_ratio'"),
    "config-kc-ratio-false": (dict(cfg=dict(CFG, kc_ratio=False)), "config.json", "'kc_ratio'"),
    "config-kc-ratio-text-number": (dict(cfg=dict(CFG, kc_ratio="0.5")), "config.json", "'kc_ratio'"),
    "config-mean-radius-true": (dict(cfg=dict(CFG, mean_radius=True)), "config.json", "'mean_radius'"),
    "config-f-rotation-overflow": (dict(cfg=dict(CFG, f_rotation=10**400)), "config.json", "'f_rotation'"),
    "config-averaging-width-text": (
        dict(cfg=dict(CFG, averaging=dict(width="abc"))),
        "config.json",
        "'averaging.width'",
    ),
    "config-averaging-list": (dict(cfg=dict(CFG, averaging=[1])), "config.json", "'averaging'"),
    "config-wall-layer-text": (
        dict(cfg=dict(CFG, geometry=dict(CFG["geometry"], wall_layer_thickness="x"))),
        "config.json",
        "'geometry.wall_layer_thickness'",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_load_run_refuses(name, tmp_path):
    kw, fname, key = CASES[name]
    run = make_run(tmp_path, **kw)
    with pytest.raises(AnalysisInputError) as exc:
        load_run(run)
    msg = str(exc.value)
    assert fname in msg and key in msg, msg
    assert "\n" not in msg


@pytest.mark.parametrize("name", sorted(CASES))
def test_cli_exit_2_without_traceback(name, tmp_path):
    kw, fname, key = CASES[name]
    run = make_run(tmp_path, **kw)
    res = subprocess.run(
        [PY, "-m", "analysis", str(run), "--out", str(tmp_path / "out"), "--no-figures", "-q"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("analysis: error: "), res.stderr
    assert fname in lines[0] and key in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


def test_valid_run_still_loads(tmp_path):
    run = make_run(
        tmp_path,
        cfg=dict(CFG, kc_ratio=1, averaging=dict(width=0.002, kernel="gauss")),
        flds=fields(
            width=np.array(0.002), n_snapshots=np.array(10), kernel=np.array("gauss"), strain_rate_half=np.array(True)
        ),
        parts=particles(kind=np.array([0, 1, 2])),
    )
    r = load_run(run)
    assert r.kc_ratio == 1.0 and r.width == 0.002 and r.kernel == "gauss"
    assert r.particles["position"].dtype == float
