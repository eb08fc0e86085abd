#!/usr/bin/env python3
"""LAMMPS on the same packing: what "LAMMPS's granular level" is on this machine.

    /usr/bin/python3 bench/lammps_reference.py runs/reduced_sweep/kc_0.2 --steps 2000 --reps 3

reads RUN_DIR/checkpoint/state.npz (a sheared split-bottom state: positions, velocities, spins,
radii, the free/fixed/rotating kinds) and RUN_DIR/config.json, writes a LAMMPS data file and
input into a temporary folder and runs Debian's serial `lmp` (`apt-get install lammps`; not a
dependency of the project) `--reps` times for `--steps` steps: `pair_style gran/hooke/history`
(the linear spring-dashpot law with tangential history, LAMMPS's granular benchmark law) with
kn = our loading stiffness k1 (the packing's overlaps were made with it), the same time step,
Verlet skin, gravity, μ and mass density; static wall particles not integrated, rotating ones
driven by `fix move rotate` at the run's Ω about the z axis. The periodic wedge has no LAMMPS
counterpart: the box is closed (boundary f f f) and the contacts across the seam are missing
(3.8 % of the contacts of the kc/kp = 0.2 state at t = 30 s).

Then, unless --no-ours, our engine runs the same state (as bench/checkpoint_speed.py: the Luding
law, averagers on) on --threads threads (default 1; LAMMPS on --procs MPI ranks, default 1).
Prints one JSON object: LAMMPS's particle-steps/s from its "Loop time" (best of the repetitions),
its neighbours per atom and pair/neighbour shares of the time, and ours. Both count every
particle, wall particles included (the particle-steps of our benchmarks). Run it on an otherwise
idle machine (pause a running sweep with kill -STOP).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FREE, FIXED, KINEMATIC = 0, 1, 2  # BodyKind (yade_ext/core/snapshot.hpp)
LAMMPS_TYPE = {FREE: 1, FIXED: 2, KINEMATIC: 3}


def write_data(path: Path, position, velocity, angular_velocity, radius, kind, density, margin: float) -> dict:
    """LAMMPS `atom_style sphere` data file (ids 1..N, types 1 free, 2 fixed, 3 rotating).

    Returns the box and the counts per type. ``margin`` [m] pads the bounding box of the spheres.
    """
    position = np.asarray(position, float)
    radius = np.asarray(radius, float)
    kind = np.asarray(kind)
    n = len(radius)
    if (
        position.shape != (n, 3)
        or np.asarray(velocity).shape != (n, 3)
        or np.asarray(angular_velocity).shape != (n, 3)
        or kind.shape != (n,)
    ):
        raise ValueError(
            "write_data: position, velocity, angular_velocity must be (N, 3) and " f"kind (N,) for N = {n} radii"
        )
    unknown = set(np.unique(kind).tolist()) - set(LAMMPS_TYPE)
    if unknown:
        raise ValueError(f"write_data: kind values {sorted(unknown)} are not 0 (free), 1 (fixed) " "or 2 (kinematic)")
    if not (density > 0 and margin >= 0):
        raise ValueError(f"write_data: density = {density} must be > 0 and margin = {margin} >= 0")
    lo = (position - radius[:, None]).min(axis=0) - margin
    hi = (position + radius[:, None]).max(axis=0) + margin
    types = np.vectorize(LAMMPS_TYPE.get)(kind) if n else np.zeros(0, int)
    lines = ["LAMMPS data file: split-bottom state (bench/lammps_reference.py)", "", f"{n} atoms", "3 atom types", ""]
    for axis, a, b in zip("xyz", lo, hi):
        lines.append(f"{a:.17g} {b:.17g} {axis}lo {axis}hi")
    lines += ["", "Atoms # sphere", ""]
    for i in range(n):
        x, y, z = position[i]
        lines.append(f"{i + 1} {types[i]} {2 * radius[i]:.17g} {density:.17g} {x:.17g} {y:.17g} {z:.17g}")
    lines += ["", "Velocities", ""]
    for i in range(n):
        v, w = velocity[i], angular_velocity[i]
        lines.append(f"{i + 1} {v[0]:.17g} {v[1]:.17g} {v[2]:.17g} {w[0]:.17g} {w[1]:.17g} {w[2]:.17g}")
    path.write_text("\n".join(lines) + "\n")
    return {
        "box_lo": lo.tolist(),
        "box_hi": hi.tolist(),
        "counts": {
            name: int(np.count_nonzero(kind == k))
            for name, k in (("free", FREE), ("fixed", FIXED), ("kinematic", KINEMATIC))
        },
    }


def lammps_input(
    steps: int, dt: float, skin: float, kn: float, gamma_n: float, mu: float, gravity: float, omega: float
) -> str:
    """The LAMMPS input: read the data, the Hookean history law, a setup run, then `steps`."""
    rotate = ""
    if omega != 0:
        rotate = f"fix rot rotating move rotate 0 0 0 0 0 1 {2 * math.pi / omega:.17g}\n"
    return f"""units si
