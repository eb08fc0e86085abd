#!/usr/bin/python3
"""The split-bottom ring shear cell on LIGGGHTS (Debian liggghts 3.8.0), from OUR settled packing.

Purpose
    The experiment of scenarios/split_bottom.py (docs/PHYSICS.md §3) with LIGGGHTS's Luding law
    (``pair_style gran model luding tangential tan_luding``, the mapping of scenarios/liggghts/
    README.md), on one or more MPI ranks, written in the run-directory format (docs/RUN_DIRECTORY.md)
    so that ``python3 -m analysis RUN_DIR`` and ``python3 -m analysis --compare OUR_RUN RUN_DIR``
    read it unchanged.

Protocol
    our preparation (split_bottom.packing_for: insertion, settling with kc = 0 and 10x damping, the
    wall cut; packing.npz in --out) or --packing FILE of an existing run or sweep -> LIGGGHTS has no
    periodic wedge: the settled wedge is copied 360/Theta times into the FULL ring (N x 360/Theta
    mobile particles, the same filling height; the YADE host simulates the full ring too) -> a
    LIGGGHTS data file (types 1 mobile, 2 static wall particle r < R_s, 3 rotating wall particle
    r > R_s) -> shear from rest: the rotating wall particles turn with ``fix move rotate`` at
    Omega = 2 pi f_rotation about +z, the static ones are frozen, the smooth floor (z = 1.2 <a>) and
    cylinders (R_i, R_o) are ``fix wall/gran`` primitives with the same law -> every avg_interval in
    [t_avg_start, t_end] LIGGGHTS dumps the particles and the contacts; each dump is fed to our
    ToroidalAverager (NumPy host) while LIGGGHTS runs, then deleted.

Differences to our engine (scenarios/liggghts/README.md, "The split-bottom cell")
    * the full ring instead of the periodic wedge; no contact history from the settling (LIGGGHTS
      starts every contact as new: virgin loading k1 delta, delta_max = delta);
    * e per type pair from gamma_n with the reduced mass of two mean particles (wall: one);
    * the smooth outer cylinder does not turn (it only backs the rotating rough layer).

Run::

    /usr/bin/python3 scenarios/liggghts/split_bottom_liggghts.py --preset smoke --out results/liggghts_smoke
    /usr/bin/python3 scenarios/liggghts/split_bottom_liggghts.py --np 2 --packing results/smoke/packing.npz ...

Outputs: config.json (host "liggghts", key "liggghts_mapping"), packing.npz (ours), fields.npz +
fields.vts, particles.npz, run_stats.json, log.txt, liggghts/ (the input, data file and LIGGGHTS's log).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
for _p in (str(ROOT), str(ROOT / "scenarios"), str(HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import numpy as np  # noqa: E402

import liggghts_cell as lc  # noqa: E402
from analysis.rundir import KIND_MOBILE, KIND_ROTATING_WALL  # noqa: E402
import split_bottom as sb  # noqa: E402

PROG = "split_bottom_liggghts.py"
#: Flags of split_bottom.py that have no meaning here: no checkpoints, no VTK, LIGGGHTS's
#: tan_luding has the shifted Coulomb reference only, no OpenMP (MPI ranks: --np), no extra averagers.
#: normal_model and the non-contact adhesion: our engine's contact parts (LIGGGHTS runs its Luding model).
NOT_HERE = (
    "checkpoint_interval",
    "vtk_interval",
    "coulomb_reference",
    "threads",
    "sensitivity",
    "normal_model",
    "noncontact_adhesion",
    "noncontact_range",
)


class ConfigError(ValueError):
    pass


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument(
        "--preset",
        default="quick",
        help="smoke | quick | reduced | paper (split_bottom.py's; " "simulated as the full ring)",
    )
    ap.add_argument("--out", default=None, help="run directory (default results/liggghts_<preset>_kc<ratio>)")
    ap.add_argument(
        "--packing",
        default=None,
        metavar="FILE",
        help="packing.npz of an existing run or sweep of split_bottom.py (made with the same "
        "parameters); default: settle one here with our engine",
    )
    ap.add_argument("--np", dest="np", default="1", help="MPI ranks (1 = no mpirun), in [1, 1024]")
    ap.add_argument(
        "--hostfile",
        default=None,
        metavar="FILE",
        help="Open MPI hostfile passed to mpirun (a cluster: the hosts and their slots); needs --np > 1",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress lines on the terminal")
    for name, unit, typ, rng, doc in sb.PARAMETERS:
        if name in NOT_HERE:
            continue
        default_txt = ", ".join(f"{k}: {sb.PRESETS[k][name]}" for k in sb.PRESETS)
        ap.add_argument(
            "--" + name.replace("_", "-"),
            dest=name,
            default=None,
            help=f"{doc} [{unit or '-'}], {sb._describe(sb.PARAM[name])}; presets: {default_txt}".replace("%", "%%"),
        )
    ap.set_defaults(**{k: None for k in NOT_HERE})
    return ap


def resolve(ns) -> tuple[dict, dict, int]:
    """(cfg of the wedge our preparation settles, cfg of the ring LIGGGHTS runs, MPI ranks)."""
    try:
        n_ranks = int(ns.np)
    except ValueError:
        n_ranks = 0
    if not 1 <= n_ranks <= 1024 or str(n_ranks) != str(ns.np).strip():
        raise ConfigError(f"np (--np) = {ns.np!r} is invalid: must be an integer in [1, 1024]")
    if ns.hostfile is not None and (n_ranks < 2 or not Path(ns.hostfile).is_file()):
        raise ConfigError(
            f"hostfile (--hostfile) = {ns.hostfile!r} is invalid: must be a readable file, " "with --np >= 2"
        )
    cfg = sb.resolve(ns.preset, sb.parse_overrides(ns))
    cfg.update(threads=1, sensitivity=0)
    copies = 360.0 / cfg["wedge"]
    if abs(copies - round(copies)) > 1e-9:
        raise ConfigError(
            f"wedge = {cfg['wedge']} deg is invalid for LIGGGHTS: 360/wedge must be an integer "
            "(the ring is made of copies of the settled periodic wedge)"
        )
    if not cfg["k1"] < cfg["kp"]:
        raise ConfigError(
            f"k1 = {cfg['k1']} is invalid for LIGGGHTS: must be < kp = {cfg['kp']} " "(LIGGGHTS divides by kp - k1)"
        )
    if cfg["gamma_t"] > 0 and cfg["gamma_n"] <= 0:
        raise ConfigError(
            f"gamma_t = {cfg['gamma_t']} is invalid for LIGGGHTS: must be 0 when gamma_n = 0 "
            "(LIGGGHTS's tangential viscosity is a multiple of gamma_n)"
        )
    try:
        lc.mapping(cfg)
    except ValueError as e:
        raise ConfigError(str(e))
    ring = dict(cfg, wedge=360.0, n_particles=int(round(cfg["n_particles"] * copies)))
    return cfg, ring, n_ranks


def command(n_ranks: int, hostfile: str | None = None) -> list[str]:
    """liggghts (under mpirun for n_ranks > 1); ConfigError naming the Debian package if missing."""
    if shutil.which("liggghts") is None:
        raise ConfigError(
            "the `liggghts` command is not on PATH: install the Debian package liggghts "
            "(scripts/bootstrap.sh --tests does)"
        )
    cmd = ["liggghts", "-in", "in.split_bottom", "-log", "liggghts.log", "-echo", "none", "-screen", "none"]
    if n_ranks > 1:
        if shutil.which("mpirun") is None:
            raise ConfigError(
                "the `mpirun` command is not on PATH: install the Debian package openmpi-bin "
                "(scripts/bootstrap.sh --tests does)"
            )
        flags = (["--allow-run-as-root"] if os.geteuid() == 0 else []) + ["--oversubscribe"]
        if hostfile:
            flags += ["--hostfile", str(Path(hostfile).resolve())]
        cmd = ["mpirun"] + flags + ["-np", str(n_ranks)] + cmd
    return cmd


def other_host(out: Path) -> str | None:
    """The host of the run in `out` if it is not ours to replace (its files would be deleted)."""
    try:
        host = json.loads((out / "config.json").read_text()).get("host")
    except (OSError, ValueError, AttributeError):
        return None
    return None if host == "liggghts" else str(host)


def load_packing(path: str, cfg: dict) -> dict:
    """--packing FILE: our packing.npz; refused unless it was made with this configuration."""
    try:
        st = sb.load_npz(Path(path))
    except Exception as e:  # noqa: BLE001 - missing or foreign file
        raise ConfigError(f"packing (--packing) = {path!r} is invalid: not a readable packing.npz ({e})")
    try:
        made = json.loads(str(st["packing_key"]))
    except (KeyError, ValueError) as e:
        raise ConfigError(f"packing (--packing) = {path!r} is invalid: no packing_key ({e})")
    differ = sorted(k for k in made if k != "packing_format" and made[k] != cfg.get(k))
    if differ:
        raise ConfigError(
            f"packing (--packing) = {path!r} is invalid: made with other "
            + ", ".join(f"{k} ({made[k]!r}, here {cfg.get(k)!r})" for k in differ)
            + "; give the flags of the run that made it"
        )
    return sb.unpack_state(st)


# ------------------------------------------------------------------------------------------------
def prepare(cfg, ring_cfg, out: Path, packing: dict, log) -> dict:
    """The LIGGGHTS working directory out/liggghts: data file and input script. Returns the steps."""
    ring = lc.ring_from_wedge(packing, cfg["wedge"])
    n_wedge = int(np.sum(np.asarray(packing["kind"]) == 0))  # N (also where --fill-height chose it)
    ring_cfg["n_particles"] = n_wedge * ring["copies"]
    work = out / "liggghts"
    if work.exists():
        shutil.rmtree(work)
    (work / "dump").mkdir(parents=True)
    P, R = ring["position"], ring["radius"]
    a_max = float(R.max())
    half = cfg["r_outer"] + 4 * a_max
    box = (
        -half,
        half,
        float((P[:, 2] - R).min()) - 4 * a_max,
        max(3 * float(packing["fill_height"]), float((P[:, 2] + R).max())) + 10 * a_max,
    )
    lc.write_data(work / "cell.data", ring, cfg["density"], (box[0], box[1], box[2], box[3]))
    dt = cfg["dt"] if cfg["dt"] > 0 else sb.critical_dt_estimate(cfg) / 50
    every = max(1, int(round(cfg["avg_interval"] / dt)))
    n_end = int(round(cfg["t_end"] / dt))
    steps = dict(
        dt=dt, every=every, n_end=n_end, n_avg_start=int(round(cfg["t_avg_start"] / dt)), thermo=max(1, n_end // 20)
    )
    mp = lc.mapping(cfg)
    (work / "in.split_bottom").write_text(lc.input_script(cfg, mp, steps, sb.shear_floor_height(cfg)))
    log(
        f"LIGGGHTS has no periodic wedge: the full ring, {ring['copies']} copies of the settled "
        f"{cfg['wedge']:g} deg wedge, {int(np.sum(ring['type'] == lc.MOBILE))} mobile "
        f"(= {n_wedge} x 360/{cfg['wedge']:g}), {int(np.sum(ring['type'] == lc.STATIC))} static and "
        f"{int(np.sum(ring['type'] == lc.ROTATING))} rotating wall particles"
    )
    return dict(steps, ring=ring, mapping=mp, work=work)


class Feeder:
    """Feeds each complete dump to the averager (and the phi unwrapping) and deletes it."""

    def __init__(self, cfg, run, averager, omega, log):
        self.cfg, self.run, self.av, self.omega, self.log = cfg, run, averager, omega, log
        self.done, self.phi_last, self.phi_turned, self.t_first, self.t_last = set(), None, None, None, None
        self.seconds, self.residual_free, self.n_multi, self.n_wall_contacts = 0.0, 0.0, 0, 0
        self.n_smooth_contacts, self.force_scale = 0, []  # (median |f| of the contacts per dump)
        self.weight_ratio = []  # sum over wall contacts of f_z on the mobile particles / their weight

    def pending(self, final: bool) -> list[int]:
        steps = sorted(int(p.name.split(".")[1]) for p in (self.run["work"] / "dump").glob("atoms.*.txt"))
        steps = [s for s in steps if s not in self.done]
        return steps if final else steps[:-1]  # the newest may still be written

    def feed(self, final: bool = False) -> None:
        d = self.run["work"] / "dump"
        for s in self.pending(final):
            t0 = time.time()
            _, atoms = lc.read_dump(d / f"atoms.{s}.txt", 16)
            _, pairs = lc.read_dump(d / f"pairs.{s}.txt", lc.N_PAIR_COLUMNS)
            self.done.add(s)
            (d / f"atoms.{s}.txt").unlink()
            (d / f"pairs.{s}.txt").unlink()
            if s % self.run["every"] or not self.run["n_avg_start"] <= s <= self.run["n_end"]:
                continue
            snap = lc.snapshot(atoms, pairs, self.cfg, sb.shear_floor_height(self.cfg))
            t = s * self.run["dt"]
            self.av.accumulate_arrays(
                snap["position"],
                snap["velocity"],
                snap["radius"],
                snap["mass"],
                t,
                kind=snap["kind"],
                ids=snap["ids"],
                angular_velocity=snap["angular_velocity"],
                contacts=snap["contacts"],
            )
            self.track(snap, t)
            self.seconds += time.time() - t0

    def track(self, snap, t):
        """Unwrapped phi of the mobile particles (increments per dump < pi), and the checks."""
        mob = snap["kind"] == KIND_MOBILE
        phi = np.arctan2(snap["position"][mob, 1], snap["position"][mob, 0])
        if self.phi_last is None:
            self.ids_mobile, self.phi_turned, self.t_first = snap["ids"][mob], np.zeros(int(mob.sum())), t
        else:
            self.phi_turned += (phi - self.phi_last + math.pi) % (2 * math.pi) - math.pi
        self.phi_last, self.t_last = phi, t
        self.residual_free = max(self.residual_free, snap["residual_free"])
        self.n_multi += snap["n_multi_wall"]
        cs = snap["contacts"]
        walls = cs["partner"] != 0
        self.n_wall_contacts += int(walls.sum())
        self.n_smooth_contacts += int(np.sum(cs["partner"] == 2))
        self.force_scale.append(float(np.median(np.linalg.norm(cs["force"], axis=1))) if len(walls) else 0.0)
        weight = float(snap["mass"][mob].sum()) * lc.GRAVITY
        self.weight_ratio.append(float(cs["force"][walls, 2].sum()) / weight)


def thermo_rows(log_path: Path) -> list[tuple[int, float]]:
    """(step, cpu seconds) of LIGGGHTS's thermo rows (thermo_style custom step atoms ke cpu)."""
    rows = []
    if log_path.is_file():
        for line in log_path.read_text(errors="replace").splitlines():
            w = line.split()
            if len(w) == 4 and w[0].isdigit() and w[1].isdigit():
                rows.append((int(w[0]), float(w[3])))
    return rows


