#!/usr/bin/env python3
"""Fingerprint of the engine's arithmetic: SHA-256 of the final positions, velocities and spins of
a tiny split-bottom run (settling, wall cut, 0.24 s of shear; ≈ 10 s).

Two builds with the same fingerprint produce the same trajectories bit for bit, so a run carried
between stages (runs/README.md) may be resumed by either and stays one bitwise-continuous run.
A different fingerprint is not an error of the engine (a deliberate change of its arithmetic, or
another libm), but a carried run resumed by such a build continues with other bits: say so.

Usage
    /usr/bin/python3 scripts/engine_fingerprint.py                 # prints the fingerprint
    /usr/bin/python3 scripts/engine_fingerprint.py --expect HASH   # exit 1 if it differs
"""
from __future__ import annotations

import argparse
import hashlib
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TINY = [
    "--preset",
    "smoke",
    "--n-particles",
    "250",
    "--t-end",
    "0.24",
    "--t-avg-start",
    "0.08",
    "--checkpoint-interval",
    "0.08",
    "--settle-max-time",
    "0.3",
    "--quiet",
]


def fingerprint(threads: int = 1) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        res = subprocess.run(
            [
                sys.executable,
                str(ROOT / "scenarios" / "split_bottom.py"),
                *TINY,
                "--threads",
                str(threads),
                "--out",
                str(out),
            ],
            capture_output=True,
            text=True,
        )
        if res.returncode != 0:
            raise RuntimeError(f"the tiny run failed ({res.returncode}): {res.stderr.strip()}")
        with np.load(out / "particles.npz") as z:
            h = hashlib.sha256()
            for key in ("position", "velocity", "angular_velocity"):
                h.update(np.ascontiguousarray(z[key], dtype=np.float64).tobytes())
    return h.hexdigest()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="engine_fingerprint.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--expect", default=None, help="fingerprint to compare with (exit status 1 if different)")
    ap.add_argument(
        "--threads",
        type=int,
        default=1,
        help="OpenMP threads of the tiny run (default 1; " "the result must not depend on it)",
    )
    ns = ap.parse_args(argv)
    if ns.threads < 0:
        print("engine_fingerprint.py: error: --threads must be >= 0", file=sys.stderr)
        return 2
    try:
        fp = fingerprint(ns.threads)
    except RuntimeError as e:
        print(f"engine_fingerprint.py: error: {e}", file=sys.stderr)
        return 2
    print(fp)
    if ns.expect is not None and fp != ns.expect.strip():
        print(
            f"engine_fingerprint.py: differs from the expected {ns.expect.strip()}: this build's trajectories "
            "are not bit-identical to that build's",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