atom_style sphere
atom_modify map array
boundary f f f
newton off
comm_modify vel yes
read_data data.packing
pair_style gran/hooke/history {kn:.17g} NULL {gamma_n:.17g} NULL {mu:.17g} 1
pair_coeff * *
neighbor {skin:.17g} bin
neigh_modify delay 0 every 1 check yes exclude type 2 2 exclude type 2 3 exclude type 3 3
timestep {dt:.17g}
group mobile type 1
group rotating type 3
fix grav all gravity {gravity:.17g} vector 0 0 -1
fix nve mobile nve/sphere
{rotate}thermo {max(steps, 1)}
thermo_style custom step atoms ke
run 0
run {steps}
"""


LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
SECTION = re.compile(r"^(Pair|Neigh|Comm|Output|Modify|Other)\s*\|.*\|\s*([0-9.]+)\s*$", re.M)
NEIGHS = re.compile(r"Ave neighs/atom = ([0-9.eE+-]+)")


def parse_log(text: str) -> dict:
    """The last `run`'s loop time, atoms, steps, section shares [%] and neighbours per atom."""
    loops = LOOP.findall(text)
    if not loops:
        raise ValueError("no 'Loop time of ...' line in the LAMMPS output")
    t, procs, steps, atoms = loops[-1]
    tail = text[text.rfind("Loop time of") :]
    shares = {name.lower(): float(pct) for name, pct in SECTION.findall(tail)}
    neighs = NEIGHS.findall(tail)
    return {
        "loop_time_s": float(t),
        "procs": int(procs),
        "steps": int(steps),
        "atoms": int(atoms),
        "percent": shares,
        "neighs_per_atom": float(neighs[-1]) if neighs else math.nan,
    }