def run_liggghts(cmd, run, feeder, log, quiet) -> float:
    """Runs LIGGGHTS in run['work'], feeding dumps as they complete; returns its wall time [s]."""
    work = run["work"]
    t0, seen = time.time(), 0
    with open(work / "liggghts.out", "w") as out:
        proc = subprocess.Popen(cmd, cwd=work, stdout=out, stderr=subprocess.STDOUT)
        while proc.poll() is None:
            time.sleep(0.5)
            feeder.feed()
            rows = thermo_rows(work / "liggghts.log")
            for step, _ in rows[seen:]:
                el = time.time() - t0
                eta = f"{el * (run['n_end'] - step) / step:.0f} s" if step else "unknown"
                log(
                    f"shear: t = {step * run['dt']:.4g} s (step {step}/{run['n_end']}, "
                    f"{100 * step / run['n_end']:.1f} %), wall {el:.1f} s, ETA {eta}, "
                    f"snapshots {feeder.av.n_snapshots}"
                )
            seen = len(rows)
    wall = time.time() - t0
    if proc.returncode != 0:
        text = "".join(
            (work / f).read_text(errors="replace") for f in ("liggghts.out", "liggghts.log") if (work / f).is_file()
        )
        tail = [line for line in text.strip().splitlines() if line.strip()][-3:]
        raise RuntimeError(f"LIGGGHTS failed (status {proc.returncode}): {' | '.join(tail)}")
    feeder.feed(final=True)
    return wall


