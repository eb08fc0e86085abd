#!/usr/bin/env python3
"""Soak benchmark: a million steps of a small split-bottom cell; energy bounded, memory flat.

Purpose
    A long run (hours) must neither drift nor leak memory. This runs the real scenario
    machinery in-process (scenarios/split_bottom.py: insertion, settling, rough walls, the shear
    run's engines with the ToroidalAverager, periodic checkpoints with fields.npz/fields.vts) on
    the smoke geometry with few particles and kc > 0, for --steps steps (default 10^6), and every
    --sample-every steps (default 10^4) records
      * the total energy E = E_kin + E_el (kinetic of the mobile particles + elastic energy stored
        in the contacts), its parts, the number of contacts and the largest overlap / radius;
      * the resident memory VmRSS of this process (/proc/self/status);
      * the speed (steps/s) of that chunk.
    Every --checkpoint-every steps (default 10^5) a checkpoint is written exactly as a long run
    does (atomic npz + fields), so leaks in get_state, the averager or the writers would show.

Verdicts (in the outputs)
    energy bounded: every sample finite, no blow-up, and max E <= 100 x the median of E.
    memory flat: VmRSS of the last sample minus VmRSS of the sample that wrote the first
    checkpoint (the warm-up: neighbour list, averager buckets, first npz/VTK writes load their
    code and buffers) <= 4 MiB. The least-squares slope of VmRSS after the warm-up is reported
    too (MiB per 10^6 steps).

Outputs
    bench/results/soak.json (every sample) and bench/results/soak.md (summary): date, machine,
    nproc, CPU model, git commit, the configuration and the figures.

Run time
    About 1-3 min for the defaults on one core of this machine (2 shared cores).

Usage
    nice /usr/bin/python3 bench/soak.py
    nice /usr/bin/python3 bench/soak.py --n-particles 200 --steps 200000 --out results/soak
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))

import numpy as np  # noqa: E402

import split_bottom as sb  # noqa: E402

MIB = 1024 * 1024
RSS_FLAT_LIMIT_MIB = 4.0
ENERGY_BOUND_FACTOR = 100.0


def rss_kib() -> tuple[int, int]:
    """(VmRSS, VmHWM) of this process in KiB."""
    rss = hwm = -1
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            rss = int(line.split()[1])
        elif line.startswith("VmHWM:"):
            hwm = int(line.split()[1])
    return rss, hwm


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
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, timeout=30
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=30,
        ).stdout.strip()
        return sha + (" (working tree modified)" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def nproc() -> str:
    try:
        return subprocess.run(["nproc"], capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return str(os.cpu_count())


def worst_contact(scene, cfg) -> tuple[float, dict | None]:
    """Largest overlap / smaller radius over the contacts (the blow-up guard's measure) and where
    it is: ids, kinds (0 mobile, 1 static wall particle, 2 rotating wall particle, 'wall'), and the
    mobile particle's r, z."""
    c = scene.contacts()
    if not len(c["overlap"]):
        return 0.0, None
    radii, kinds, pos = scene.radii, scene.kinds, scene.positions
    i, j = c["id_i"], c["id_j"]
    r_j = np.where(j >= 0, radii[np.maximum(j, 0)], np.inf)
    ratio = c["overlap"] / np.minimum(radii[i], r_j)
    q = int(np.argmax(ratio))
    a, b = int(i[q]), int(j[q])
    return float(ratio[q]), dict(
        id_i=a,
        id_j=b,
        kind_i=int(kinds[a]),
        kind_j=int(kinds[b]) if b >= 0 else "wall",
        r_i=float(np.hypot(pos[a, 0], pos[a, 1])),
        z_i=float(pos[a, 2]),
        radius_i=float(radii[a]),
        r_split=cfg["r_split"],
    )


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="soak.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-particles", type=int, default=100, help="mobile particles (default 100)")
    ap.add_argument("--kc-ratio", type=float, default=0.5, help="adhesion kc/kp (default 0.5)")
    ap.add_argument("--steps", type=int, default=1_000_000, help="shear steps (default 10^6)")
    ap.add_argument("--sample-every", type=int, default=10_000, help="steps per sample (default 10^4)")
    ap.add_argument("--checkpoint-every", type=int, default=100_000, help="steps between checkpoints (default 10^5)")
    ap.add_argument("--threads", type=int, default=1, help="OpenMP threads (default 1)")
    ap.add_argument(
        "--out",
        default=str(ROOT / "bench" / "results"),
        help="folder for soak.json and soak.md (default bench/results)",
    )
    a = ap.parse_args(argv)
    for name in ("n_particles", "steps", "sample_every", "checkpoint_every"):
        if getattr(a, name) < 1:
            ap.error(f"--{name.replace('_', '-')} = {getattr(a, name)} is invalid: must be >= 1")
    if a.steps % a.sample_every or a.checkpoint_every % a.sample_every:
        ap.error("--steps and --checkpoint-every must be multiples of --sample-every")
    if not (math.isfinite(a.kc_ratio) and a.kc_ratio >= 0):
        ap.error(f"--kc-ratio = {a.kc_ratio} is invalid: must be >= 0")
    return a


