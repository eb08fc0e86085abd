"""The split-bottom ring shear cell in real YADE (Debian yade 2023.02a), for comparison with ours.

Purpose
    The experiment of scenarios/split_bottom.py (docs/PHYSICS.md §3) with YADE's own Luding law
    (LudingMat, Ip2_LudingMat_LudingMat_LudingPhys, Law2_ScGeom_LudingPhys_Basic), written in the
    same run-directory format (docs/RUN_DIRECTORY.md) so that ``python3 -m analysis`` reads it
    unchanged and ``python3 -m analysis --compare OUR_RUN YADE_RUN`` compares the two.

Protocol (the same as ours, step for step)
    random non-overlapping insertion (split_bottom.insert_particles, same seed) -> settling with
    kc = 0 and 10x damping (G0 = 10 gamma_n, Newton damping 0.2, dt = min(5 dt, t_c/10)) until
    E_kin/E_el < settle_ratio (after 0.1 s) -> the "mold": every particle within a_i + <a>/2 of a
    cylinder (or side plane), and every particle with centre z < a_i + 1.2 <a>, becomes a fixed
    wall sphere (dynamic=False); bottom particles straddling the split (|r - R_s| < a_i) are moved
    radially to their side of R_s until they touch it, mobile particles they would overlap are
    dropped; bottom particles within 3 a_max of R_s with centres above 1.2 <a> + a_min stay mobile
    (removed if they reach below z = 1.2 <a>) and the smooth floor moves up to z = 1.2 <a>
    (split_bottom.shear_floor_height); the N lowest
    remaining particles stay mobile, the surplus above is removed ->
    kc and the nominal damping are switched on for the existing contacts (their DeltMax history
    is kept) -> shear until t_end with the outer wall spheres and the smooth outer cylinder
    rotating (RotationEngine), averaging with our ToroidalAverager (NumPy host) every
    avg_interval in [t_avg_start, t_end].

Differences to our engine (see scenarios/yade/README.md)
    * YADE has no periodic boundary in phi. Default (--phi-boundary ring): the FULL ring is
      simulated (wedge 360 deg) with N x 360/Theta mobile particles, i.e. the same filling height
      and the same cell as the periodic wedge stands for; this costs 360/Theta times the particles.
      --phi-boundary walls: a sector closed by static rough side walls (one layer of fixed spheres
      cut from the packing at phi = 0 and phi = Theta, smooth facets behind); the rotating wall
      spheres continue as a ring outside the sector (K rotated copies) and are wrapped by
      -P = -(K+1) Theta past phi = Theta + margin. This is NOT a split-bottom flow: the side walls
      stop the azimuthal flux, the outer material is bulldozed against the wall at phi = Theta
      (a smoke run blew up: speeds of m/s, particles thrown out of the cell). Kept only to show it.
    * One damping G0 for the normal and the tangential direction (G0 = gamma_n; the tangential
      damping is then gamma_n, 4x ours); Coulomb limit mu |f_n| with the viscous force included
      (coulomb_reference "absolute"); no tangential viscosity while sliding.
    * Smooth walls (bottom plane, cylinder and side facets) are Luding contacts with a2 = 0: YADE
      gives them DeltPMax = 0, i.e. no plasticity and no adhesion (linear spring kp). They only
      back the rough layers. (In walls mode the smooth outer cylinder does not rotate.)

Run (YADE uses /usr/bin/python3; the threads are YADE's OpenMP threads, the script re-executes
yade with -j when --threads asks for another number)::

    yade -x -n scenarios/yade/split_bottom_yade.py --preset smoke --out results/yade_smoke
    yade -x -n scenarios/yade/split_bottom_yade.py --sign-check      # 2-sphere stress sign test

Outputs
    config.json (host "yade", key "yade_mapping"), packing.npz (the settled packing, for
    inspection), fields.npz + fields.vts, particles.npz, run_stats.json (host "yade"), log.txt.
    No checkpoints and no --resume.

Run time (YADE does ~0.3-0.9 M particle-steps/s on one thread): --preset smoke (a full ring of
1000 particles, 0.1 s of shear) is measured in scenarios/yade/README.md; the comparison cell of
that README (N = 3000 in the ring) 40 min; --preset smoke_ring (N = 9000) and the larger presets
take hours.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import time
from pathlib import Path


def _script_path() -> Path:
    """This file. Under 'yade script.py' __file__ is yade's own launcher; sys.argv[0] is us."""
    for cand in (sys.argv[0] if sys.argv else "", globals().get("__file__", "")):
        if cand and Path(cand).name == "split_bottom_yade.py":
            return Path(cand).resolve()
    return Path(__file__).resolve()


SCRIPT = _script_path()
HERE = SCRIPT.parent
ROOT = HERE.parents[1]
for p in (str(ROOT), str(ROOT / "scenarios")):
    if p not in sys.path:
        sys.path.insert(0, p)

import numpy as np  # noqa: E402

import split_bottom as sb  # noqa: E402

PROG = "split_bottom_yade.py"
REEXEC_ENV = "SPLIT_BOTTOM_YADE_REEXEC"
GRAVITY = 9.81
#: Collision masks: mobile spheres 3 (bits 1, 2), every wall body 6 (bits 2, 4); the collider's
#: avoidSelfInteractionMask 4 skips wall-wall pairs (same mask sharing bit 4), mobile-wall pairs
#: share bit 2 and collide.
MOBILE_MASK, WALL_MASK, AVOID_MASK = 3, 6, 4
#: Body kinds (our convention, particles.npz) plus 3 for the smooth facets/plane.
MOBILE, STATIC, ROTATING, SMOOTH = 0, 1, 2, 3
#: Flags of split_bottom.py that have no meaning here.
#: normal_model and the non-contact adhesion: our engine's contact parts, not YADE's LudingMat.
NOT_HERE = (
    "checkpoint_interval",
    "vtk_interval",
    "coulomb_reference",
    "normal_model",
    "noncontact_adhesion",
    "noncontact_range",
)
#: This host's presets: name -> (preset of split_bottom.py, overrides). "smoke" is a small full
#: ring (R = 5/15/25 mm, N = 1000) that finishes in well under a minute here, for tests and a first
#: look; "smoke_ring" is split_bottom.py's smoke wedge as the full ring it stands for (N = 9000).
#: quick, reduced and paper are split_bottom.py's, as full rings.
YADE_PRESETS = {
    "smoke": (
        "smoke",
        dict(
            wedge=360.0,
            r_inner=0.005,
            r_split=0.015,
            r_outer=0.025,
            n_particles=1000,
            settle_max_time=0.15,
            dt=2e-5,
            t_end=0.1,
            t_avg_start=0.04,
            avg_interval=0.01,
        ),
    ),
    "smoke_ring": ("smoke", {}),
    "quick": ("quick", {}),
    "reduced": ("reduced", {}),
    "paper": ("paper", {}),
}