def liggghts_version(work: Path) -> str:
    for line in (work / "liggghts.log").read_text(errors="replace").splitlines()[:5]:
        if line.startswith("LIGGGHTS (Version "):  # the name and number, not the build stamp
            return line[len("LIGGGHTS (Version ") :].split(",")[0].strip()
    return "unknown"


def memory_per_rank_mb(work: Path) -> float | None:
    """LIGGGHTS's own count of the memory of one MPI rank [MB]: the largest "Memory usage per
    processor" of its log (one line per run command; the shear run's is the largest). None if the
    log has none."""
    values = []
    for line in (work / "liggghts.log").read_text(errors="replace").splitlines():
        if line.startswith("Memory usage per processor ="):
            try:
                values.append(float(line.split("=")[1].split()[0]))
            except (IndexError, ValueError):
                continue
    return max(values) if values else None


def processor_grid(work: Path) -> str:
    for line in (work / "liggghts.log").read_text(errors="replace").splitlines():
        if line.strip().endswith("MPI processor grid"):
            return line.strip()
    return "unknown"


# ------------------------------------------------------------------------------------------------
def run(cfg, ring_cfg, n_ranks, out: Path, packing: dict, log, quiet, hostfile=None) -> dict:
    import yade_ext as ye

    cmd = command(n_ranks, hostfile)
    prep = prepare(cfg, ring_cfg, out, packing, log)
    H = float(packing["fill_height"])
    omega = sb.omega_drive(cfg)
    averager = sb.make_averager(ye, ring_cfg, prep["every"], H)
    mp = prep["mapping"]
    cfg_json = sb.run_config_json(
        ring_cfg,
        cfg["kc_ratio"],
        dict(
            host="liggghts",
            averaging=sb.averaging_meta(ring_cfg, averager),
            fill_height_settled=H,
            wall_layer_thickness=float(packing["wall_layer_thickness"]),
            bottom_layer_height=float(packing["bottom_layer_height"]),
        ),
    )
    cfg_json["material"]["coulomb_reference"] = "shifted"
    cfg_json["liggghts_mapping"] = dict(
        mp,
        types={
            "1": "mobile",
            "2": "static wall particle",
            "3": "rotating wall particle",
            "4": "smooth walls (fix wall/gran primitives)",
        },
        walls=dict(
            floor=f"zplane {sb.shear_floor_height(cfg)!r}",
            inner=f"zcylinder {cfg['r_inner']!r}",
            outer=f"zcylinder {cfg['r_outer']!r} (static: ours turns with Omega)",
        ),
        rotation=f"fix move rotate about +z, period 1/f_rotation = {1 / cfg['f_rotation']!r} s",
        notes=[
            "kc -> coefficientAdhesionStiffness = kc/k1, kp -> UnloadingStiffness = kp/k1, kt -> "
            "coeffFrictionStiffness = kt/k1, gamma_t -> FrictionViscosity = gamma_t/gamma_n",
            "gamma_n -> coefficientRestitution per type pair with m12 of two mean particles (m/2), "
            "m for a smooth wall; LIGGGHTS's gamma_n then scales with sqrt(m12) of each pair",
            "no contact history from the settling: every contact starts anew (delta_max = delta)",
        ],
    )
    cfg_json["geometry"].update(
        periodic=False,
        side_walls="none: the full ring",
        ring_copies=int(prep["ring"]["copies"]),
        requested_wedge_deg=cfg["wedge"],
        requested_n_particles=ring_cfg["n_particles"] // prep["ring"]["copies"],
    )
    cfg_json["n_ranks"] = n_ranks
    cfg_json["dt"] = prep["dt"]
    sb.atomic_json(out / "config.json", cfg_json)
    log(
        f"shear run kc/kp = {cfg['kc_ratio']} into {out}: {len(prep['ring']['id'])} particles on {n_ranks} "
        f"MPI rank(s), dt = {prep['dt']:g} s, {prep['n_end']} steps, a dump every {prep['every']} steps from "
        f"step {prep['n_avg_start']}; " + " ".join(cmd).replace(str(ROOT) + os.sep, "")
    )
    feeder = Feeder(ring_cfg, prep, averager, omega, log)
    wall = run_liggghts(cmd, prep, feeder, log, quiet)
    return finish(cfg, ring_cfg, n_ranks, out, prep, feeder, wall, H, omega, log)