def main(argv=None) -> int:
    args = parse_args(argv)
    import yade_ext as ye

    dt = sb.PRESETS["smoke"]["dt"]
    t_end = args.steps * dt
    cfg = sb.resolve(
        "smoke",
        dict(
            n_particles=args.n_particles,
            kc_ratio=args.kc_ratio,
            t_end=t_end,
            t_avg_start=0.0,
            avg_interval=args.sample_every * dt,
            checkpoint_interval=args.checkpoint_every * dt,
            settle_max_time=0.3,
            threads=args.threads,
        ),
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = _dt.datetime.now(_dt.timezone.utc)
    load_start = os.getloadavg()
    work = Path(tempfile.mkdtemp(prefix="soak_"))
    lines = []

    def log(msg):
        lines.append(msg)
        print(f"[soak] {msg}", flush=True)

    t_prep = time.time()
    packing = sb.prepare_packing(ye, cfg, work, log)
    t_prep = time.time() - t_prep
    run = sb.Run(ye, cfg, args.kc_ratio, work, log, quiet=True)
    run.setup(dict(packing))
    scene = run.scene
    run.phi_start, run.t_phi_start, run.wall_time = np.zeros(len(scene)), 0.0, 0.0
    n_all, n_mob = len(scene), int(np.sum(scene.kinds == sb.KIND_MOBILE))
    log(
        f"{n_mob} mobile + {n_all - n_mob} wall particles, dt = {scene.dt:g} s, kc/kp = {args.kc_ratio}, "
        f"{args.steps} steps, threads {args.threads}"
    )

    samples = []
    blow_up = None
    t_loop = time.time()
    rss0, _ = rss_kib()
    try:
        while scene.step < args.steps:
            t0 = time.perf_counter()
            scene.run(args.sample_every)
            wall = time.perf_counter() - t0
            run.wall_time += wall
            if scene.step % args.checkpoint_every == 0:
                run.save_checkpoint()
            ekin, eel = scene.kinetic_energy(), scene.elastic_energy()
            ov, worst = worst_contact(scene, cfg)
            rss, hwm = rss_kib()
            samples.append(
                dict(
                    checkpoint=bool(scene.step % args.checkpoint_every == 0),
                    step=int(scene.step),
                    time=float(scene.time),
                    e_kin=ekin,
                    e_el=eel,
                    e_total=ekin + eel,
                    contacts=int(scene.contact_count()),
                    max_overlap_over_radius=ov,
                    worst_contact=worst,
                    rss_kib=rss,
                    hwm_kib=hwm,
                    steps_per_s=args.sample_every / wall,
                )
            )
            if len(samples) % 10 == 0 or scene.step >= args.steps:
                s = samples[-1]
                log(
                    f"step {s['step']}: E = {s['e_total']:.4g} J (kin {s['e_kin']:.3g}, el {s['e_el']:.3g}), "
                    f"{s['contacts']} contacts, max overlap {ov:.3g} a, RSS {rss / 1024:.1f} MiB, "
                    f"{s['steps_per_s']:.0f} steps/s"
                )
    except ye.BlowUpError as e:
        blow_up = str(e)
        log(f"BLOW-UP: {e}")
    loop_wall = time.time() - t_loop
    leftovers = sorted(p.name for p in work.rglob("*") if p.name.endswith(".tmp"))
    for p in sorted(work.rglob("*"), reverse=True):
        p.unlink() if p.is_file() else p.rmdir()
    work.rmdir()

    e = np.array([s["e_total"] for s in samples]) if samples else np.array([math.nan])
    rss = np.array([s["rss_kib"] for s in samples]) if samples else np.array([rss0])
    sps = np.array([s["steps_per_s"] for s in samples]) if samples else np.array([0.0])
    finite = bool(np.all(np.isfinite(e)))
    med = float(np.median(e))
    energy_bounded = blow_up is None and finite and float(np.max(e)) <= ENERGY_BOUND_FACTOR * med
    warm = next((k for k, x in enumerate(samples) if x["checkpoint"]), 0)
    growth_mib = float(rss[-1] - rss[warm]) / 1024
    tail = np.arange(warm, len(rss))
    slope = (
        float(np.polyfit([samples[k]["step"] for k in tail], rss[tail] / 1024, 1)[0]) * 1e6
        if len(tail) >= 3
        else math.nan
    )
    memory_flat = growth_mib <= RSS_FLAT_LIMIT_MIB
    steps_done = int(scene.step)
    result = dict(
        date=started.isoformat(timespec="seconds"),
        machine=dict(
            host=platform.node(),
            nproc=nproc(),
            cpu_model=cpu_model(),
            python=platform.python_version(),
            loadavg_start=load_start,
            loadavg_end=os.getloadavg(),
        ),
        git_commit=git_commit(),
        command="nice /usr/bin/python3 bench/soak.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        config=dict(
            preset="smoke",
            n_mobile=n_mob,
            n_wall=n_all - n_mob,
            n_total=n_all,
            dt=scene.dt,
            kc_ratio=args.kc_ratio,
            steps=args.steps,
            sample_every=args.sample_every,
            checkpoint_every=args.checkpoint_every,
            threads=args.threads,
            simulated_time_s=steps_done * scene.dt,
            f_rotation=cfg["f_rotation"],
        ),
        results=dict(
            steps_done=steps_done,
            blow_up=blow_up,
            preparation_wall_s=t_prep,
            loop_wall_s=loop_wall,
            steps_per_s=steps_done / max(run.wall_time, 1e-9),
            particle_steps_per_s=n_all * steps_done / max(run.wall_time, 1e-9),
            steps_per_s_chunk_min=float(sps.min()),
            steps_per_s_chunk_max=float(sps.max()),
            energy_total_min_J=float(np.min(e)),
            energy_total_max_J=float(np.max(e)),
            energy_total_median_J=med,
            energy_total_first_J=float(e[0]),
            energy_total_last_J=float(e[-1]),
            energy_kinetic_max_J=max((s["e_kin"] for s in samples), default=math.nan),
            energy_elastic_max_J=max((s["e_el"] for s in samples), default=math.nan),
            max_overlap_over_radius=max((s["max_overlap_over_radius"] for s in samples), default=math.nan),
            max_overlap_sample=max(samples, key=lambda s: s["max_overlap_over_radius"]) if samples else None,
            blow_up_guard_fraction=scene.max_overlap_fraction,
            samples_above_half_the_guard=[
                dict(step=x["step"], ratio=x["max_overlap_over_radius"], contact=x["worst_contact"])
                for x in samples
                if x["max_overlap_over_radius"] > 0.5 * scene.max_overlap_fraction
            ],
            energy_bounded=energy_bounded,
            rss_first_MiB=float(rss[0]) / 1024,
            rss_last_MiB=float(rss[-1]) / 1024,
            rss_max_MiB=float(rss.max()) / 1024,
            rss_min_MiB=float(rss.min()) / 1024,
            rss_warm_step=samples[warm]["step"] if samples else 0,
            rss_warm_MiB=float(rss[warm]) / 1024,
            rss_growth_MiB=growth_mib,
            rss_slope_MiB_per_1e6_steps=slope,
            memory_flat=memory_flat,
            temp_files_left=leftovers,
        ),
        criteria=dict(
            energy=f"all samples finite, no blow-up, max E <= {ENERGY_BOUND_FACTOR:g} x median E",
            memory=f"VmRSS(last sample) - VmRSS(first checkpoint) <= {RSS_FLAT_LIMIT_MIB:g} MiB",
        ),
        samples=samples,
        log=lines,
    )
    (out / "soak.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / "soak.md").write_text(markdown(result))
    print(f"wrote {out / 'soak.json'} and {out / 'soak.md'}")
    return 0 if (energy_bounded and memory_flat) else 1


def where(sample) -> str:
    w = sample and sample.get("worst_contact")
    if not w:
        return ""
    partner = {
        0: "a mobile particle",
        1: "a static wall particle",
        2: "a rotating wall particle",
        "wall": "a smooth wall",
    }[w["kind_j"]]
    return (
        f" at step {sample['step']}: particle {w['id_i']} (kind {w['kind_i']}, a = {w['radius_i'] * 1e3:.2f} mm, "
        f"r = {w['r_i'] * 1e3:.2f} mm, z = {w['z_i'] * 1e3:.2f} mm; R_s = {w['r_split'] * 1e3:g} mm) "
        f"against {partner} ({w['id_j']})"
    )


def markdown(r: dict) -> str:
    m, c, s = r["machine"], r["config"], r["results"]
    yes = lambda b: "yes" if b else "**NO**"  # noqa: E731
    out = [
        "# Soak benchmark (bench/soak.py)",
        "",
        f"- date: {r['date']}",
        f"- machine: {m['host']}, nproc {m['nproc']}, {m['cpu_model']}, "
        f"Python {m['python']}; load average at start {m['loadavg_start'][0]:.2f}, at end "
        f"{m['loadavg_end'][0]:.2f} (shared machine)",
        f"- git commit: {r['git_commit']}",
        f"- command: `{r['command']}`",
        "",
        f"Smoke geometry (20° wedge, R_i/R_s/R_o = 20/45/60 mm, f_o = {c['f_rotation']} /s), "
        f"{c['n_mobile']} mobile + {c['n_wall']} wall particles, kc/kp = {c['kc_ratio']}, dt = {c['dt']:g} s, "
        f"{c['steps']} steps ({c['simulated_time_s']:g} s simulated) on {c['threads']} thread(s); "
        f"sample every {c['sample_every']} steps, checkpoint (atomic npz + fields) every "
        f"{c['checkpoint_every']} steps. Settling beforehand: {s['preparation_wall_s']:.1f} s.",
        "",
        "| figure | value |",
        "|---|---|",
        f"| steps done | {s['steps_done']}{' (BLOW-UP: ' + s['blow_up'] + ')' if s['blow_up'] else ''} |",
        f"| total energy E_kin + E_el: min / median / max [J] | {s['energy_total_min_J']:.4g} / "
        f"{s['energy_total_median_J']:.4g} / {s['energy_total_max_J']:.4g} |",
        f"| first / last sample [J] | {s['energy_total_first_J']:.4g} / {s['energy_total_last_J']:.4g} |",
        f"| max E_kin / max E_el [J] | {s['energy_kinetic_max_J']:.4g} / {s['energy_elastic_max_J']:.4g} |",
        f"| largest overlap / smaller radius (blow-up guard at {s['blow_up_guard_fraction']:g}) | "
        f"{s['max_overlap_over_radius']:.4g}{where(s['max_overlap_sample'])} |",
        f"| energy bounded ({r['criteria']['energy']}) | {yes(s['energy_bounded'])} |",
        f"| RSS first / last / max [MiB] | {s['rss_first_MiB']:.2f} / {s['rss_last_MiB']:.2f} / "
        f"{s['rss_max_MiB']:.2f} |",
        f"| RSS after the warm-up (first checkpoint, step {s['rss_warm_step']}) [MiB] | {s['rss_warm_MiB']:.2f} |",
        f"| RSS growth after the warm-up [MiB]; slope [MiB per 10^6 steps] | {s['rss_growth_MiB']:+.3f}; "
        f"{s['rss_slope_MiB_per_1e6_steps']:+.3f} |",
        f"| memory flat ({r['criteria']['memory']}) | {yes(s['memory_flat'])} |",
        f"| steps/s (whole loop; chunk min-max) | {s['steps_per_s']:.0f} ({s['steps_per_s_chunk_min']:.0f}-"
        f"{s['steps_per_s_chunk_max']:.0f}) |",
        f"| particle-steps/s | {s['particle_steps_per_s']:.3g} |",
        f"| temporary files left by the checkpoints | {len(s['temp_files_left'])} |",
        f"| samples whose largest overlap exceeds half the guard | {len(s['samples_above_half_the_guard'])}"
        + (
            ": "
            + "; ".join(
                f"step {x['step']}: {x['ratio']:.3f}, particle {x['contact']['id_i']} at r = "
                f"{x['contact']['r_i'] * 1e3:.2f} mm, z = {x['contact']['z_i'] * 1e3:.2f} mm vs "
                f"{x['contact']['id_j']} (kind {x['contact']['kind_j']})"
                for x in s["samples_above_half_the_guard"]
            )
            if s["samples_above_half_the_guard"]
            else ""
        )
        + " |",
        "",
        "Every 10th sample:",
        "",
        "| step | E_total [J] | E_kin [J] | E_el [J] | contacts | max δ/a | RSS [MiB] | steps/s |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for k, x in enumerate(r["samples"]):
        if k % 10 == 9 or k == 0:
            out.append(
                f"| {x['step']} | {x['e_total']:.4g} | {x['e_kin']:.3g} | {x['e_el']:.3g} | {x['contacts']} | "
                f"{x['max_overlap_over_radius']:.3g} | {x['rss_kib'] / 1024:.2f} | {x['steps_per_s']:.0f} |"
            )
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.exit(main())