class ConfigError(ValueError):
    pass


# ------------------------------------------------------------------------------------------------
# Command line
# ------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="Split-bottom ring shear cell in real YADE (LudingMat), same presets and "
        "run-directory format as scenarios/split_bottom.py. Run as "
        "'yade -x -n scenarios/yade/split_bottom_yade.py ARGS'.",
    )
    ap.add_argument(
        "--preset",
        default="quick",
        help="smoke (a 1000-particle ring, < 1 min) | smoke_ring (split_bottom.py's smoke as the "
        "full ring, N = 9000) | quick | reduced | paper (full rings; default quick)",
    )
    ap.add_argument("--out", default=None, help="run directory (default results/yade_<preset>_kc<ratio>)")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    ap.add_argument(
        "--phi-boundary",
        choices=("ring", "walls"),
        default="ring",
        help="ring (default): YADE has no periodic wedge, simulate the full ring with "
        "N x 360/wedge mobile particles (same filling height); walls: a sector closed "
        "by static rough side walls (blocks the azimuthal flow: not a split-bottom "
        "flow, see scenarios/yade/README.md)",
    )
    ap.add_argument(
        "--sign-check",
        action="store_true",
        help="only run the 2-sphere stress sign test (prints JSON, exit 0 if p > 0)",
    )
    for name, unit, typ, rng, doc in sb.PARAMETERS:
        if name in NOT_HERE:
            continue
        default_txt = ", ".join(f"{k}: {preset_values(k)[name]}" for k in YADE_PRESETS)
        ap.add_argument(
            "--" + name.replace("_", "-"),
            dest=name,
            type=str,
            default=None,
            help=f"{doc} [{unit or '-'}], {sb._describe(sb.PARAM[name])}; presets: {default_txt}".replace("%", "%%"),
        )  # argparse %-formats help strings
    ap.set_defaults(**{k: None for k in NOT_HERE})
    return ap


def preset_values(name: str) -> dict:
    base, over = YADE_PRESETS[name]
    return dict(sb.PRESETS[base], **over)


def resolve(ns) -> dict:
    if ns.preset not in YADE_PRESETS:
        raise ConfigError(f"preset = {ns.preset!r} is invalid: must be one of {', '.join(YADE_PRESETS)}")
    base, over = YADE_PRESETS[ns.preset]
    cfg = sb.resolve(base, dict(over, **sb.parse_overrides(ns)))
    cfg["preset"] = ns.preset
    cfg["coulomb_reference"] = "absolute"  # YADE: mu |f_n|
    cfg["phi_boundary"] = ns.phi_boundary
    cfg["requested_wedge"] = cfg["wedge"]
    cfg["requested_n_particles"] = cfg["n_particles"]
    if ns.phi_boundary == "ring" and cfg["wedge"] < 360:
        # The cell the periodic wedge stands for: the full ring, the same particles per wedge.
        cfg["n_particles"] = int(round(cfg["n_particles"] * 360.0 / cfg["wedge"]))
        cfg["wedge"] = 360.0
        sb.validate(cfg)
    if not cfg["k1"] < cfg["kp"]:
        raise ConfigError(f"k1 = {cfg['k1']} is invalid for YADE: LudingMat needs k1 < kp = {cfg['kp']}")
    if cfg["wedge"] < 360:
        K, P, margin = ring_period(cfg)
        if P > 2 * math.pi + 1e-12:
            raise ConfigError(
                f"wedge = {cfg['wedge']} deg is invalid for YADE: the rotating ring needs "
                f"{K + 1} x {cfg['wedge']} deg > 360 deg; use a wedge <= "
                f"{math.degrees(math.pi - margin):.0f} deg or 360"
            )
    return cfg


THREADS_ENV = "SPLIT_BOTTOM_YADE_THREADS"  # the team size chosen before the re-execution, and why


def threads_wanted(cfg) -> tuple[int, str]:
    """YADE's OpenMP team size and the reason. --threads N: N. threads = 0 (the default): the cores
    that the 1-minute load average leaves free, at least 1: YADE fixes its team at start, and a team
    larger than the free cores waits at every barrier for a descheduled thread and runs many times
    slower than one thread (bench/results/contention.md shows it for our engine)."""
    n = int(cfg["threads"])
    if n > 0:
        return n, f"--threads {n}"
    if os.environ.get(THREADS_ENV):
        want, _, why = os.environ[THREADS_ENV].partition(" ")
        return int(want), why
    cores = os.cpu_count() or 1
    busy = os.getloadavg()[0]
    want = max(1, min(cores, int(cores - busy + 0.5)))
    return want, (
        f"threads = 0: {want} of {cores} cores (1-minute load average {busy:.2f} before the start; "
        "give --threads N to choose)"
    )


def O_num_threads() -> int:
    from yade import O

    return int(O.numThreads)


def maybe_reexec(cfg, argv) -> None:
    """YADE fixes its OpenMP threads at start (-j): start again with the wanted number."""
    from yade import O

    want, why = threads_wanted(cfg)
    os.environ[THREADS_ENV] = f"{want} {why}"
    if O.numThreads == want or os.environ.get(REEXEC_ENV):
        return
    yade = shutil.which("yade") or "/usr/bin/yade"
    os.environ[REEXEC_ENV] = "1"
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(yade, [yade, "-j", str(want), "-x", "-n", str(SCRIPT)] + list(argv))


# ------------------------------------------------------------------------------------------------
# Geometry helpers
# ------------------------------------------------------------------------------------------------
def ring_period(cfg):
    """(K, P, margin): K rotated copies of the sector's rotating wall spheres make a ring of
    period P = (K+1) Theta; a sphere past Theta + margin is wrapped by -P, to Theta + margin - P
    <= -margin, behind the side wall at phi = 0. margin: 4 largest radii of arc at R_s."""
    theta = math.radians(cfg["wedge"])
    a_max = cfg["mean_radius"] * (1 + cfg["polydispersity"])
    margin = 4 * a_max / cfg["r_split"]
    K = max(1, int(math.ceil(2 * margin / theta - 1e-12)))
    return K, (K + 1) * theta, margin