def finish(cfg, ring_cfg, n_ranks, out, prep, feeder, wall, H, omega, log) -> dict:
    av = feeder.av
    if av.n_snapshots > 0:
        sb.atomic_npz(out / "fields.npz", {k: np.asarray(v) for k, v in av.fields().items()})
        av.write_vts(str(out / "fields.vts"))
    _, final = lc.read_dump(prep["work"] / "final.txt", 16)
    ids, kind = final[:, 0].astype(np.int64), (final[:, 1] - 1).astype(np.uint8)
    P = final[:, 2:5]
    r = np.hypot(P[:, 0], P[:, 1])
    disp = np.where(kind == KIND_ROTATING_WALL, r * omega, 0.0)
    if feeder.phi_turned is not None and feeder.t_last > feeder.t_first:
        where = {int(i): q for q, i in enumerate(ids)}
        rows = np.array([where[int(i)] for i in feeder.ids_mobile])
        disp[rows] = r[rows] * feeder.phi_turned / (feeder.t_last - feeder.t_first)
    sb.atomic_npz(
        out / "particles.npz",
        dict(
            id=ids,
            position=P,
            velocity=final[:, 5:8],
            angular_velocity=final[:, 8:11],
            radius=final[:, 11],
            mass=final[:, 12],
            kind=kind,
            displacement_per_second=disp,
        ),
    )
    mob = kind == KIND_MOBILE
    start = prep["ring"]
    rot0 = start["position"][start["type"] == lc.ROTATING]
    turned = lc.ring_turn(rot0, P[kind == KIND_ROTATING_WALL], prep["n_end"] * prep["dt"] * omega)
    stats = dict(
        host="liggghts",
        liggghts_version=liggghts_version(prep["work"]),
        n_ranks=n_ranks,
        processor_grid=processor_grid(prep["work"]),
        memory_per_rank_MB=memory_per_rank_mb(prep["work"]),
        threads=1,
        n_particles=int(mob.sum()),
        n_wall_particles=int((~mob).sum()),
        # Mobile particles touching the smooth floor at the end (geometric: z - a < z_f); the force
        # they carry is not read back from LIGGGHTS.
        floor_contacts=int(np.sum(mob & (P[:, 2] - final[:, 11] < sb.shear_floor_height(cfg)))),
        floor_force_share=None,
        steps=int(prep["n_end"]),
        dt=prep["dt"],
        t_end=prep["n_end"] * prep["dt"],
        wall_time_s=wall,
        engine_seconds=dict(liggghts_and_feeding=wall, averaging=feeder.seconds),
        particle_steps_per_s=len(ids) * prep["n_end"] / max(wall, 1e-9),
        fill_height=sb.surface_height(P[mob], final[mob, 11], ring_cfg),
        fill_height_settled=H,
        n_snapshots=int(av.n_snapshots),
        n_wall_contacts=int(feeder.n_wall_contacts),
        n_smooth_wall_contacts=int(feeder.n_smooth_contacts),
        n_multi_wall_contacts=int(feeder.n_multi),
        largest_unexplained_force_N=feeder.residual_free,
        median_contact_force_N=float(np.median(feeder.force_scale)) if feeder.force_scale else None,
        wall_force_over_weight=dict(
            mean=float(np.mean(feeder.weight_ratio)) if feeder.weight_ratio else None, per_snapshot=feeder.weight_ratio
        ),
        rotating_wall_turn_error_m=turned,
    )
    sb.atomic_json(out / "run_stats.json", stats)
    log(
        f"done: {stats['steps']} steps, {wall:.1f} s on {n_ranks} rank(s), "
        f"{stats['particle_steps_per_s']:.3g} particle-steps/s, H = {stats['fill_height'] * 1e3:.2f} mm, "
        f"wall force / weight {stats['wall_force_over_weight']['mean']}"
    )
    return stats


