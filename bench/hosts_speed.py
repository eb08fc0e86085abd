#!/usr/bin/env python3
"""Speed of the three hosts of the split-bottom experiment on the same cell, interleaved in one run.

Purpose
    Our engine on 1 and 2 threads, LIGGGHTS on 1 and 2 MPI ranks and YADE (one thread), each on
    the full ring of bench/yade_vs_ours.py's default work (wedge 360: the same scene in every
    host), taken in turn, --repeats rounds: ours/1, ours/2, LIGGGHTS/1, LIGGGHTS/2, YADE, ours/1,
    ... Interleaving spreads a drifting machine load over all of them. Ours settles the packing
    (the same bits every time: same seed, deterministic); LIGGGHTS starts from that packing.npz
    (--packing: the same state); YADE settles its own with the same protocol.

Speed measures (from each run's run_stats.json: steps, wall time of the shear loop, particles)
    * particle-steps/s = all spheres (mobile and wall) x steps / shear wall time, as each host's
      run_stats.json defines it, and the same per core (divided by threads or ranks);
    * mobile particle-steps/s = N_mobile x steps / shear wall time (the same N in every host).
    The averaging is inside every timed loop (ours: an engine; LIGGGHTS and YADE: NumPy host).

Outputs
    bench/results/hosts_speed.json and .md: date, machine, load average before and after, git
    commit, the flags, every run, and the medians per host. Run it on an otherwise idle machine
    (pause long runs with kill -STOP, and -CONT after).

Usage
    /usr/bin/python3 bench/hosts_speed.py --repeats 2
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
sys.path.insert(0, str(ROOT / "bench"))
import yade_vs_ours as yvo  # noqa: E402  (the shared work, machine and commit helpers)

LIGGGHTS_SCRIPT = ROOT / "scenarios" / "liggghts" / "split_bottom_liggghts.py"
HOSTS = (("ours", 1), ("ours", 2), ("liggghts", 1), ("liggghts", 2), ("yade", 1))


def flags_for(ns, host: str, cores: int) -> list[str]:
    flags = yvo.scenario_flags(argparse.Namespace(**dict(vars(ns), threads=cores)))
    if host == "liggghts":  # no --threads there (--np instead)
        i = flags.index("--threads")
        flags = flags[:i] + flags[i + 2 :]
    return flags


def one_run(host: str, cores: int, ns, work: Path, k: int, packing: Path | None) -> dict:
    out = work / f"{host}{cores}_{k}"
    if host == "ours":
        cmd = [yvo.PY, str(yvo.OURS)] + flags_for(ns, host, cores) + ["--out", str(out)]
    elif host == "liggghts":
        cmd = [yvo.PY, str(LIGGGHTS_SCRIPT)] + flags_for(ns, host, cores) + ["--out", str(out)]
        cmd += ["--packing", str(packing)] + (["--np", str(cores)] if cores > 1 else [])
    else:
        cmd = [shutil.which("yade"), "-j", "1", "-x", "-n", str(yvo.YADE_SCRIPT)] + flags_for(ns, host, cores)
        cmd += ["--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=ns.timeout, cwd=str(ROOT))
    rs = out / "run_stats.json"
    if proc.returncode != 0 or not rs.is_file():
        raise RuntimeError(f"{host}/{cores} run {k} failed (exit {proc.returncode}):\n{proc.stderr[-2000:]}")
    st = json.loads(rs.read_text())
    wall = float(st["wall_time_s"])
    return dict(
        host=host,
        cores=cores,
        repeat=k,
        n_particles=int(st["n_particles"]),
        n_wall_particles=int(st["n_wall_particles"]),
        steps=int(st["steps"]),
        wall_time_s=wall,
        particle_steps_per_s=float(st["particle_steps_per_s"]),
        particle_steps_per_s_per_core=float(st["particle_steps_per_s"]) / cores,
        mobile_particle_steps_per_s=int(st["n_particles"]) * int(st["steps"]) / max(wall, 1e-9),
        run_dir=out,
    )


def markdown(res: dict) -> str:
    m = res["machine"]
    lines = [
        "# The three hosts on one cell: split-bottom shear speed",
        "",
        f"- date: {res['date']}; machine: {m['platform']}, nproc {m['nproc']}, CPU {m['cpu_model']}",
        f"- load average before {res['load_before'][0]:.2f}, after {res['load_after'][0]:.2f}",
        f"- git commit: {res['git_commit']}",
        f"- work: `{' '.join(res['flags'])}` (LIGGGHTS without --threads, from ours' packing.npz), "
        f"{res['repeats']} interleaved rounds",
        "",
        "| host | cores | N mobile | wall spheres | steps | shear wall [s] (median) | particle-steps/s | per core | "
        "mobile particle-steps/s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in res["summary"]:
        lines.append(
            f"| {s['host']} | {s['cores']} | {s['n_particles']} | {s['n_wall_particles']} | {s['steps']} | "
            f"{s['wall_time_s']:.2f} | {s['particle_steps_per_s']:.3g} | {s['particle_steps_per_s_per_core']:.3g} | "
            f"{s['mobile_particle_steps_per_s']:.3g} |"
        )
    lines += [
        "",
        "Medians over the rounds; every run is in the .json. Particle-steps count every sphere each host "
        "simulates (wall spheres included: each host cuts its own rough walls, YADE also has the smooth "
        "walls as bodies); mobile particle-steps count the N mobile particles, the same in every host.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="hosts_speed.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=2, help="interleaved rounds (default 2)")
    ap.add_argument("--timeout", type=float, default=900.0, help="limit per run [s]")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results"), help="folder for the results")
    for name, default in (("preset", "smoke"), ("wedge", 360.0), ("r_inner", 0.01), ("r_split", 0.025),
                          ("r_outer", 0.035), ("n_particles", 2000), ("t_end", 0.05), ("t_avg_start", 0.025),
                          ("avg_interval", 0.005), ("settle_max_time", 0.1), ("seed", 1)):  # fmt: skip
        ap.add_argument("--" + name.replace("_", "-"), type=type(default), default=default)
    ns = ap.parse_args(argv)
    if not 1 <= ns.repeats <= 20:
        print(f"hosts_speed.py: error: --repeats = {ns.repeats} is invalid: must be in [1, 20]", file=sys.stderr)
        return 2
    for tool, package in (("yade", "yade"), ("liggghts", "liggghts"), ("mpirun", "openmpi-bin")):
        if shutil.which(tool) is None:
            print(f"hosts_speed.py: error: '{tool}' is not on PATH (apt-get install {package})", file=sys.stderr)
            return 2
    work = Path(tempfile.mkdtemp(prefix="hosts_speed_"))
    runs, packing = [], None
    load_before, t0 = list(os.getloadavg()), time.time()
    try:
        for k in range(ns.repeats):
            for host, cores in HOSTS:
                r = one_run(host, cores, ns, work, k, packing)
                if host == "ours" and packing is None:
                    packing = r["run_dir"] / "packing.npz"
                runs.append(r)
                print(
                    f"[{time.time() - t0:6.0f} s] {host}/{cores} #{k + 1}: {r['steps']} steps in "
                    f"{r['wall_time_s']:.2f} s, {r['particle_steps_per_s']:.3g} particle-steps/s",
                    flush=True,
                )
    finally:
        for r in runs:
            r["run_dir"] = Path(r["run_dir"]).name
        shutil.rmtree(work, ignore_errors=True)
    summary = []
    for host, cores in HOSTS:
        rs = [r for r in runs if (r["host"], r["cores"]) == (host, cores)]
        med = {
            k: statistics.median(r[k] for r in rs)
            for k in ("wall_time_s", "particle_steps_per_s", "particle_steps_per_s_per_core",
                      "mobile_particle_steps_per_s")  # fmt: skip
        }
        sizes = {k: rs[0][k] for k in ("n_particles", "n_wall_particles", "steps")}
        summary.append(dict(host=host, cores=cores, **sizes, **med))
    res = dict(
        date=_dt.datetime.now().isoformat(timespec="seconds"),
        machine=dict(platform=platform.platform(), nproc=os.cpu_count(), cpu_model=yvo.cpu_model()),
        load_before=load_before,
        load_after=list(os.getloadavg()),
        git_commit=yvo.git_commit(),
        command="/usr/bin/python3 bench/hosts_speed.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        flags=flags_for(ns, "ours", 1),
        repeats=ns.repeats,
        runs=runs,
        summary=summary,
        total_wall_s=time.time() - t0,
    )
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "hosts_speed.json").write_text(json.dumps(res, indent=2) + "\n")
    (out / "hosts_speed.md").write_text(markdown(res))
    print(f"wrote {out / 'hosts_speed.json'} and .md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