def rotz(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    out = points.copy()
    out[:, 0] = c * points[:, 0] - s * points[:, 1]
    out[:, 1] = s * points[:, 0] + c * points[:, 1]
    return out


def facet_mesh_cylinder(R, phi0, phi1, z0, z1, edge, nz=None):
    """Triangles of a cylinder r = R, phi in [phi0, phi1], z in [z0, z1]: segments of arc <= edge,
    nz rows (default: rows of height <= 2 edge)."""
    nphi = max(1, int(math.ceil(R * (phi1 - phi0) / edge)))
    nz = nz or max(1, int(math.ceil((z1 - z0) / (2 * edge))))
    phis = np.linspace(phi0, phi1, nphi + 1)
    zs = np.linspace(z0, z1, nz + 1)
    tris = []
    for i in range(nphi):
        for k in range(nz):
            p = [
                (R * math.cos(phis[i + di]), R * math.sin(phis[i + di]), zs[k + dk])
                for di, dk in ((0, 0), (1, 0), (1, 1), (0, 1))
            ]
            tris += [(p[0], p[1], p[2]), (p[0], p[2], p[3])]
    return tris


def facet_mesh_plane(phi, r0, r1, z0, z1, edge):
    """Triangles of the half plane at azimuth phi, r in [r0, r1], z in [z0, z1]."""
    nr = max(1, int(math.ceil((r1 - r0) / (2 * edge))))
    nz = max(1, int(math.ceil((z1 - z0) / (2 * edge))))
    rs, zs = np.linspace(r0, r1, nr + 1), np.linspace(z0, z1, nz + 1)
    c, s = math.cos(phi), math.sin(phi)
    tris = []
    for i in range(nr):
        for k in range(nz):
            p = [(rs[i + di] * c, rs[i + di] * s, zs[k + dk]) for di, dk in ((0, 0), (1, 0), (1, 1), (0, 1))]
            tris += [(p[0], p[1], p[2]), (p[0], p[2], p[3])]
    return tris


# ------------------------------------------------------------------------------------------------
# YADE scene
# ------------------------------------------------------------------------------------------------
def yade_mapping(cfg, kc_ratio):
    """Our parameters -> YADE's LudingMat (identical materials: the Ip2 harmonic mean of two
    equal values is the value itself, so material values are the pair values)."""
    return dict(
        material="LudingMat",
        ip2="Ip2_LudingMat_LudingMat_LudingPhys",
        law2="Law2_ScGeom_LudingPhys_Basic",
        k1=cfg["k1"],
        kp=cfg["kp"],
        kc=kc_ratio * cfg["kp"],
        ks=cfg["kt"],
        PhiF=cfg["phi_f"],
        G0=cfg["gamma_n"],
        frictionAngle=math.atan(cfg["friction"]),
        density=cfg["density"],
        settling=dict(kc=0.0, G0=10 * cfg["gamma_n"], newton_damping=0.2),
        notes=[
            "k1 = loading_stiffness, kp = unloading_stiffness_max, kc = kc_ratio*kp, ks = kt, "
            "PhiF = phi_f; YADE mixes two materials with 2 ab/(a+b), identical for equal materials",
            "G0 = gamma_n damps the normal AND the tangential relative velocity (ours: gamma_t = "
            f"{cfg['gamma_t']} kg/s tangentially); no tangential damping while sliding",
            "Coulomb limit mu*|f_n| with f_n including the viscous force (our 'absolute' reference; "
            "ours by default: mu*max(0, f_n + kc delta), 'shifted')",
            "frictionAngle = atan(mu); static = dynamic friction",
            "YADE evaluates k2 with DeltMax of the previous step (one-step lag, see law_probe_yade.py)",
            "smooth walls (plane, facets): a2 = 0 gives DeltPMax = 0: no plasticity, no adhesion, " "linear spring kp",
            "no rolling or torsion resistance (none in the paper either)",
        ],
    )


class YadeCell:
    """The YADE scene of one run and our bookkeeping of its bodies."""

    def __init__(self, cfg, log):
        from yade import O

        self.O, self.cfg, self.log = O, cfg, log
        self.theta = math.radians(cfg["wedge"])
        self.sector = cfg["wedge"] < 360
        self.K, self.P, self.margin = ring_period(cfg) if self.sector else (0, 2 * math.pi, 0.0)
        self.kind = {}  # body id -> kind
        self.rot_ids = []
        self.t0_iter = 0
        self.t0_time = 0.0

    # -- building -------------------------------------------------------------------------------
    def material(self, kc, G0):
        from yade.wrapper import LudingMat

        cfg = self.cfg
        return LudingMat(
            k1=cfg["k1"],
            kp=cfg["kp"],
            kc=kc,
            PhiF=cfg["phi_f"],
            G0=G0,
            ks=cfg["kt"],
            frictionAngle=math.atan(cfg["friction"]),
            density=cfg["density"],
            label="luding",
        )

    def build_settling(self, pos, rad):
        from yade import utils
        from yade.wrapper import (
            Bo1_Facet_Aabb,
            Bo1_Sphere_Aabb,
            Bo1_Wall_Aabb,
            ForceResetter,
            Ig2_Facet_Sphere_ScGeom,
            Ig2_Sphere_Sphere_ScGeom,
            Ig2_Wall_Sphere_ScGeom,
            InsertionSortCollider,
            InteractionLoop,
            Ip2_LudingMat_LudingMat_LudingPhys,
            Law2_ScGeom_LudingPhys_Basic,
            NewtonIntegrator,
        )

        O, cfg = self.O, self.cfg
        O.reset()
        self.mat = O.materials.append(self.material(0.0, 10 * cfg["gamma_n"]))
        a = cfg["mean_radius"]
        z_top = float(np.max(pos[:, 2]) + 3 * a)
        edge = 2 * a
        phi0, phi1 = (0.0, self.theta) if self.sector else (0.0, 2 * math.pi)
        # Cylinders: one facet pair per segment of arc 2<a> over the full height (the chords bulge
        # inwards by (2<a>)^2 / 8R, 0.016 <a> at R = 35 mm).
        inner = facet_mesh_cylinder(cfg["r_inner"], phi0, phi1, 0.0, z_top, edge, nz=1)
        outer = facet_mesh_cylinder(cfg["r_outer"], phi0, phi1, 0.0, z_top, edge, nz=1)
        sides = []
        if self.sector:  # small facets: a large slanted one would pair with every sphere
            sides += facet_mesh_plane(0.0, cfg["r_inner"], cfg["r_outer"], 0.0, z_top, edge)
            sides += facet_mesh_plane(self.theta, cfg["r_inner"], cfg["r_outer"], 0.0, z_top, edge)
        self.floor_id = O.bodies.append(utils.wall(0.0, axis=2, sense=0, material=self.mat, mask=WALL_MASK))
        self.kind[self.floor_id] = SMOOTH
        self.outer_facet_ids = []
        for group, tris in (("inner", inner), ("outer", outer), ("sides", sides)):
            for t in tris:
                i = O.bodies.append(utils.facet(t, material=self.mat, mask=WALL_MASK))
                self.kind[i] = SMOOTH
                if group == "outer":
                    self.outer_facet_ids.append(i)
        self.n_smooth = 1 + len(inner) + len(outer) + len(sides)
        ids = O.bodies.append(
            [
                utils.sphere(tuple(map(float, p)), float(r), material=self.mat, mask=MOBILE_MASK)
                for p, r in zip(pos, rad)
            ]
        )
        for i in ids:
            self.kind[i] = MOBILE
        self.collider = InsertionSortCollider(
            [Bo1_Sphere_Aabb(), Bo1_Facet_Aabb(), Bo1_Wall_Aabb()], avoidSelfInteractionMask=AVOID_MASK
        )
        self.newton = NewtonIntegrator(damping=0.2, gravity=(0, 0, -GRAVITY))
        self.loop = InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
            [Ip2_LudingMat_LudingMat_LudingPhys()],
            [Law2_ScGeom_LudingPhys_Basic()],
        )
        O.engines = [ForceResetter(), self.collider, self.loop, self.newton]
        self.z_top = z_top

    # -- state ------------------------------------------------------------------------------------
    def sphere_ids(self, kinds=(MOBILE, STATIC, ROTATING)):
        return [i for i, k in self.kind.items() if k in kinds]

    def arrays(self, ids):
        O = self.O
        n = len(ids)
        pos, vel, ang = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        rad, mass = np.empty(n), np.empty(n)
        for q, i in enumerate(ids):
            b = O.bodies[int(i)]
            s = b.state
            pos[q] = tuple(s.pos)
            vel[q] = tuple(s.vel)
            ang[q] = tuple(s.angVel)
            rad[q] = b.shape.radius
            mass[q] = s.mass
        return pos, vel, ang, rad, mass

    def kinetic_energy(self):
        ke = 0.0
        for i in self.sphere_ids((MOBILE,)):
            s = self.O.bodies[i].state
            ke += 0.5 * s.mass * s.vel.squaredNorm() + 0.5 * s.inertia[0] * s.angVel.squaredNorm()
        return ke

    def elastic_energy(self):
        """f_hys^2 / (2 k2) + |F_s|^2 / (2 ks) per contact (our definition); f_hys from YADE's
        branch state (DeltNull, k2, k1, kc)."""
        e = 0.0
        for i in self.O.interactions:
            if not i.isReal:
                continue
            ph, d = i.phys, i.geom.penetrationDepth
            k2 = ph.k2
            if not (k2 > 0) or not math.isfinite(ph.DeltNull):
                continue
            f = min(max(k2 * (d - ph.DeltNull), -ph.kc * d), ph.k1 * d) if d < ph.DeltPMax else k2 * (d - ph.DeltNull)
            e += 0.5 * f * f / k2
            if ph.ks > 0:
                e += 0.5 * ph.shearForce.squaredNorm() / ph.ks
        return e

    # -- settling -------------------------------------------------------------------------------
    def settle(self, dt_settle):
        O, cfg = self.O, self.cfg
        O.dt = dt_settle
        chunk = max(1, int(round(0.01 / dt_settle)))
        ratio = math.inf
        t0 = last_line = time.time()
        while O.time < cfg["settle_max_time"]:
            O.run(chunk, True)
            ekin, eel = self.kinetic_energy(), self.elastic_energy()
            ratio = ekin / eel if eel > 0 else math.inf
            if O.time > 0.1 and ratio < cfg["settle_ratio"]:
                break
            now = time.time()
            if now - last_line >= sb.PROGRESS_SECONDS:
                last_line = now
                left = (cfg["settle_max_time"] - O.time) / max(O.time / (now - t0), 1e-30)
                getattr(self.log, "progress", self.log)(
                    f"settling: t = {O.time:.3g} s of at most {cfg['settle_max_time']:g} s, E_kin/E_el = {ratio:.3g} "
                    f"(done below {cfg['settle_ratio']:g}), wall {now - t0:.0f} s | ETA settling <= {left:.0f} s"
                )
        self.log(f"settled: t = {O.time:.3f} s, E_kin/E_el = {ratio:.3g}, wall {time.time() - t0:.1f} s")
        return ratio, time.time() - t0

    def cut_mold(self, n_mobile):
        """The rough walls from the settled packing (splitbottom.walls.cut_rough_walls, the rules of our
        host, plus the side planes), surplus removed from the top; returns layer geometry."""
        O, cfg = self.O, self.cfg
        a = cfg["mean_radius"]
        ids = np.array(self.sphere_ids((MOBILE,)))
        P, _, _, R, _ = self.arrays(ids)
        r = np.hypot(P[:, 0], P[:, 1])
        reach = R + 0.5 * a
        if self.sector:
            phi = np.arctan2(P[:, 1], P[:, 0])
            side = (r * np.sin(phi) < reach) | (r * np.sin(self.theta - phi) < reach)
        else:
            side = np.zeros(len(ids), bool)
        # The rules of our host (splitbottom/walls.py) plus the side planes: the bottom particles
        # straddling the split are moved off it (in P), high bottom particles at the split stay mobile.
        cut = sb.cut_rough_walls(P, R, cfg, n_mobile, side=side)
        wall, rotating, straddle, clash, keep = (cut[k] for k in ("wall", "rotating", "straddle", "clash", "keep"))
        for q in np.flatnonzero(straddle):
            O.bodies[int(ids[q])].state.pos = tuple(map(float, P[q]))
        # The smooth floor is raised to z_f = 1.2 <a> for the shear run (split_bottom.shear_floor_height:
        # a mobile particle on the floor at the split is always above the wall particles it touches,
        # so it is squeezed out).
        floor = O.bodies[self.floor_id]
        floor.state.pos = (0.0, 0.0, sb.shear_floor_height(cfg))
        floor.state.refPos = floor.state.pos
        for q in np.flatnonzero(~keep):
            O.bodies.erase(int(ids[q]))
            del self.kind[int(ids[q])]
        for q in np.flatnonzero(wall):
            i = int(ids[q])
            b = O.bodies[i]
            b.dynamic = False
            b.mask = WALL_MASK
            b.state.vel = (0, 0, 0)
            b.state.angVel = (0, 0, 0)
            self.kind[i] = ROTATING if rotating[q] else STATIC
        for i in self.sphere_ids((MOBILE,)):
            b = O.bodies[i]
            b.state.vel = (0, 0, 0)  # start the shear from rest
            b.state.angVel = (0, 0, 0)
        # wall-wall contacts carry no physics (and the collider makes no new ones)
        gone = [
            (i.id1, i.id2)
            for i in O.interactions
            if self.kind.get(i.id1, SMOOTH) != MOBILE and self.kind.get(i.id2, SMOOTH) != MOBILE
        ]
        for i1, i2 in gone:
            O.interactions.erase(i1, i2)
        self.collider.doSort = True  # the moved straddlers: fresh bounds and a full sort next step
        geo = dict(bottom_layer_height=cut["bottom_layer_height"], wall_layer_thickness=cut["wall_layer_thickness"])
        geo["n_side_wall"] = int((keep & side & ~cut["cylinder"] & ~(P[:, 2] < R + 1.2 * a)).sum())
        geo["n_moved_straddle"] = int(straddle.sum())
        geo["n_dropped_clash"] = int((clash & ~wall).sum())
        return geo

    def add_ring_copies(self):
        """K copies of the sector's rotating wall spheres at -k Theta: the ring that feeds the
        sector while the outer parts turn."""
        from yade import utils

        O = self.O
        src = [i for i, k in self.kind.items() if k == ROTATING]
        if not self.sector or not src:
            return 0
        P, _, _, R, _ = self.arrays(src)
        n = 0
        for k in range(1, self.K + 1):
            Q = rotz(P, -k * self.theta)
            new = O.bodies.append(
                [
                    utils.sphere(tuple(map(float, p)), float(r), material=self.mat, fixed=True, mask=WALL_MASK)
                    for p, r in zip(Q, R)
                ]
            )
            for i in new:
                self.kind[i] = ROTATING
            n += len(new)
        return n

    def start_shear(self, kc, dt):
        """Nominal law (kc on, G0 = gamma_n) for the material and every existing contact, the
        rotation engine, Newton without damping."""
        from yade.wrapper import RotationEngine

        O, cfg = self.O, self.cfg
        mat = O.materials[self.mat]
        mat.kc = kc
        mat.G0 = cfg["gamma_n"]
        for i in O.interactions:
            if i.isReal:
                i.phys.kc = kc
                i.phys.G0 = cfg["gamma_n"]
        omega = sb.omega_drive(cfg)
        self.rot_ids = sorted(i for i, k in self.kind.items() if k == ROTATING)
        # Full ring: the smooth outer cylinder turns too (as ours); in a sector it stays.
        moving = self.rot_ids + ([] if self.sector else list(self.outer_facet_ids))
        for i in moving:  # prescribed motion from the first step on
            s = O.bodies[i].state
            s.vel = (-omega * s.pos[1], omega * s.pos[0], 0.0)
            s.angVel = (0, 0, omega)
        self.rotation = RotationEngine(
            ids=moving,
            angularVelocity=omega,
            rotationAxis=(0, 0, 1),
            rotateAroundZero=True,
            zeroPoint=(0, 0, 0),
            label="outer_rotation",
        )
        self.newton.damping = 0.0
        O.engines = O.engines[:3] + [self.rotation, self.newton]
        O.dt = dt
        self.t0_iter, self.t0_time = O.iter, O.time

    def wrap_ring(self):
        """Rotating spheres past Theta + margin jump back by -P (behind the phi = 0 side wall)."""
        if not self.sector or self.P > 2 * math.pi - 1e-9:  # a full ring needs no wrapping
            return 0
        O, n = self.O, 0
        lim = self.theta + self.margin
        lo = lim - self.P
        c, s = math.cos(-self.P), math.sin(-self.P)
        for i in self.rot_ids:
            st = O.bodies[i].state
            x, y, z = st.pos
            phi = lo + (math.atan2(y, x) - lo) % (2 * math.pi)  # in [lo, lo + 2 pi)
            if phi > lim:
                st.pos = (c * x - s * y, s * x + c * y, z)
                n += 1
        return n

    def facet_radius_error(self, ids, R):
        """Largest |r - R| of the facet vertices (global): the rotating smooth cylinder stays put."""
        err = 0.0
        for i in ids:
            b = self.O.bodies[i]
            for v in b.shape.vertices:
                g = b.state.pos + b.state.ori * v
                err = max(err, abs(math.hypot(g[0], g[1]) - R))
        return err

    @property
    def step(self):
        return self.O.iter - self.t0_iter

    @property
    def time(self):
        return self.O.time - self.t0_time

    # -- snapshot for the averager ----------------------------------------------------------------
    def snapshot(self):
        """Particle arrays (mobile spheres) and the contact dict of every contact with a mobile
        sphere, in our convention: i mobile, normal from j to i, force on i, partner kind."""
        O = self.O
        ids = self.sphere_ids((MOBILE,))
        pos, vel, ang, rad, mass = self.arrays(ids)
        where = {i: q for q, i in enumerate(ids)}
        ci, cj, pi_, pj, pt, nn, ff, partner = [], [], [], [], [], [], [], []
        for I in O.interactions:
            if not I.isReal:
                continue
            i1, i2 = I.id1, I.id2
            k1, k2 = self.kind.get(i1, SMOOTH), self.kind.get(i2, SMOOTH)
            if k1 != MOBILE and k2 != MOBILE:
                continue
            f = I.phys.normalForce + I.phys.shearForce  # force on id2; id1 gets -f (Law2 addForce)
            n12 = I.geom.normal  # from id1 to id2
            if k1 == MOBILE:
                i, j, kj, fi, nji = i1, i2, k2, -f, -n12
            else:
                i, j, kj, fi, nji = i2, i1, k1, f, n12
            ci.append(i)
            cj.append(j)
            pi_.append(pos[where[i]])
            pj.append(pos[where[j]] if kj == MOBILE else tuple(O.bodies[j].state.pos))
            pt.append(tuple(I.geom.contactPoint))
            nn.append(tuple(nji))
            ff.append(tuple(fi))
            partner.append(0 if kj == MOBILE else 2 if kj == SMOOTH else 1)
        m = len(ci)
        v3 = lambda L: np.asarray(L, float).reshape(m, 3)  # noqa: E731
        contacts = dict(
            id_i=np.asarray(ci, np.int64),
            id_j=np.asarray(cj, np.int64),
            position_i=v3(pi_),
            position_j=v3(pj),
            point=v3(pt),
            normal=v3(nn),
            force=v3(ff),
            partner=np.asarray(partner, np.int64),
        )
        return dict(
            position=pos,
            velocity=vel,
            radius=rad,
            mass=mass,
            kind=np.zeros(len(ids), np.int64),
            ids=np.asarray(ids, np.int64),
            angular_velocity=ang,
            contacts=contacts,
        )