def main(argv=None) -> int:
    ap = build_parser()
    ns = ap.parse_args(argv)
    try:
        cfg, ring_cfg, n_ranks = resolve(ns)
        command(n_ranks, ns.hostfile)  # both programs present, before anything is written
        packing = load_packing(ns.packing, cfg) if ns.packing else None
        out = Path(ns.out) if ns.out else ROOT / "results" / f"liggghts_{ns.preset}_kc{cfg['kc_ratio']:g}"
        if out.exists() and not out.is_dir():
            raise ConfigError(f"out (--out) = {str(out)!r} is invalid: exists and is not a directory")
        host = other_host(out)
        if host:
            raise ConfigError(
                f"out (--out) = {str(out)!r} is invalid: it holds a run of host {host!r}; " "choose another directory"
            )
    except (ConfigError, sb.ConfigError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    # an earlier LIGGGHTS run here: its results go (its packing.npz stays, reused if it matches)
    for old in (
        "run_stats.json",
        "fields.npz",
        "fields.vts",
        "particles.npz",
        "config.json",
        "summary.json",
        "report.md",
        "yield_locus.csv",
    ):
        (out / old).unlink(missing_ok=True)
    log = sb.make_logger(out / "log.txt", ns.quiet, prefix="liggghts")
    try:
        if packing is None:
            import yade_ext as ye

            packing = sb.packing_for(ye, cfg, out, log)
        else:
            log(f"packing from {ns.packing}")
        run(cfg, ring_cfg, n_ranks, out, packing, log, ns.quiet, ns.hostfile)
        return 0
    except RuntimeError as e:
        print(f"{PROG}: run stopped: {e}", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
