#!/usr/bin/env python3
"""Speed of the paper preset's cell, and what it makes the paper's run cost on this machine.

The packing is the paper's 90° wedge with its 34 518 mobile particles (the reduced preset's settled
30° packing tiled ×3, `bench/whole_run.py --size paper`), sheared at the paper's drive. One process
per point, 1 and 2 threads alternated `--repeats` times (so that a change of the machine's load hits
both alike); the median of each is reported with its range. The run time of the paper preset follows
as particles × (t_end / dt) / rate for each dt given.

    /usr/bin/python3 bench/paper_speed.py --out bench/results/paper_speed [--repeats 3] [--seconds 20]
        [--dts 2e-6,4e-6]

writes OUT.json and OUT.md.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scenarios"))
import split_bottom as sb  # noqa: E402


def point(threads: int, seconds: float) -> dict:
    res = subprocess.run(
        [
            "/usr/bin/python3",
            str(ROOT / "bench" / "whole_run.py"),
            "--size",
            "paper",
            "--threads",
            str(threads),
            "--seconds",
            str(seconds),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output path without extension")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--dts", default="2e-6,4e-6")
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error(f"--repeats = {a.repeats} is invalid: must be >= 1")
    if not a.seconds > 0:
        ap.error(f"--seconds = {a.seconds} is invalid: must be > 0")
    try:
        dts = [float(x) for x in a.dts.split(",")]
        assert dts and all(x > 0 for x in dts)
    except (ValueError, AssertionError):
        ap.error(f"--dts = {a.dts!r} is invalid: must be a comma-separated list of numbers > 0")
    rows = []
    for rep in range(a.repeats):
        for threads in (1, 2):
            r = point(threads, a.seconds)
            r["repeat"] = rep
            rows.append(r)
            print(
                f"[paper_speed] repeat {rep}, {threads} thread(s): {r['particle_steps_per_s']:.3g} particle-steps/s",
                flush=True,
            )
    cfg = sb.resolve("paper", {})
    out = dict(
        command="/usr/bin/python3 bench/paper_speed.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        time=time.strftime("%Y-%m-%dT%H:%M:%S"),
        load_average_end=os.getloadavg()[0],
        cpu_count=os.cpu_count(),
        points=rows,
        summary={},
    )
    n = rows[0]["particles"]
    for threads in (1, 2):
        rates = [r["particle_steps_per_s"] for r in rows if r["threads"] == threads]
        med = statistics.median(rates)
        out["summary"][str(threads)] = dict(
            median=med,
            low=min(rates),
            high=max(rates),
            per_core=med / threads,
            ns_per_particle_step=1e9 / med * threads,
            paper_run_hours={f"{dt:g}": n * cfg["t_end"] / dt / med / 3600 for dt in dts},
        )
    Path(a.out + ".json").write_text(json.dumps(out, indent=1))
    L = [
        f"# Paper-preset speed ({out['time']}, {out['cpu_count']} cores, load average at the end "
        f"{out['load_average_end']:.2f})",
        "",
        f"Command: `{out['command']}`",
        "",
        f"Packing: the paper's 90° wedge, {rows[0]['mobile']} mobile of {n} particles "
        f"(`bench/whole_run.py --size paper`), {rows[0]['contacts_per_particle']:.2f} contacts per particle.",
        "",
        "| threads | particle-steps/s (median) | range | per core | ns per particle-step × threads | "
        + " | ".join(f"paper run (t_end = {cfg['t_end']:g} s) at dt = {dt * 1e6:g} µs [h]" for dt in dts)
        + " |",
        "|---|---|---|---|---|" + "---|" * len(dts),
    ]
    for t, s in out["summary"].items():
        L.append(
            f"| {t} | {s['median']:.3g} | {s['low']:.3g}–{s['high']:.3g} | {s['per_core']:.3g} | "
            f"{s['ns_per_particle_step']:.0f} | " + " | ".join(f"{h:.1f}" for h in s["paper_run_hours"].values()) + " |"
        )
    Path(a.out + ".md").write_text("\n".join(L) + "\n")
    print("\n".join(L))
    return 0


if __name__ == "__main__":
    sys.exit(main())