def run_lammps(lmp: str, folder: Path, procs: int = 1) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [lmp, "-in", "in.bench", "-log", "log.lammps", "-screen", "none"]
    if procs > 1:
        mpirun = shutil.which("mpirun")
        if mpirun is None:
            raise SystemExit("lammps_reference.py: --procs > 1 needs mpirun (Debian: openmpi-bin)")
        cmd = [mpirun, "--allow-run-as-root", "-np", str(procs)] + cmd
    done = subprocess.run(cmd, cwd=folder, env=env, capture_output=True, text=True)
    log = (folder / "log.lammps").read_text() if (folder / "log.lammps").is_file() else ""
    if done.returncode != 0:
        raise SystemExit(
            f"lammps_reference.py: {lmp} failed (exit {done.returncode}): " f"{(done.stderr or log)[-800:]}"
        )
    return parse_log(log)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", type=Path, help="a shear run directory with checkpoint/state.npz")
    ap.add_argument("--steps", type=int, default=2000, help="steps per repetition (>= 1)")
    ap.add_argument("--reps", type=int, default=3, help="repetitions (>= 1)")
    ap.add_argument("--lmp", default="lmp", help="the LAMMPS executable (default lmp)")
    ap.add_argument("--procs", type=int, default=1, help="LAMMPS MPI ranks (>= 1; > 1 uses mpirun)")
    ap.add_argument("--threads", type=int, default=1, help="our engine's OpenMP threads (>= 1)")
    ap.add_argument("--no-ours", action="store_true", help="only LAMMPS")
    a = ap.parse_args(argv)
    for name, value in (("--steps", a.steps), ("--reps", a.reps), ("--procs", a.procs), ("--threads", a.threads)):
        if value < 1:
            ap.error(f"{name} = {value} is invalid: must be >= 1")
    lmp = shutil.which(a.lmp)
    if lmp is None:
        ap.error(f"--lmp = {a.lmp!r}: not found (Debian: apt-get install lammps)")
    cfg_path, ck = a.run_dir / "config.json", a.run_dir / "checkpoint" / "state.npz"
    if not cfg_path.is_file() or not ck.is_file():
        ap.error(
            f"{a.run_dir} has no config.json and checkpoint/state.npz (RUN_DIR must be a "
            "shear run directory with a checkpoint)"
        )
    saved = json.loads(cfg_path.read_text())
    par = saved["parameters"]
    with np.load(ck) as st:
        state = {
            k: np.asarray(st[k])
            for k in ("position", "velocity", "angular_velocity", "radius", "kind", "kin_omega", "dt", "gravity")
        }
    mean_radius = float(par["mean_radius"])
    m_mean = float(par["density"]) * 4.0 / 3.0 * math.pi * mean_radius**3
    kin = state["kind"] == KINEMATIC
    omega = float(np.median(state["kin_omega"][kin])) if kin.any() else 0.0
    out = {"run_dir": str(a.run_dir), "particles": int(len(state["radius"])), "steps": a.steps, "reps": a.reps}
    with tempfile.TemporaryDirectory(prefix="lammps_reference_") as tmp:
        folder = Path(tmp)
        out["data"] = write_data(
            folder / "data.packing",
            state["position"],
            state["velocity"],
            state["angular_velocity"],
            state["radius"],
            state["kind"],
            float(par["density"]),
            margin=4 * mean_radius,
        )
        # LAMMPS's gamma_n is per unit effective mass: ours [kg/s] over the mean pair's m_eff.
        (folder / "in.bench").write_text(
            lammps_input(
                a.steps,
                float(state["dt"]),
                0.2 * mean_radius,
                float(par["k1"]),
                float(par["gamma_n"]) / (0.5 * m_mean),
                float(par["friction"]),
                float(np.linalg.norm(state["gravity"])),
                omega,
            )
        )
        runs = [run_lammps(lmp, folder, a.procs) for _ in range(a.reps)]
    best = min(runs, key=lambda r: r["loop_time_s"])
    out["lammps"] = dict(
        best,
        particle_steps_per_s=best["atoms"] * best["steps"] / best["loop_time_s"],
        all_loop_times_s=[r["loop_time_s"] for r in runs],
    )
    if not a.no_ours:
        sys.path.insert(0, str(ROOT))
        sys.path.insert(0, str(ROOT / "scenarios"))
        sys.path.insert(0, str(ROOT / "bench"))
        import checkpoint_speed  # noqa: E402
        import split_bottom as sb  # noqa: E402

        ye = sb.import_engine()
        with tempfile.TemporaryDirectory(prefix="lammps_reference_ours_") as scratch:
            scene = checkpoint_speed.load_run(ye, a.run_dir, a.threads, Path(scratch))
            times = checkpoint_speed.time_steps(scene, a.steps, a.reps)
        n = out["particles"]
        out["ours"] = {
            "threads": a.threads,
            "best_time_s": min(times),
            "all_times_s": times,
            "particle_steps_per_s": n * a.steps / min(times),
            "contacts": int(len(scene.contacts()["id_i"])),
        }
        out["ours_over_lammps"] = out["ours"]["particle_steps_per_s"] / out["lammps"]["particle_steps_per_s"]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
