"""The shear run in a run directory (docs/RUN_DIRECTORY.md): the averagers, checkpoints,
energy.csv, fields and the final particle and run statistics."""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from kill_point import kill_point
from analysis.rundir import KIND_MOBILE, KIND_ROTATING_WALL

from . import cell, files
from .cell import omega_drive, shear_floor_height, sim_dt, standard_engines, surface_height

CHECKPOINT_VERSION = 1


def make_averager(ye, cfg: dict, steps_per_snapshot: int, fill_height: float, stress_forces: str = "normal"):
    """The run's ToroidalAverager: grid Δr = Δz = ⟨a⟩ from R_i to R_o and up to 1.3 H; contact
    stress from the normal forces (the paper) or, with stress_forces="full", the total forces."""
    w = cfg["cg_width"] if cfg["cg_width"] > 0 else cfg["mean_radius"]
    dr = cfg["mean_radius"]
    r_min, r_max = cfg["r_inner"], cfg["r_outer"]
    nr = max(3, int(round((r_max - r_min) / dr)) + 1)
    z_max = max(1.3 * fill_height, 10 * cfg["mean_radius"])
    nz = max(3, int(round(z_max / dr)) + 1)
    return ye.ToroidalAverager(
        r_min=r_min,
        r_max=r_max,
        nr=nr,
        z_min=0.0,
        z_max=z_max,
        nz=nz,
        width=w,
        kernel=cfg["cg_kernel"],
        wedge=math.radians(cfg["wedge"]),
        t_start=cfg["t_avg_start"],
        t_end=cfg["t_end"] + 1e-9,
        every_steps=steps_per_snapshot,
        stress_forces=stress_forces,
    )


def sensitivity_variants(cfg: dict) -> dict:
    """The extra averagers of the sensitivity checks: name → configuration overrides.
    Each sees the same run; only the coarse-graining width or the averaging window differs."""
    if not cfg.get("sensitivity", 0):
        return {}
    w = cfg["cg_width"] if cfg["cg_width"] > 0 else cfg["mean_radius"]
    # The halves split between two snapshots, so that every snapshot lands in exactly one half.
    mid = 0.5 * (cfg["t_avg_start"] + cfg["t_end"]) - 0.5 * cfg["avg_interval"]
    return {
        "w0.5": dict(cg_width=0.5 * w),
        "w2": dict(cg_width=2.0 * w),
        "first_half": dict(t_end=mid),
        "second_half": dict(t_avg_start=mid),
    }


def averaging_meta(cfg, averager):
    w = cfg["cg_width"] if cfg["cg_width"] > 0 else cfg["mean_radius"]
    return dict(
        kernel=cfg["cg_kernel"],
        width=w,
        dr=cfg["mean_radius"],
        dz=cfg["mean_radius"],
        every_steps=int(averager.every_steps),
    )


def run_config_json(cfg: dict, kc_ratio: float, extra: dict) -> dict:
    """config.json in the documented form (docs/RUN_DIRECTORY.md) plus the flat parameters."""
    mat = dict(
        density=cfg["density"],
        loading_stiffness=cfg["k1"],
        unloading_stiffness_max=cfg["kp"],
        adhesion_stiffness=kc_ratio * cfg["kp"],
        plasticity_depth=cfg["phi_f"],
        tangential_stiffness=cfg["kt"],
        static_friction=cfg["friction"],
        dynamic_friction=cfg["friction"],
        normal_viscosity=cfg["gamma_n"],
        tangential_viscosity=cfg["gamma_t"],
        coulomb_reference=cfg["coulomb_reference"],
    )
    if cfg.get("normal_model", "hysteretic") == "linear":
        mat = dict(
            model="linear",
            density=cfg["density"],
            normal_stiffness=cfg["kp"],
            normal_viscosity=cfg["gamma_n"],
            tangential_stiffness=cfg["kt"],
            static_friction=cfg["friction"],
            dynamic_friction=cfg["friction"],
            tangential_viscosity=cfg["gamma_t"],
        )
    mat.update(cell.noncontact_fields(cfg))
    geom = dict(
        r_inner=cfg["r_inner"],
        r_split=cfg["r_split"],
        r_outer=cfg["r_outer"],
        wedge_deg=cfg["wedge"],
        wall_layer="one layer of fixed particles cut from the settled packing "
        "(centres within a_i + <a>/2 of a backing wall)",
        wall_layer_thickness=float(extra.get("wall_layer_thickness", 0.0)),
        bottom_layer_height=float(extra.get("bottom_layer_height", 0.0)),
        floor_height=shear_floor_height(cfg),
    )
    out = dict(
        host="yade_ext",
        preset=cfg["preset"],
        kc_ratio=kc_ratio,
        material=mat,
        geometry=geom,
        mean_radius=cfg["mean_radius"],
        f_rotation=cfg["f_rotation"],
        omega_drive=omega_drive(cfg),
        dt=cfg["dt"],
        t_end=cfg["t_end"],
        t_avg_start=cfg["t_avg_start"],
        parameters=dict(cfg),
    )
    out["parameters"]["kc_ratio"] = kc_ratio
    out.update(extra)
    return out


