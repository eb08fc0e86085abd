#!/usr/bin/env python3
"""Speed under shared load: step rate of each thread configuration with 0, 1 and 2 competing
CPU-bound processes, started (and stopped) by this benchmark.

    /usr/bin/python3 bench/contention.py                 # writes bench/results/contention.{json,md}
    /usr/bin/python3 bench/contention.py --seconds 4 --size 2k --no-end-to-end   # a shorter table

Each point is one process (so that the OpenMP environment, OMP_WAIT_POLICY and GOMP_SPINCOUNT,
is its own): the settled quick-preset packing (bench/whole_run.py's cache) is sheared with the
scenario's engines (split_bottom.Run) for --seconds of wall time, and the step rate is measured
over that time. Configurations: 1 thread; 2 threads with libgomp's default wait policy, with
OMP_WAIT_POLICY=passive and with GOMP_SPINCOUNT=10000; and threads = 0, the default, where the
engine's thread governor picks the team size at run time (its learning time is inside the
measurement). A competitor is a Python busy loop that stops by itself after the point's time.

End to end (unless --no-end-to-end): ``scenarios/split_bottom.py --preset quick`` (shortened to
--t-end 0.5 s, from the cached packing) with its default threads and with --threads 1 and 2, with
one competitor: wall time of the shear phase from run_stats.json.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
sys.path.insert(0, str(ROOT / "bench"))
PY = "/usr/bin/python3"

CONFIGS = {  # name: (threads, extra environment)
    "1 thread": (1, {}),
    "2 threads, default wait policy": (2, {}),
    "2 threads, OMP_WAIT_POLICY=passive": (2, {"OMP_WAIT_POLICY": "passive"}),
    "2 threads, GOMP_SPINCOUNT=10000": (2, {"GOMP_SPINCOUNT": "10000"}),
    "threads = 0 (default: governor)": (0, {}),
}
OMP_VARS = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "OMP_NUM_THREADS", "OMP_PROC_BIND", "OMP_DYNAMIC")


def worker(size: str, threads: int, seconds: float) -> dict:
    import math

    import numpy as np
    import split_bottom as sb
    import whole_run
    import yade_ext as ye

    preset, tiles = whole_run.SIZES[size]
    cfg, state = whole_run.base_packing(ye, preset)
    state, wedge = whole_run.tile(state, math.radians(cfg["wedge"]), tiles)
    cfg = dict(cfg, wedge=360.0 if wedge == 0.0 else math.degrees(wedge), threads=threads)
    scratch = Path(tempfile.mkdtemp(prefix="contention_"))
    try:
        run = sb.Run(ye, cfg, 0.0, scratch, lambda m: None, quiet=True)
        run.setup(state)
        scene = run.scene
        scene.threads = 1
        scene.run(200)  # warm-up on one thread: neighbour list, caches (the governor starts afresh)
        scene.threads = threads
        chunk = max(10, int(2e5 / len(scene)))
        steps, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            scene.run(chunk)
            steps += chunk
        wall = time.perf_counter() - t0
        decisions = scene.pop_thread_log()
        return dict(
            particles=len(scene),
            mobile=int(np.sum(scene.kinds == sb.KIND_MOBILE)),
            steps=steps,
            wall_s=wall,
            steps_per_s=steps / wall,
            particle_steps_per_s=len(scene) * steps / wall,
            final_team=int(scene.thread_team),
            decisions=decisions[:20],
        )
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def start_competitors(n: int, seconds: float) -> list:
    code = f"import time\nt = time.time() + {seconds:.1f}\nwhile time.time() < t: pass\n"
    return [subprocess.Popen([PY, "-c", code]) for _ in range(n)]


def stop(procs: list) -> None:
    for p in procs:
        p.kill()
    for p in procs:
        p.wait()


def clean_env(extra: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in OMP_VARS}
    env.update(extra)
    return env


def point(size: str, threads: int, extra: dict, seconds: float, competitors: int) -> dict:
    # The competitors start first and run for the whole point (packing load included).
    procs = start_competitors(competitors, seconds + 60)
    try:
        res = subprocess.run(
            [PY, __file__, "--worker", "--size", size, "--threads", str(threads), "--seconds", str(seconds)],
            env=clean_env(extra),
            capture_output=True,
            text=True,
            timeout=seconds + 300,
        )
    finally:
        stop(procs)
    if res.returncode != 0:
        raise RuntimeError(f"worker failed: {res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def end_to_end(threads: int | None, competitors: int) -> dict:
    """scenarios/split_bottom.py --preset quick --t-end 0.5 from the cached packing."""
    out = Path(tempfile.mkdtemp(prefix="contention_e2e_")) / "run"
    out.mkdir()
    cached = ROOT / "bench" / "cache" / "quick" / "packing.npz"
    shutil.copy(cached, out / "packing.npz")
    args = [
        PY,
        str(ROOT / "scenarios" / "split_bottom.py"),
        "--preset",
        "quick",
        "--t-end",
        "0.5",
        "--t-avg-start",
        "0.3",
        "--out",
        str(out),
        "--quiet",
    ]
    if threads is not None:
        args += ["--threads", str(threads)]
    procs = start_competitors(competitors, 900)
    try:
        t0 = time.perf_counter()
        res = subprocess.run(args, env=clean_env({}), capture_output=True, text=True, timeout=900)
        wall = time.perf_counter() - t0
    finally:
        stop(procs)
    try:
        if res.returncode != 0:
            raise RuntimeError(f"split_bottom.py failed: {res.stderr[-2000:]}")
        stats = json.loads((out / "run_stats.json").read_text())
        log = [line for line in (out / "log.txt").read_text().splitlines() if "threads:" in line]
        return dict(
            threads_flag="default" if threads is None else threads,
            competitors=competitors,
            process_wall_s=wall,
            shear_wall_s=stats["wall_time_s"],
            steps=stats["steps"],
            steps_per_s=stats["steps"] / stats["wall_time_s"],
            thread_log=log[:10],
        )
    finally:
        shutil.rmtree(out.parent, ignore_errors=True)


def table(rows: list, e2e: list, meta: dict) -> str:
    lines = [
        f"# Speed under shared load ({meta['date']}, commit {meta['commit']})",
        "",
        f"Command: `{meta['command']}`. Machine: {meta['nproc']} cores, {meta['cpu']}.",
        f"Packing: {meta['size']} ({rows[0]['particles']} particles, quick preset), {meta['seconds']:g} s "
        "of shear per point; competitors are busy loops started by the benchmark.",
        "",
        "| configuration | idle: steps/s | 1 competitor: steps/s | 2 competitors: steps/s | "
        "vs 1 thread (1 competitor) | vs best 2-thread (idle) |",
        "|---|---|---|---|---|---|",
    ]
    by = {(r["config"], r["competitors"]): r for r in rows}
    one = {c: by[("1 thread", c)]["steps_per_s"] for c in (0, 1, 2)}
    best2 = max(by[(k, 0)]["steps_per_s"] for k in CONFIGS if k.startswith("2 threads"))
    for name in CONFIGS:
        cells = [by[(name, c)]["steps_per_s"] for c in (0, 1, 2)]
        lines.append(
            f"| {name} | {cells[0]:.0f} | {cells[1]:.0f} | {cells[2]:.0f} | "
            f"{cells[1] / one[1]:.2f} | {cells[0] / best2:.2f} |"
        )
    gov = [r for r in rows if r["config"].startswith("threads = 0")]
    lines += ["", "Governor: team size at the end and its decisions:", ""]
    for r in gov:
        lines.append(
            f"- {r['competitors']} competitor(s): ends on {r['final_team']} thread(s); "
            + ("; ".join(r["decisions"][:3]) or "no decision logged")
        )
    if e2e:
        lines += [
            "",
            "End to end, `scenarios/split_bottom.py --preset quick --t-end 0.5` with one competitor:",
            "",
            "| --threads | shear wall [s] | steps/s |",
            "|---|---|---|",
        ]
        for r in e2e:
            lines.append(f"| {r['threads_flag']} | {r['shear_wall_s']:.1f} | {r['steps_per_s']:.0f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--size", default="2k", choices=["2k", "10k"], help="packing (bench/whole_run.py sizes)")
    ap.add_argument("--threads", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--seconds", type=float, default=8.0, help="measured wall time per point [s], > 0")
    ap.add_argument("--no-end-to-end", action="store_true", help="skip the split_bottom.py runs")
    ap.add_argument(
        "--out", default=str(ROOT / "bench" / "results" / "contention"), help="output prefix (.json and .md are added)"
    )
    a = ap.parse_args(argv)
    if not (a.seconds > 0):
        ap.error(f"--seconds = {a.seconds} is invalid: must be > 0")
    if a.worker:
        print(json.dumps(worker(a.size, a.threads, a.seconds)))
        return 0
    rows = []
    for competitors in (0, 1, 2):
        for name, (threads, extra) in CONFIGS.items():
            r = point(a.size, threads, extra, a.seconds, competitors)
            r.update(config=name, competitors=competitors, threads=threads, environment=extra)
            rows.append(r)
            print(
                f"[contention] {competitors} competitor(s), {name}: {r['steps_per_s']:.0f} steps/s "
                f"(ends on {r['final_team']})",
                flush=True,
            )
    e2e = []
    if not a.no_end_to_end:
        for threads in (None, 1, 2):
            e2e.append(end_to_end(threads, 1))
            print(
                f"[contention] end to end, --threads {e2e[-1]['threads_flag']}: {e2e[-1]['shear_wall_s']:.1f} s",
                flush=True,
            )
    cpu = next((x.split(":", 1)[1].strip() for x in open("/proc/cpuinfo") if x.startswith("model name")), "?")
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT
    ).stdout.strip()
    dirty = (
        subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True, cwd=ROOT
        ).stdout.strip()
        != ""
    )
    meta = dict(
        date=datetime.datetime.now().isoformat(timespec="seconds"),
        nproc=os.cpu_count(),
        cpu=cpu,
        commit=commit + ("+uncommitted changes" if dirty else ""),
        size=a.size,
        seconds=a.seconds,
        command="/usr/bin/python3 bench/contention.py " + " ".join(argv if argv is not None else sys.argv[1:]),
    )
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(dict(meta=meta, points=rows, end_to_end=e2e), indent=2) + "\n")
    text = table(rows, e2e, meta)
    out.with_suffix(".md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
