#!/usr/bin/env python3
"""Whole-run throughput of the engine on settled split-bottom packings.

One process per measurement (so that the peak memory VmHWM belongs to that packing alone):

    /usr/bin/python3 bench/whole_run.py --size 10k --threads 2 --seconds 20

prints one JSON object: particles, threads, steps, particle-steps per second (and per core), time
split by engine, the cost of one averaging snapshot and its share at the default snapshot interval
(0.1 s of simulated time), and peak memory per particle. `bench/run.sh` calls it for every size and
thread count and writes bench/results/whole_run.{json,md}.

Packings: the quick preset's settled packing (15° wedge of the small ring, ≈ 1.9k particles) tiled in
φ — ×1 (≈ 2k), ×6 (90°, ≈ 11k), ×24 (full ring, ≈ 45k) — and the reduced preset's packing (30° of
the paper's ring, ≈ 13k particles) as it is (13k), tiled ×3 (`paper`: the paper preset's 90° wedge and
its 34 518 mobile particles) and tiled ×12 (full ring, ≈ 160k). Tiling a periodic wedge packing by
rotation gives a settled packing of the larger wedge; contact histories are carried over. Packings
are made once and cached in bench/cache/ (not committed).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import numpy as np  # noqa: E402

import split_bottom as sb  # noqa: E402

CACHE = ROOT / "bench" / "cache"
SIZES = {  # name: (preset, tiles)
    "2k": ("quick", 1),
    "10k": ("quick", 6),
    "13k": ("reduced", 1),  # the reduced preset's own wedge (its kc sweep)
    "paper": ("reduced", 3),  # 90° of the paper's ring: the paper preset's 34 518 mobile particles
    "40k": ("quick", 24),
    "150k": ("reduced", 12),
}


def base_packing(ye, preset: str) -> tuple[dict, dict]:
    cfg = sb.resolve(preset, {})
    out = CACHE / preset
    out.mkdir(parents=True, exist_ok=True)
    made = ROOT / "results" / f"{preset}_kc0" / "packing.npz"  # reuse ./run.sh's packing if it matches
    if not (out / "packing.npz").exists() and made.exists():
        (out / "packing.npz").write_bytes(made.read_bytes())
    log = sb.make_logger(out / "log.txt", quiet=False)
    return cfg, sb.packing_for(ye, cfg, out, log)


def tile(state: dict, wedge: float, k: int) -> tuple[dict, float]:
    """k rotated copies of a periodic-wedge state (opening `wedge` [rad]) → a wedge of k·wedge."""
    if k == 1:
        return dict(state), wedge
    n = len(state["radius"])
    full = abs(k * wedge - 2 * math.pi) < 1e-9
    out = dict(state)
    rot = [sb_rotation(m * wedge) for m in range(k)]
    for key in ("position", "velocity", "angular_velocity", "kin_origin"):
        out[key] = np.concatenate([state[key] @ rot[m].T for m in range(k)])
    for key in ("radius", "material", "kind", "kin_omega"):
        out[key] = np.concatenate([state[key]] * k)
    out["wrap"] = np.zeros(n * k, dtype=state["wrap"].dtype)
    hi, hj, img = state["history_id_i"], state["history_id_j"], state["history_image"]
    cols = {key: [] for key in state if key.startswith("history_")}
    for m in range(k):
        target = m + img
        new_img = np.where(hj >= 0, np.floor_divide(target, k), 0)
        j_copy = np.mod(target, k)
        new_i = hi + m * n
        new_j = np.where(hj >= 0, hj + j_copy * n, hj)
        if full:
            new_img = np.zeros_like(new_img)
        # Keep id_i < id_j (the engine's pair orientation); swap where the copy order flips it.
        swap = (new_j >= 0) & (new_j < new_i)
        a, b = np.where(swap, new_j, new_i), np.where(swap, new_i, new_j)
        cols["history_id_i"].append(a)
        cols["history_id_j"].append(b)
        cols["history_image"].append(np.where(swap, -new_img, new_img).astype(img.dtype))
        cols["history_max_overlap"].append(state["history_max_overlap"])
        for key in ("history_tangential_spring", "history_rolling_spring"):
            v = state[key] @ rot[m].T
            cols[key].append(np.where(swap[:, None], -v, v))
        cols["history_torsion_spring"].append(
            np.where(swap, -state["history_torsion_spring"], state["history_torsion_spring"])
        )
    for key, parts in cols.items():
        out[key] = np.concatenate(parts)
    # The scene's periodic opening comes from the state (set_state): without this the copies would
    # be each other's periodic images and overlap completely (blow-up at step 0).
    out["wedge"] = 0.0 if full else k * wedge
    return out, out["wedge"]


def sb_rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def peak_rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    return 0


def rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    return 0


def measure(size: str, threads: int, seconds: float, fixed_steps: int = 0, scalar_kernel: bool = False) -> dict:
    import yade_ext as ye

    preset, tiles = SIZES[size]
    cfg, state = base_packing(ye, preset)
    state, wedge = tile(state, math.radians(cfg["wedge"]), tiles)
    cfg = dict(cfg, wedge=360.0 if wedge == 0.0 else math.degrees(wedge), threads=threads)
    rss0 = rss_bytes()
    run = sb.Run(ye, cfg, 0.0, CACHE / "scratch", lambda m: None, quiet=True)
    (CACHE / "scratch").mkdir(parents=True, exist_ok=True)
    run.setup(state)
    scene = run.scene
    scene.batch_kernel = not scalar_kernel
    n = len(scene)
    scene.run(200)  # warm-up: first neighbour list, caches
    before = scene.engine_seconds()
    steps, t0 = 0, time.perf_counter()
    chunk = max(10, int(2e6 / n))
    if fixed_steps > 0:  # the same work for every build: for interleaved A/B comparisons
        scene.run(fixed_steps)
        steps = fixed_steps
    else:
        while time.perf_counter() - t0 < seconds:
            scene.run(chunk)
            steps += chunk
    wall = time.perf_counter() - t0
    after = scene.engine_seconds()
    split = {k: after[k] - before.get(k, 0.0) for k in after}
    total = sum(split.values())
    # One averaging snapshot, timed directly; its share at the default interval (0.1 s).
    av = run.averager
    t1 = time.perf_counter()
    reps = 3
    for _ in range(reps):
        av.accumulate_scene(scene)
    snap = (time.perf_counter() - t1) / reps
    steps_per_snapshot = max(1, round(0.1 / scene.dt))
    step_time = wall / steps
    rate = n * steps / wall
    return dict(
        size=size,
        preset=preset,
        tiles=tiles,
        particles=n,
        mobile=int(np.sum(scene.kinds == sb.KIND_MOBILE)),
        threads=threads,
        batch_kernel=scene.batch_kernel and ye.Scene.batch_kernel_available,
        steps=steps,
        wall_s=wall,
        particle_steps_per_s=rate,
        particle_steps_per_s_per_core=rate / threads,
        ns_per_particle_step=1e9 / rate * threads,
        contacts_per_particle=scene.contact_count() / n,
        pairs_per_particle=scene.n_pairs / n,
        engine_fraction={k.split("(")[0]: (v / total if total > 0 else 0.0) for k, v in split.items()},
        averager_snapshot_s=snap,
        averager_share_at_default_interval=snap / (snap + steps_per_snapshot * step_time),
        peak_rss_bytes=peak_rss_bytes(),
        scene_rss_bytes=rss_bytes() - rss0,
        bytes_per_particle=(rss_bytes() - rss0) / n,
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", choices=list(SIZES), required=True)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=15.0, help="measured wall time per point [s]")
    ap.add_argument(
        "--steps",
        type=int,
        default=0,
        help="measure exactly this many steps instead of --seconds (A/B of two builds), >= 0",
    )
    ap.add_argument(
        "--scalar-kernel",
        action="store_true",
        help="contacts through the scalar kernel only (Scene.batch_kernel = False; same bits)",
    )
    a = ap.parse_args(argv)
    if a.threads < 1:
        ap.error("--threads must be >= 1")
    if a.steps < 0:
        ap.error(f"--steps = {a.steps} is invalid: must be >= 0 (0 = measure for --seconds)")
    if not a.seconds > 0:
        ap.error(f"--seconds = {a.seconds} is invalid: must be > 0")
    print(json.dumps(measure(a.size, a.threads, a.seconds, a.steps, a.scalar_kernel)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