def floor_contact_stats(scene) -> dict:
    """Contacts of mobile particles with the smooth floor (wall 0, raised to z_f under the rough
    bottom; docs/RUN_DIRECTORY.md): how many, and the share of the mobile particles' weight that
    they carry (vertical force on the floor / sum m g). Both are 0 while the rough bottom holds
    the granulate; a particle that fell through it shows up here long before it could sink."""
    c = scene.contacts()
    on_floor = c["id_j"] == -1  # id_j = -1 - wall index; the floor is wall 0
    mob = scene.kinds == KIND_MOBILE
    weight = float(np.sum(scene.masses[mob])) * float(np.linalg.norm(scene.gravity))
    f_z = float(np.sum(c["force"][on_floor, 2])) if on_floor.any() else 0.0
    return dict(floor_contacts=int(np.count_nonzero(on_floor)), floor_force_share=f_z / weight if weight > 0 else 0.0)


ENERGY_FILE = "energy.csv"
ENERGY_HEADER = "time_s,kinetic_J,elastic_J,potential_J,drive_power_W,contacts,floor_contacts," "floor_force_share"


class Run:
    """One shear run in a run directory: start from a packing or resume from a checkpoint."""

    def __init__(self, ye, cfg: dict, kc_ratio: float, out: Path, log, quiet: bool = False):
        self.ye, self.cfg, self.kc, self.out, self.log, self.quiet = ye, cfg, kc_ratio, Path(out), log, quiet

    def setup(
        self,
        state: dict,
        averager_state: dict | None = None,
        resuming: bool = False,
        sensitivity_state: dict | None = None,
    ):
        ye, cfg = self.ye, self.cfg
        scene = cell.build_scene(ye, cfg, self.kc, floor_z=shear_floor_height(cfg))
        scene.set_state(state)
        scene.dt = sim_dt(ye, scene, cfg)
        self.fill_height = float(state.get("fill_height", 0.0))
        every = max(1, int(round(cfg["avg_interval"] / scene.dt)))
        self.averager = make_averager(ye, cfg, every, self.fill_height)
        if averager_state is not None:
            self.averager.set_state(averager_state)
        # Sensitivity averagers: same snapshots, other width or window (written to sensitivity/).
        self.variants = {}
        for name, over in sensitivity_variants(cfg).items():
            vcfg = dict(cfg, **over)
            av = make_averager(ye, vcfg, every, self.fill_height)
            key = f"sensitivity__{name}__"
            if averager_state is not None and sensitivity_state is not None:
                av.set_state({k[len(key) :]: v for k, v in sensitivity_state.items() if k.startswith(key)})
            self.variants[name] = (vcfg, av)
        engines = standard_engines(ye, scene, cfg) + [self.averager] + [av for _, av in self.variants.values()]
        if cfg["vtk_interval"] > 0:
            vtk_every = max(1, int(round(cfg["vtk_interval"] / scene.dt)))
            engines.append(ye.VTKRecorder(str(self.out / "vtk"), every_steps=vtk_every, append=resuming))
        scene.engines = engines
        scene.check()
        self.scene = scene

    def save_checkpoint(self):
        ck = self.out / "checkpoint"
        ck.mkdir(exist_ok=True)
        state = self.scene.get_state()
        state = {k: np.asarray(v) for k, v in state.items()}
        state["checkpoint_version"] = np.array(CHECKPOINT_VERSION)
        state["fill_height"] = np.array(self.fill_height)
        state["phi_start"] = self.phi_start
        state["t_phi_start"] = np.array(self.t_phi_start)
        state["wall_time_s"] = np.array(self.wall_time)
        state["cpu_time_s"] = np.array(self.cpu_time)
        state["cpu_time_from_step"] = np.array(self.cpu_from_step)
        for k, v in self.averager.get_state().items():
            state["averager__" + k] = np.asarray(v)
        for name, (_, av) in self.variants.items():
            for k, v in av.get_state().items():
                state[f"sensitivity__{name}__{k}"] = np.asarray(v)
        self.record_energy()  # before the state: a run killed between the two writes it again
        files.atomic_npz(ck / "state.npz", state)
        # The same state for an uninterrupted run: the next step rebuilds the neighbour list, as
        # after a restart (bitwise-identical continuation).
        self.scene.force_rebuild = True
        self.write_fields()

    def record_energy(self):
        """One row of energy.csv at this checkpoint (docs/RUN_DIRECTORY.md): kinetic, elastic and
        gravitational energy of the mobile particles and the power the driven wall particles put in,
        P = -sum(F.v + T.w) over them (the force on a wall particle is the granulate's reaction).
        Rows at or after this time (written by a process stopped after them) are replaced."""
        scene, path = self.scene, self.out / ENERGY_FILE
        t = float(scene.time)
        rows = []
        if path.is_file():
            rows = [
                line
                for line in path.read_text().splitlines()[1:]
                if line and float(line.split(",")[0]) < t - 0.5 * scene.dt
            ]
        kinds, mass = scene.kinds, scene.masses
        mob = kinds == KIND_MOBILE
        g = float(np.linalg.norm(scene.gravity))
        e_pot = float(np.sum(mass[mob] * g * scene.positions[mob, 2]))
        moving = kinds == KIND_ROTATING_WALL
        power = -float(
            np.sum(scene.forces[moving] * scene.velocities[moving])
            + np.sum(scene.torques[moving] * scene.angular_velocities[moving])
        )
        floor = floor_contact_stats(scene)
        rows.append(
            f"{t:.9g},{scene.kinetic_energy():.9g},{scene.elastic_energy():.9g},{e_pot:.9g},"
            f"{power:.9g},{int(scene.contact_count())},{floor['floor_contacts']},"
            f"{floor['floor_force_share']:.9g}"
        )
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(ENERGY_HEADER + "\n" + "\n".join(rows) + "\n")
        tmp.replace(path)

    def last_floor_stats(self) -> dict:
        """The floor contacts at t_end: the last row of energy.csv, written by the checkpoint at t_end
        (a run resumed from that checkpoint has evaluated no forces of its own before it finishes)."""
        path = self.out / ENERGY_FILE
        rows = path.read_text().splitlines()[1:] if path.is_file() else []
        if not rows or abs(float(rows[-1].split(",")[0]) - float(self.scene.time)) > 0.5 * self.scene.dt:
            return floor_contact_stats(self.scene)
        cols = dict(zip(ENERGY_HEADER.split(","), rows[-1].split(",")))
        return dict(floor_contacts=int(cols["floor_contacts"]), floor_force_share=float(cols["floor_force_share"]))

    def write_fields(self):
        if self.averager.n_snapshots > 0:
            fields = self.averager.fields()
            files.atomic_npz(self.out / "fields.npz", {k: np.asarray(v) for k, v in fields.items()})
            kill_point("fields_write")
            self.averager.write_vts(str(self.out / "fields.vts"))
        for name, (vcfg, av) in self.variants.items():
            if av.n_snapshots == 0:
                continue
            d = self.out / "sensitivity" / name
            d.mkdir(parents=True, exist_ok=True)
            # A run directory of its own (docs/RUN_DIRECTORY.md): python3 -m analysis DIR reads it.
            # Written once: only the averaged fields change from one checkpoint to the next.
            main_cfg = self.out / "config.json"
            if main_cfg.is_file() and not (d / "config.json").is_file():
                c = json.loads(main_cfg.read_text())
                c.update(
                    t_end=vcfg["t_end"],
                    t_avg_start=vcfg["t_avg_start"],
                    averaging=averaging_meta(vcfg, av),
                    sensitivity_of=str(self.out.name),
                    sensitivity_variant=name,
                )
                files.atomic_json(d / "config.json", c)
            files.atomic_npz(d / "fields.npz", {k: np.asarray(v) for k, v in av.fields().items()})

    def run(self, phi_start=None, t_phi_start=0.0, wall_time=0.0, cpu_time=None, cpu_from_step=None):
        """Runs to t_end. wall_time: seconds already spent (a resumed run), pauses included;
        cpu_time: the process's CPU seconds (all threads) already spent since step cpu_from_step,
        which a stopped (SIGSTOP) process does not accrue; None: counted from the current step on
        (a run resumed from a checkpoint that did not record it)."""
        scene, cfg = self.scene, self.cfg
        n_end = int(round(cfg["t_end"] / scene.dt))
        ck_every = max(1, int(round(cfg["checkpoint_interval"] / scene.dt)))
        n_avg_start = int(round(cfg["t_avg_start"] / scene.dt))
        self.phi_start = phi_start if phi_start is not None else np.zeros(len(scene))
        self.t_phi_start = t_phi_start
        self.wall_time = wall_time
        self.cpu_time = 0.0 if cpu_time is None else cpu_time
        self.cpu_from_step = int(scene.step) if cpu_time is None else int(cpu_from_step)
        progress = 0 if self.quiet else max(1, ck_every // 4)
        while scene.step < n_end:
            # Chunk boundaries: checkpoints and the start of the averaging window.
            nxt = min(n_end, (scene.step // ck_every + 1) * ck_every)
            if scene.step < n_avg_start < nxt:
                nxt = n_avg_start
            t0, c0 = time.time(), time.process_time()
            scene.run(nxt - scene.step, progress_every=progress, progress_end_step=n_end, progress_label="shear")
            self.wall_time += time.time() - t0
            self.cpu_time += time.process_time() - c0
            self.log_thread_decisions()
            kill_point("shear")
            if scene.step == n_avg_start:
                self.phi_start = scene.phi_unwrapped
                self.t_phi_start = scene.time
            if scene.step % ck_every == 0 or scene.step == n_end:
                self.save_checkpoint()
                self.log(f"checkpoint t = {scene.time:.4g} s (step {scene.step}), wall {self.wall_time:.1f} s")
        self.finish()

    def log_thread_decisions(self):
        """The thread governor's switches since the last call (threads = 0: chosen at run time)."""
        for line in self.scene.pop_thread_log():
            self.log(f"threads: {line}")

    def finish(self):
        scene, cfg = self.scene, self.cfg
        self.write_fields()
        kinds = scene.kinds
        pos = scene.positions
        phi = scene.phi_unwrapped
        span = max(scene.time - self.t_phi_start, 1e-30)
        r = np.hypot(pos[:, 0], pos[:, 1])
        disp = r * (phi - self.phi_start) / span
        files.atomic_npz(
            self.out / "particles.npz",
            dict(
                id=scene.ids,
                position=pos,
                velocity=scene.velocities,
                angular_velocity=scene.angular_velocities,
                radius=scene.radii,
                mass=scene.masses,
                kind=kinds,
                displacement_per_second=disp,
            ),
        )
        kill_point("finish")
        n_all = len(scene)
        mob = kinds == KIND_MOBILE
        H = surface_height(pos[mob], scene.radii[mob], cfg)
        floor = self.last_floor_stats()
        if floor["floor_contacts"]:
            self.log(
                f"note: {floor['floor_contacts']} mobile particle(s) touch the smooth floor under the rough "
                f"bottom, carrying {100 * floor['floor_force_share']:.3g} % of the weight"
            )
        stats = dict(
            host="yade_ext",
            n_particles=int(mob.sum()),
            n_wall_particles=int((~mob).sum()),
            **floor,
            steps=int(scene.step),
            wall_time_s=self.wall_time,
            cpu_time_s=self.cpu_time,
            cpu_time_from_step=self.cpu_from_step,
            particle_steps_per_s=n_all * scene.step / max(self.wall_time, 1e-9),
            threads=int(cfg["threads"]),
            fill_height=H,
            fill_height_settled=self.fill_height,
            dt=scene.dt,
            t_end=scene.time,
            n_snapshots=int(self.averager.n_snapshots),
            engine_seconds=scene.engine_seconds(),
            n_rebuilds=int(scene.n_rebuilds),
        )
        files.atomic_json(self.out / "run_stats.json", stats)
        for name in self.variants:  # the same run seen by the sensitivity averagers
            if (self.out / "sensitivity" / name).is_dir():
                files.atomic_json(self.out / "sensitivity" / name / "run_stats.json", stats)
        self.log(
            f"done: {stats['steps']} steps, {stats['wall_time_s']:.1f} s, "
            f"{stats['particle_steps_per_s']:.3g} particle-steps/s, H = {H * 1e3:.2f} mm"
        )
