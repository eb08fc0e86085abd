#!/usr/bin/env python3
"""Engine speed on the state of a shear run's checkpoint (a sheared packing, averagers on).

    /usr/bin/python3 bench/checkpoint_speed.py runs/reduced_sweep/kc_0.2 --threads 1 --steps 300 --reps 8

loads RUN_DIR/config.json and RUN_DIR/checkpoint/state.npz into `split_bottom.Run` as `--resume`
would (nothing is written to RUN_DIR), runs 200 steps to warm up, then `--reps` times `--steps`
steps, and prints one JSON object: the best and the median steps/s over the repetitions, particle-
steps/s, and a hash of the final positions (equal hashes: the same bits, e.g. two builds compared).
The best of several short repetitions is what compares builds on a host whose speed drifts: run
each build in turn, several rounds.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import numpy as np  # noqa: E402

import split_bottom as sb  # noqa: E402


def load_run(ye, run_dir: Path, threads: int, scratch: Path):
    cfg_path, ck = run_dir / "config.json", run_dir / "checkpoint" / "state.npz"
    if not cfg_path.is_file() or not ck.is_file():
        raise SystemExit(
            f"checkpoint_speed.py: {run_dir} has no config.json and checkpoint/state.npz "
            "(RUN_DIR must be a shear run directory with a checkpoint)"
        )
    saved = json.loads(cfg_path.read_text())
    cfg = dict(saved["parameters"])
    cfg["threads"] = threads
    state, averager, sensitivity = sb.split_checkpoint_state(sb.load_npz(ck))
    # Anything the engines write (VTK files where the run records them) goes to `scratch`: the
    # run's own directory stays untouched.
    run = sb.Run(ye, cfg, float(saved["kc_ratio"]), scratch, lambda *a: None, True)
    run.setup(state, averager, resuming=True, sensitivity_state=sensitivity)
    run.scene.dt = state["dt"]
    return run.scene


def time_steps(scene, steps: int, reps: int, warmup: int = 200) -> list:
    """Run `warmup` steps, then `reps` times `steps` steps; the wall seconds of each repetition."""
    scene.run(warmup)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        scene.run(steps)
        times.append(time.perf_counter() - t0)
    return times


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", type=Path, help="a shear run directory with checkpoint/state.npz")
    ap.add_argument("--threads", type=int, default=1, help="OpenMP threads (>= 1)")
    ap.add_argument("--steps", type=int, default=300, help="steps per repetition (>= 1)")
    ap.add_argument("--reps", type=int, default=8, help="repetitions (>= 1)")
    ap.add_argument("--scalar-kernel", action="store_true", help="Scene.batch_kernel = False (same bits)")
    a = ap.parse_args(argv)
    for name, value in (("--threads", a.threads), ("--steps", a.steps), ("--reps", a.reps)):
        if value < 1:
            ap.error(f"{name} = {value} is invalid: must be >= 1")
    ye = sb.import_engine()
    with tempfile.TemporaryDirectory(prefix="checkpoint_speed_") as scratch:
        scene = load_run(ye, a.run_dir, a.threads, Path(scratch))
        scene.batch_kernel = not a.scalar_kernel
        rates = [a.steps / t for t in time_steps(scene, a.steps, a.reps)]
    n = len(np.asarray(scene.positions))
    print(
        json.dumps(
            {
                "run_dir": str(a.run_dir),
                "particles": n,
                "threads": a.threads,
                "steps": a.steps,
                "reps": a.reps,
                "batch_kernel": bool(scene.batch_kernel and ye.Scene.batch_kernel_available),
                "best_steps_per_s": max(rates),
                "median_steps_per_s": statistics.median(rates),
                "best_particle_steps_per_s": max(rates) * n,
                "positions_sha256": hashlib.sha256(np.ascontiguousarray(scene.positions).tobytes()).hexdigest()[:16],
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
