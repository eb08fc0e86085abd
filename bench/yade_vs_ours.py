#!/usr/bin/env python3
"""Speed of our engine against real YADE on the same split-bottom work, interleaved in one run.

Purpose
    Runs scenarios/split_bottom.py (ours) and scenarios/yade/split_bottom_yade.py (YADE 2023.02a,
    LudingMat) with the same preset and flags, alternating ours, YADE, ours, YADE, ... (--repeats
    pairs), each from scratch (insertion + settling + shear), and compares the speed of the shear
    loop (run_stats.json: steps, wall_time_s, particles). Interleaving spreads the load of a shared
    machine over both engines.

Speed measures
    * mobile particle-steps/s = N_mobile x steps / wall time of the shear loop: the same N and the
      same steps in both engines, so the ratio is the inverse ratio of wall times for the same
      work. This is the headline ratio.
    * particle-steps/s as each host's run_stats.json defines it (all spheres incl. wall spheres;
      YADE has more of them: side walls and the rotating ring outside the sector).
    Each run's averaging snapshots are inside its timed loop (ours: an engine; YADE: NumPy host).

Default work (2000 mobile + ~1100 wall spheres, 0.1 s of settling, 10000 shear steps; 3 pairs in
about 5-8 min on 2 shared cores, most of it YADE)
    --preset smoke --wedge 360 --r-inner 0.01 --r-split 0.025 --r-outer 0.035 --n-particles 2000
    --t-end 0.05 --t-avg-start 0.025 --avg-interval 0.005 --settle-max-time 0.1 --threads 1
    The full ring (wedge 360) in both engines: YADE has no periodic wedge and simulates the full
    ring anyway, so this is the same scene in both (ours then runs without its periodic seam).

Outputs
    bench/results/yade_vs_ours.json and .md: date, machine, nproc, CPU model, git commit, the
    flags, every run and the medians and ratio.

Usage
    /usr/bin/python3 bench/yade_vs_ours.py                 # defaults above, 3 pairs
    /usr/bin/python3 bench/yade_vs_ours.py --repeats 3 --threads 2 --n-particles 4000
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OURS = ROOT / "scenarios" / "split_bottom.py"
YADE_SCRIPT = ROOT / "scenarios" / "yade" / "split_bottom_yade.py"
PY = "/usr/bin/python3"


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        return out.stdout.strip() + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def scenario_flags(ns) -> list[str]:
    flags = [
        "--preset",
        ns.preset,
        "--wedge",
        str(ns.wedge),
        "--r-inner",
        str(ns.r_inner),
        "--r-split",
        str(ns.r_split),
        "--r-outer",
        str(ns.r_outer),
        "--n-particles",
        str(ns.n_particles),
        "--t-end",
        str(ns.t_end),
        "--t-avg-start",
        str(ns.t_avg_start),
        "--avg-interval",
        str(ns.avg_interval),
        "--settle-max-time",
        str(ns.settle_max_time),
        "--threads",
        str(ns.threads),
        "--seed",
        str(ns.seed),
        "--quiet",
    ]
    return flags


def settle_wall(run_dir: Path) -> float:
    """Wall time of the settling from log.txt ('settled: ... wall X s'), NaN if absent."""
    try:
        for line in (run_dir / "log.txt").read_text().splitlines():
            if "settled:" in line and "wall" in line:
                return float(line.rsplit("wall", 1)[1].split()[0])
    except (OSError, ValueError, IndexError):
        pass
    return float("nan")


def one_run(host: str, ns, work: Path, k: int, timeout: float) -> dict:
    out = work / f"{host}_{k}"
    if host == "ours":
        cmd = [PY, str(OURS)] + scenario_flags(ns) + ["--out", str(out)]
    else:
        yade = shutil.which("yade")
        cmd = (
            [yade, "-j", str(max(1, ns.threads)), "-x", "-n", str(YADE_SCRIPT)]
            + scenario_flags(ns)
            + ["--out", str(out)]
        )
    t0 = time.time()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=str(ROOT))
    total = time.time() - t0
    rs = out / "run_stats.json"
    if proc.returncode != 0 or not rs.is_file():
        raise RuntimeError(
            f"{host} run {k} failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}\n" f"{proc.stderr[-2000:]}"
        )
    st = json.loads(rs.read_text())
    wall = float(st["wall_time_s"])
    return dict(
        host=host,
        repeat=k,
        n_particles=int(st["n_particles"]),
        n_wall_particles=int(st["n_wall_particles"]),
        steps=int(st["steps"]),
        wall_time_s=wall,
        particle_steps_per_s=float(st["particle_steps_per_s"]),
        mobile_particle_steps_per_s=int(st["n_particles"]) * int(st["steps"]) / max(wall, 1e-9),
        threads=st.get("threads"),
        settle_wall_s=settle_wall(out),
        process_wall_s=total,
    )


def markdown(res: dict) -> str:
    m = res["machine"]
    s = res["summary"]
    lines = [
        "# Our engine vs YADE: split-bottom speed",
        "",
        f"- date: {res['date']}",
        f"- machine: {m['hostname']} ({m['platform']}), nproc {m['nproc']}, " f"CPU {m['cpu_model']}",
        f"- git commit: {res['git_commit']}",
        f"- YADE: {res.get('yade_version', '?')}",
        f"- work: `{' '.join(res['flags'])}` (same flags for both), {res['repeats']} interleaved pairs",
        "",
        "| run | host | N mobile | wall spheres | steps | shear wall [s] | mobile particle-steps/s | "
        "particle-steps/s (host's definition) | settling wall [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(res["runs"]):
        lines.append(
            f"| {i + 1} | {r['host']} | {r['n_particles']} | {r['n_wall_particles']} | {r['steps']} | "
            f"{r['wall_time_s']:.2f} | {r['mobile_particle_steps_per_s']:.3g} | "
            f"{r['particle_steps_per_s']:.3g} | {r['settle_wall_s']:.1f} |"
        )
    lines += [
        "",
        "## Medians",
        "",
        "| host | mobile particle-steps/s | particle-steps/s (host's definition) |",
        "|---|---|---|",
        f"| ours | {s['ours_mobile_particle_steps_per_s']:.3g} | {s['ours_particle_steps_per_s']:.3g} |",
        f"| YADE | {s['yade_mobile_particle_steps_per_s']:.3g} | {s['yade_particle_steps_per_s']:.3g} |",
        "",
        f"**Speed ratio ours / YADE (mobile particle-steps/s, same work): {s['ratio_mobile']:.2f}**; "
        f"with each host's own particle count: {s['ratio_host_definition']:.2f}. Settling (not in the "
        f"ratio) median wall: ours {s['ours_settle_wall_s']:.1f} s, YADE {s['yade_settle_wall_s']:.1f} s.",
        "",
        "Mobile particle-steps/s = N_mobile x steps / wall time of the shear loop (averaging snapshots "
        "included); N and the steps are the same in both engines. The wall spheres differ a little "
        "(each engine cuts its own settled packing); YADE also has the smooth facets as bodies. The "
        "machine is shared: the load average is in the .json.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="yade_vs_ours.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="smoke")
    ap.add_argument(
        "--wedge",
        type=float,
        default=360.0,
        help="wedge [deg] (default 360; below 360 YADE simulates the full ring with "
        "N x 360/wedge particles: not the same work)",
    )
    ap.add_argument("--r-inner", type=float, default=0.01)
    ap.add_argument("--r-split", type=float, default=0.025)
    ap.add_argument("--r-outer", type=float, default=0.035)
    ap.add_argument("--n-particles", type=int, default=2000)
    ap.add_argument("--t-end", type=float, default=0.05)
    ap.add_argument("--t-avg-start", type=float, default=0.025)
    ap.add_argument("--avg-interval", type=float, default=0.005)
    ap.add_argument("--settle-max-time", type=float, default=0.1)
    ap.add_argument("--threads", type=int, default=1, help="threads of both engines (default 1)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3, help="interleaved pairs (default 3)")
    ap.add_argument("--timeout", type=float, default=600.0, help="limit per run [s]")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results"), help="folder for the results")
    ap.add_argument("--keep", default=None, help="keep the run directories here (default: temporary)")
    ns = ap.parse_args(argv)
    if ns.wedge < 360:
        print(
            f"yade_vs_ours.py: warning: --wedge {ns.wedge:g} < 360: YADE runs the full ring with "
            f"{360 / ns.wedge:.3g}x the particles; the mobile particle-steps/s still compare the "
            "speed per particle, but the scenes differ",
            file=sys.stderr,
        )
    if shutil.which("yade") is None:
        print("yade_vs_ours.py: error: 'yade' is not on PATH (apt-get install yade)", file=sys.stderr)
        return 2
    work = Path(ns.keep) if ns.keep else Path(tempfile.mkdtemp(prefix="yade_vs_ours_"))
    work.mkdir(parents=True, exist_ok=True)
    runs = []
    t_start = time.time()
    try:
        for k in range(ns.repeats):
            for host in ("ours", "yade"):
                r = one_run(host, ns, work, k, ns.timeout)
                runs.append(r)
                print(
                    f"[{time.time() - t_start:6.0f} s] {host} #{k + 1}: {r['steps']} steps in "
                    f"{r['wall_time_s']:.2f} s, {r['mobile_particle_steps_per_s']:.3g} mobile particle-steps/s "
                    f"({r['particle_steps_per_s']:.3g} host definition), settling {r['settle_wall_s']:.1f} s",
                    flush=True,
                )
    finally:
        if not ns.keep:
            shutil.rmtree(work, ignore_errors=True)

    def med(host, key):
        return statistics.median(r[key] for r in runs if r["host"] == host)

    summary = {
        f"{h}_{k}": med(h, k)
        for h in ("ours", "yade")
        for k in ("mobile_particle_steps_per_s", "particle_steps_per_s", "wall_time_s", "settle_wall_s")
    }
    summary["ratio_mobile"] = summary["ours_mobile_particle_steps_per_s"] / summary["yade_mobile_particle_steps_per_s"]
    summary["ratio_host_definition"] = summary["ours_particle_steps_per_s"] / summary["yade_particle_steps_per_s"]
    try:
        yv = subprocess.run(["yade", "--version"], capture_output=True, text=True, timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        yv = "unknown"
    res = dict(
        date=_dt.datetime.now().isoformat(timespec="seconds"),
        machine=dict(
            hostname=platform.node(),
            platform=platform.platform(),
            nproc=os.cpu_count(),
            cpu_model=cpu_model(),
            load_average=list(os.getloadavg()),
        ),
        git_commit=git_commit(),
        yade_version=yv.splitlines()[-1] if yv else "unknown",
        flags=scenario_flags(ns),
        repeats=ns.repeats,
        runs=runs,
        summary=summary,
        total_wall_s=time.time() - t_start,
    )
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "yade_vs_ours.json").write_text(json.dumps(res, indent=2) + "\n")
    (out / "yade_vs_ours.md").write_text(markdown(res))
    print(
        f"ratio ours/YADE (mobile particle-steps/s) = {summary['ratio_mobile']:.2f}; "
        f"wrote {out / 'yade_vs_ours.json'} and .md"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