# ------------------------------------------------------------------------------------------------
# The run
# ------------------------------------------------------------------------------------------------
def insertion_count(cfg):
    """Mobile N and the number to insert: ours (split_bottom.prepare_packing) plus the side walls."""
    n_mobile = cfg["n_particles"] if cfg["fill_height"] <= 0 else sb.n_from_height(cfg)
    a = cfg["mean_radius"]
    theta = math.radians(cfg["wedge"])
    h_est = n_mobile * sb.mean_particle_volume(cfg) / (0.6 * sb.wedge_area(cfg))
    wall_area = sb.wedge_area(cfg) + theta * (cfg["r_inner"] + cfg["r_outer"]) * 1.4 * h_est
    if cfg["wedge"] < 360:
        wall_area += 2 * (cfg["r_outer"] - cfg["r_inner"]) * 1.4 * h_est
    n_wall_est = int(wall_area / (math.pi * a * a) * 0.9)
    return n_mobile, int(1.25 * (n_mobile + n_wall_est)) + 50


def run(cfg, out: Path, log, quiet):
    import yade_ext as ye
    from yade import O

    kc = cfg["kc_ratio"] * cfg["kp"]
    cell = YadeCell(cfg, log)
    rng = np.random.default_rng(cfg["seed"])
    n_mobile, n_total = insertion_count(cfg)
    pos, rad = sb.insert_particles(cfg, n_total, rng)
    if cfg["phi_boundary"] == "ring" and cfg["requested_wedge"] < 360:
        log(
            f"YADE has no periodic wedge: the full ring with N = {cfg['n_particles']} mobile particles "
            f"(= {cfg['requested_n_particles']} x 360/{cfg['requested_wedge']:g}, the same filling height)"
        )
    elif cell.sector:
        log(
            "WARNING: --phi-boundary walls: the side walls block the azimuthal flow; this is not a "
            "split-bottom flow (scenarios/yade/README.md)"
        )
    cell.build_settling(pos, rad)
    m_min = cfg["density"] * 4.0 / 3.0 * math.pi * float(rad.min()) ** 3
    t_c = math.pi / math.sqrt(cfg["kp"] / (0.5 * m_min))  # our critical_dt rule (lightest pair)
    dt = cfg["dt"] if cfg["dt"] > 0 else t_c / 50
    dt_settle = min(5 * dt, t_c / 10)
    log(
        f"YADE {O.numThreads} thread(s); settling {n_total} particles (N = {n_mobile} mobile wanted), "
        f"{cell.n_smooth} smooth wall bodies, dt = {dt_settle:.3g} s"
    )
    cell.settle(dt_settle)
    geo = cell.cut_mold(n_mobile)
    n_copies = cell.add_ring_copies()
    ids = cell.sphere_ids()
    P, _, _, R, _ = cell.arrays(ids)
    kinds = np.array([cell.kind[i] for i in ids], np.uint8)
    mob = kinds == MOBILE
    H = sb.surface_height(P[mob], R[mob], cfg)
    counts = dict(
        mobile=int(mob.sum()),
        static_wall=int((kinds == STATIC).sum()),
        rotating_wall=int((kinds == ROTATING).sum()),
        rotating_ring_copies=n_copies,
        side_wall=geo["n_side_wall"],
    )
    log(
        f"packing: {counts}, fill height H = {H * 1e3:.2f} mm; rough layers: bottom up to z = "
        f"{geo['bottom_layer_height'] * 1e3:.2f} mm, cylinders {geo['wall_layer_thickness'] * 1e3:.2f} mm; "
        f"{geo['n_moved_straddle']} bottom particles moved off the split, {geo['n_dropped_clash']} mobile dropped"
    )
    sb.atomic_npz(
        out / "packing.npz",
        dict(
            id=np.asarray(ids),
            position=P,
            radius=R,
            kind=kinds,
            fill_height=np.array(H),
            **{k: np.array(v) for k, v in geo.items()},
        ),
    )

    cell.start_shear(kc, dt)
    every = max(1, int(round(cfg["avg_interval"] / dt)))
    averager = sb.make_averager(ye, cfg, every, H)
    omega = sb.omega_drive(cfg)
    wrap_every = max(1, int(cell.margin / (4 * omega * dt))) if cell.sector else 10**12
    n_end = int(round(cfg["t_end"] / dt))
    n_avg_start = int(round(cfg["t_avg_start"] / dt))
    report_every = max(every, int(round(max(cfg["t_end"] / 10, cfg["avg_interval"]) / dt)))
    cfg_json = sb.run_config_json(
        cfg,
        cfg["kc_ratio"],
        dict(
            host="yade",
            averaging=sb.averaging_meta(cfg, averager),
            fill_height_settled=H,
            wall_layer_thickness=geo["wall_layer_thickness"],
            bottom_layer_height=geo["bottom_layer_height"],
        ),
    )
    mp = yade_mapping(cfg, cfg["kc_ratio"])
    cfg_json["material"].update(normal_viscosity=mp["G0"], tangential_viscosity=mp["G0"], coulomb_reference="absolute")
    cfg_json["yade_mapping"] = mp
    cfg_json["yade_version"] = yade_version()
    cfg_json["geometry"].update(
        periodic=False,
        side_walls=(
            "static rough side walls (fixed spheres within a_i + <a>/2 of the planes phi = 0 and "
            "phi = Theta, cut from the settled packing) + smooth facets; blocks the azimuthal flow"
            if cell.sector
            else "none: the full ring"
        ),
        ring_copies=int(cell.K),
        ring_period_deg=math.degrees(cell.P),
        ring_margin_deg=math.degrees(cell.margin),
        smooth_outer_cylinder=(
            "static (ours rotates with the outer parts)" if cell.sector else "rotates with the outer parts (as ours)"
        ),
        n_side_wall=geo["n_side_wall"],
        phi_boundary=cfg["phi_boundary"],
        requested_wedge_deg=cfg["requested_wedge"],
        requested_n_particles=cfg["requested_n_particles"],
    )
    cfg_json["dt_settle"] = dt_settle
    sb.atomic_json(out / "config.json", cfg_json)
    log(
        f"shear run kc/kp = {cfg['kc_ratio']} into {out}: {len(ids)} spheres, dt = {dt:g} s, {n_end} steps, "
        f"snapshot every {every} steps, ring wrap check every {wrap_every} steps"
    )

    # Unwrapped phi of the mobile spheres over the averaging window (the full ring crosses the
    # atan2 cut at phi = pi): increments per chunk (< 1 rad) wrapped into [-pi, pi).
    phi_last, phi_turned = None, None
    t_phi_start = 0.0
    wall = engine = snap_s = 0.0
    n_wrapped = 0
    step_first = cell.step
    while cell.step < n_end:
        s = cell.step
        nxt = min(n_end, (s // every + 1) * every, (s // wrap_every + 1) * wrap_every)
        if s < n_avg_start < nxt:
            nxt = n_avg_start
        t0 = time.time()
        O.run(nxt - s, True)
        t1 = time.time()
        engine += t1 - t0
        s = cell.step
        if s % wrap_every == 0:
            n_wrapped += cell.wrap_ring()
        if phi_last is not None:
            for i, last in phi_last.items():
                p = O.bodies[i].state.pos
                now = math.atan2(p[1], p[0])
                phi_turned[i] += (now - last + math.pi) % (2 * math.pi) - math.pi
                phi_last[i] = now
        if s == n_avg_start:
            phi_last = {
                i: math.atan2(O.bodies[i].state.pos[1], O.bodies[i].state.pos[0]) for i in cell.sphere_ids((MOBILE,))
            }
            phi_turned = dict.fromkeys(phi_last, 0.0)
            t_phi_start = cell.time
        if s % every == 0 and n_avg_start <= s <= n_end:
            t2 = time.time()
            snap = cell.snapshot()
            averager.accumulate_arrays(
                snap["position"],
                snap["velocity"],
                snap["radius"],
                snap["mass"],
                s * dt,
                kind=snap["kind"],
                ids=snap["ids"],
                angular_velocity=snap["angular_velocity"],
                contacts=snap["contacts"],
                threads=O.numThreads,
            )
            snap_s += time.time() - t2
        wall += time.time() - t0
        if not quiet and (s % report_every == 0 or s == n_end):
            eta = (n_end - s) * wall / max(s - step_first, 1)
            log(
                f"shear: t = {cell.time:.4g} s (step {s}/{n_end}, {100 * s / n_end:.1f} %), wall {wall:.1f} s, "
                f"ETA shear {eta:.0f} s, snapshots {averager.n_snapshots}"
            )
        if not math.isfinite(sum(O.bodies[i].state.pos[2] for i in cell.sphere_ids((MOBILE,))[:50])):
            raise RuntimeError(f"non-finite positions at t = {cell.time:.4g} s")

    # -- outputs ----------------------------------------------------------------------------------
    if averager.n_snapshots > 0:
        fields = averager.fields()
        sb.atomic_npz(out / "fields.npz", {k: np.asarray(v) for k, v in fields.items()})
        averager.write_vts(str(out / "fields.vts"))
    ids = cell.sphere_ids()
    P, V, W, R, M = cell.arrays(ids)
    kinds = np.array([cell.kind[i] for i in ids], np.uint8)
    r = np.hypot(P[:, 0], P[:, 1])
    phi = np.arctan2(P[:, 1], P[:, 0])
    span = max(cell.time - t_phi_start, 1e-30)
    disp = np.where(kinds == ROTATING, r * omega, 0.0)
    if phi_turned is not None:
        for q, i in enumerate(ids):
            if kinds[q] == MOBILE:
                disp[q] = r[q] * phi_turned[i] / span
    sb.atomic_npz(
        out / "particles.npz",
        dict(
            id=np.asarray(ids, np.int64),
            position=P,
            velocity=V,
            angular_velocity=W,
            radius=R,
            mass=M,
            kind=kinds,
            displacement_per_second=disp,
        ),
    )
    mob = kinds == MOBILE
    H_end = sb.surface_height(P[mob], R[mob], cfg)
    n_all = len(ids)
    in_sector = (phi >= -1e-12) & (phi <= cell.theta + 1e-12) if cell.sector else np.ones(n_all, bool)
    stats = dict(
        host="yade",
        yade_version=yade_version(),
        n_particles=int(mob.sum()),
        n_wall_particles=int((~mob).sum()),
        n_wall_particles_in_sector=int((~mob & in_sector).sum()),
        n_smooth_bodies=cell.n_smooth,
        steps=int(cell.step),
        wall_time_s=wall,
        engine_seconds=dict(yade_run=engine, averaging=snap_s),
        particle_steps_per_s=n_all * cell.step / max(wall, 1e-9),
        mobile_particle_steps_per_s=int(mob.sum()) * cell.step / max(wall, 1e-9),
        threads=int(O.numThreads),
        fill_height=H_end,
        fill_height_settled=H,
        dt=dt,
        t_end=cell.time,
        n_snapshots=int(averager.n_snapshots),
        n_ring_wraps=int(n_wrapped),
        n_interactions=int(O.interactions.countReal()),
        outer_facet_radius_error=cell.facet_radius_error(cell.outer_facet_ids, cfg["r_outer"]),
    )
    sb.atomic_json(out / "run_stats.json", stats)
    log(
        f"done: {stats['steps']} steps, {wall:.1f} s, {stats['particle_steps_per_s']:.3g} particle-steps/s, "
        f"H = {H_end * 1e3:.2f} mm"
    )
    return stats


def yade_version():
    try:
        import yade.config

        return str(yade.config.version)
    except Exception:  # noqa: BLE001
        return "unknown"


# ------------------------------------------------------------------------------------------------
# Sign check: two overlapping spheres must give compressive (p > 0) stress
# ------------------------------------------------------------------------------------------------
def sign_check() -> dict:
    """Two spheres pressed together (one mobile, the partner mobile or a fixed wall sphere, as
    YADE's id1 or id2): two YADE steps, our snapshot conversion; then the averager's p at the
    contact must be > 0, f.n equal to k1 * overlap (loading branch, G0 = 0), our force on i equal
    to YADE's O.forces.f(i), and the normal must point from the contact point towards i."""
    import yade_ext as ye
    from yade import O, utils
    from yade.wrapper import (
        Bo1_Sphere_Aabb,
        ForceResetter,
        Ig2_Sphere_Sphere_ScGeom,
        InsertionSortCollider,
        InteractionLoop,
        Ip2_LudingMat_LudingMat_LudingPhys,
        Law2_ScGeom_LudingPhys_Basic,
        LudingMat,
        NewtonIntegrator,
    )

    cfg = dict(sb.PRESETS["smoke"])
    a, delta = 1e-3, 2e-5
    res = {}
    # (label, kind of body 0, kind of body 1): the mobile sphere as YADE's id1 and as its id2
    for label, k0, k1 in (
        ("mobile_pair", MOBILE, MOBILE),
        ("wall_particle_second", MOBILE, STATIC),
        ("wall_particle_first", STATIC, MOBILE),
    ):
        O.reset()
        mat = O.materials.append(
            LudingMat(
                k1=100.0, kp=500.0, kc=0.0, PhiF=0.05, G0=0.0, ks=20.0, frictionAngle=math.atan(0.5), density=2000.0
            )
        )
        c = np.array([0.04, 0.005, 0.01])
        n = np.array([0.6, 0.0, 0.8])
        p1, p2 = c - (a - delta / 2) * n, c + (a - delta / 2) * n
        O.bodies.append(utils.sphere(tuple(p1), a, material=mat, fixed=k0 != MOBILE))
        O.bodies.append(utils.sphere(tuple(p2), a, material=mat, fixed=k1 != MOBILE))
        O.engines = [
            ForceResetter(),
            InsertionSortCollider([Bo1_Sphere_Aabb()]),
            InteractionLoop(
                [Ig2_Sphere_Sphere_ScGeom()], [Ip2_LudingMat_LudingMat_LudingPhys()], [Law2_ScGeom_LudingPhys_Basic()]
            ),
            NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
        ]
        O.dt = 1e-12  # the spheres do not move
        O.step()
        O.step()
        cell = YadeCell.__new__(YadeCell)
        cell.O = O
        cell.kind = {0: k0, 1: k1}
        snap = cell.snapshot()
        cs = snap["contacts"]
        fi, ni = cs["force"][0], cs["normal"][0]
        fn = float(fi @ ni)
        i_mobile = int(cs["id_i"][0])
        # YADE's own force on the mobile body must equal our "force on i"
        f_yade = np.array(tuple(O.forces.f(i_mobile)))
        av = ye.ToroidalAverager(
            r_min=0.02,
            r_max=0.06,
            nr=41,
            z_min=0.0,
            z_max=0.02,
            nz=21,
            width=a,
            kernel="gauss",
            wedge=math.radians(cfg["wedge"]),
            t_start=0.0,
            t_end=1.0,
            every_steps=1,
        )
        av.accumulate_arrays(
            snap["position"],
            snap["velocity"],
            snap["radius"],
            snap["mass"],
            0.0,
            kind=snap["kind"],
            ids=snap["ids"],
            contacts=cs,
        )
        f = av.fields()
        rr, zz = np.asarray(f["r"]), np.asarray(f["z"])
        k = int(np.argmin(abs(rr - math.hypot(c[0], c[1]))))
        m = int(np.argmin(abs(zz - c[2])))
        p = float(np.asarray(f["p"])[k, m])
        overlap = O.interactions[0, 1].geom.penetrationDepth
        centre_i = np.asarray(cs["position_i"][0])
        res[label] = dict(
            partner=int(cs["partner"][0]),
            id_i=i_mobile,
            normal_force=fn,
            expected=100.0 * overlap,
            overlap=overlap,
            force_on_i=fi.tolist(),
            yade_force_on_i=f_yade.tolist(),
            normal_j_to_i=ni.tolist(),
            p_at_contact=p,
            ok=bool(
                p > 0
                and fn > 0
                and abs(fn - 100.0 * overlap) < 1e-9 * max(1.0, fn)
                and np.allclose(fi, f_yade, rtol=1e-9, atol=1e-15)
                and float(ni @ (centre_i - np.asarray(cs["point"][0]))) > 0
            ),
        )
    res["ok"] = all(v["ok"] for v in res.values() if isinstance(v, dict))
    return res


# ------------------------------------------------------------------------------------------------
def main(argv) -> int:
    ap = build_parser()
    ns = ap.parse_args(argv)
    if ns.sign_check:
        res = sign_check()
        print(json.dumps(res, indent=2))
        return 0 if res["ok"] else 1
    try:
        cfg = resolve(ns)
        maybe_reexec(cfg, argv)
        out = Path(ns.out) if ns.out else ROOT / "results" / f"yade_{ns.preset}_kc{cfg['kc_ratio']:g}"
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out {out} is invalid: exists and is not a directory")
        out.mkdir(parents=True, exist_ok=True)
        log = sb.make_logger(out / "log.txt", ns.quiet)
        log(f"[yade] threads: {O_num_threads()} ({threads_wanted(cfg)[1]})")
        run(cfg, out, lambda msg: log("[yade] " + msg), ns.quiet)
        return 0
    except (ConfigError, sb.ConfigError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"{PROG}: run stopped: {e}", file=sys.stderr)
        return 3


def exit_with(main) -> None:
    """Runs main(sys.argv[1:]) under `yade -x` and leaves with its status: argparse's exits keep
    theirs, an uncaught exception prints its traceback and gives 1 (yade itself would exit 0), and
    os._exit skips YADE's interactive shutdown."""
    try:
        rc = main(sys.argv[1:])
    except SystemExit as e:  # argparse: --help, usage errors
        rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    except BaseException:  # noqa: BLE001 - yade itself would exit 0 after a traceback
        import traceback

        traceback.print_exc()
        rc = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)


if __name__ == "__main__":
    exit_with(main)
