"""The split-bottom cell as LIGGGHTS input, and LIGGGHTS's dump files as our averager's arrays.

Used by split_bottom_liggghts.py. Atom types: 1 mobile, 2 static wall particle (r < R_s), 3
rotating wall particle (r > R_s), 4 the smooth backing walls (fix wall/gran primitives; a type of
its own so that a wall contact gets its own coefficient of restitution). Our particle kinds
(particles.npz) are type - 1.

Conventions worked out with LIGGGHTS 3.8.0 (checked by tests/python/test_liggghts_split_bottom.py):
    * ``compute pair/gran/local pos id force contactPoint``: 15 columns per contact, x1 (3), x2 (3),
      id1, id2, a periodic flag, the force ON ATOM 1 (3), the contact point (3). Atom 2 gets -force.
    * The dumped per-atom force f of a mobile atom is the total force of the step: pair forces,
      the fix wall/gran walls and gravity. The smooth-wall force is therefore f - (its pair forces)
      - m g; a fix wall/gran primitive has no compute wall/gran/local (LIGGGHTS: mesh walls only),
      and its store_force_contact array cannot be dumped.
    * compute pair/gran/local evaluates the law again when the dump is written, with the velocities
      of the full step (the step's own force used the half-step velocities of velocity Verlet): the
      dumped contact forces differ from the applied ones by about gamma_n dt/(2 m12) of the force
      (the viscous term); a mobile atom's dumped f minus its dumped pair forces minus m g is
      therefore not exactly 0 (run_stats.json: largest_unexplained_force_N). The evaluation also
      touches the contact history: dumping every 10 steps instead of every 500 moved the final
      positions of a 2000-step test run by 3e-8 m.
    * With ``newton off`` a contact across two MPI ranks may be listed twice: contacts are made
      unique by their (smaller id, larger id).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from analysis.rundir import KIND_MOBILE  # our kind codes (imported by split_bottom_liggghts.py, which sets the path)

GRAVITY = 9.81  # [m/s^2], as split_bottom.py's GravityEngine
MOBILE, STATIC, ROTATING, SMOOTH = 1, 2, 3, 4  # LIGGGHTS atom types
N_TYPES = 4
ATOM_COLUMNS = "id type x y z vx vy vz omegax omegay omegaz radius mass fx fy fz"
PAIR_KEYWORDS = "pos id force contactPoint"
N_PAIR_COLUMNS = 15


def ring_from_wedge(packing: dict, wedge_deg: float) -> dict:
    """The settled periodic wedge as the full ring: 360/Theta copies rotated by k Theta about the
    axis (the wedge is periodic, docs/PHYSICS.md §3.2: the copies join at the seams as its
    periodic images did).
    Returns id (1-based, copy-major), type, position, radius."""
    copies = int(round(360.0 / wedge_deg))
    P, R = np.asarray(packing["position"], float), np.asarray(packing["radius"], float)
    kind = np.asarray(packing["kind"], int)
    theta = math.radians(wedge_deg)
    phi = np.arctan2(P[:, 1], P[:, 0])
    r = np.hypot(P[:, 0], P[:, 1])
    pos = []
    for k in range(copies):
        pos.append(np.column_stack([r * np.cos(phi + k * theta), r * np.sin(phi + k * theta), P[:, 2]]))
    n = len(P)
    return dict(
        id=np.arange(1, copies * n + 1),
        type=np.tile(kind + 1, copies),
        position=np.concatenate(pos),
        radius=np.tile(R, copies),
        copies=copies,
    )


def write_data(path: Path, ring: dict, density: float, box) -> None:
    """A LIGGGHTS data file for ``atom_style granular``: id type diameter density x y z."""
    lines = [
        "split-bottom cell written by scenarios/liggghts/split_bottom_liggghts.py",
        "",
        f"{len(ring['id'])} atoms",
        f"{N_TYPES} atom types",
        "",
        f"{box[0]!r} {box[1]!r} xlo xhi",
        f"{box[0]!r} {box[1]!r} ylo yhi",
        f"{box[2]!r} {box[3]!r} zlo zhi",
        "",
        "Atoms",
        "",
    ]
    for i, t, x, a in zip(ring["id"], ring["type"], ring["position"], ring["radius"]):
        lines.append(f"{i} {t} {2 * a!r} {density!r} {x[0]!r} {x[1]!r} {x[2]!r}")
    Path(path).write_text("\n".join(lines) + "\n")


def restitution(gamma_n: float, k1: float, m12: float) -> float:
    """LIGGGHTS's coefficientRestitution for the normal viscosity gamma_n (docs/PHYSICS.md §0.2):
    LIGGGHTS uses gamma = sqrt(4 m12 k1/(1 + (pi/ln e)^2)), so ln e = -pi gamma/sqrt(4 m12 k1 - gamma^2)
    (scenarios/liggghts/law_probe_liggghts.py.restitution, here without its command-line errors)."""
    if gamma_n == 0:
        return 1.0
    if gamma_n**2 >= 4 * m12 * k1:
        raise ValueError(
            f"gamma_n = {gamma_n:g} kg/s is at or above critical damping 2 sqrt(m12 k1) = "
            f"{2 * math.sqrt(m12 * k1):g} kg/s of two mean particles"
        )
    return math.exp(-math.pi * gamma_n / math.sqrt(4 * m12 * k1 - gamma_n**2))


def mapping(cfg: dict) -> dict:
    """Our law (docs/PHYSICS.md §0.2) -> LIGGGHTS's per-type-pair properties (scenarios/liggghts/
    README.md, "Parameter mapping"). e is per type pair: from gamma_n with m12 of two particles of
    the mean radius <a> (m/2) between particles, m12 = m for a smooth wall (type 4)."""
    kc = cfg["kc_ratio"] * cfg["kp"]
    m_mean = cfg["density"] * 4.0 / 3.0 * math.pi * cfg["mean_radius"] ** 3
    e_pair = restitution(cfg["gamma_n"], cfg["k1"], 0.5 * m_mean)
    e_wall = restitution(cfg["gamma_n"], cfg["k1"], m_mean)
    for e in (e_pair, e_wall):
        if not e > 0.05:
            raise ValueError(f"gamma_n = {cfg['gamma_n']:g} kg/s maps onto e = {e:g}; LIGGGHTS needs e > 0.05")
    props = dict(
        LoadingStiffness=cfg["k1"],
        UnloadingStiffness=cfg["kp"] / cfg["k1"],
        coefficientAdhesionStiffness=kc / cfg["k1"],
        coefficientPlasticityDepth=cfg["phi_f"],
        pullOffForce=0.0,
        coefficientFriction=cfg["friction"],
        FluidViscosity=1.0,
        FrictionViscosity=cfg["gamma_t"] / cfg["gamma_n"] if cfg["gamma_t"] > 0 else 1.0,
        coeffFrictionStiffness=cfg["kt"] / cfg["k1"],
    )
    settings = ("" if cfg["gamma_t"] > 0 else "tangential_damping off ") + "limitForce off"
    return dict(
        properties=props,
        coefficientRestitution=dict(pair=e_pair, smooth_wall=e_wall),
        settings=settings,
        m12_pair=0.5 * m_mean,
        m12_wall=m_mean,
        model="pair_style gran model luding tangential tan_luding " + settings,
    )


def matrix(value_of) -> str:
    """The N_TYPES x N_TYPES values of a peratomtypepair property, row by row."""
    return " ".join(repr(float(value_of(i, j))) for i in range(1, N_TYPES + 1) for j in range(1, N_TYPES + 1))


def input_script(cfg: dict, mp: dict, steps: dict, floor_z: float) -> str:
    """The LIGGGHTS input: read the cell, the law, the walls, run to the window, then dump every
    `every` steps to the end. steps: dt, n_avg_start, n_end, every, thermo."""
    a = cfg["mean_radius"]
    e = mp["coefficientRestitution"]
    wall = f"wall/gran model luding tangential tan_luding primitive type {SMOOTH}"
    lines = [
        "# written by scenarios/liggghts/split_bottom_liggghts.py",
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        "read_data cell.data",
        f"neighbor {0.2 * a!r} bin",
        # wall particles do not interact with each other (as ours)
        "neigh_modify delay 0 exclude type 2 2 exclude type 2 3 exclude type 3 3",
    ]
    for k, (name, value) in enumerate(mp["properties"].items()):
        lines.append(f"fix m{k} all property/global {name} peratomtypepair {N_TYPES} {matrix(lambda i, j: value)}")
    lines.append(
        f"fix e all property/global coefficientRestitution peratomtypepair {N_TYPES} "
        + matrix(lambda i, j: e["smooth_wall"] if SMOOTH in (i, j) else e["pair"])
    )
    period = 1.0 / cfg["f_rotation"]  # Omega = 2 pi f_rotation about +z (docs/PHYSICS.md §3.1)
    lines += [
        mp["model"],
        "pair_coeff * *",
        f"timestep {steps['dt']!r}",
        f"group mobile type {MOBILE}",
        f"group static type {STATIC}",
        f"group rotating type {ROTATING}",
        "fix frz static freeze",
        f"fix rot rotating move rotate 0 0 0 0 0 1 {period!r}",
        f"fix floor mobile {wall} zplane {floor_z!r} {mp['settings']}",
        f"fix cin mobile {wall} zcylinder {cfg['r_inner']!r} 0 0 {mp['settings']}",
        f"fix cout mobile {wall} zcylinder {cfg['r_outer']!r} 0 0 {mp['settings']}",
        "fix integr mobile nve/sphere",
        f"fix grav mobile gravity {GRAVITY!r} vector 0 0 -1",
        f"compute pg all pair/gran/local {PAIR_KEYWORDS}",
        "thermo_style custom step atoms ke cpu",
        "thermo_modify lost error norm no flush yes",
        f"thermo {steps['thermo']}",
    ]
    if steps["n_avg_start"] > 0:
        lines.append(f"run {steps['n_avg_start']}")
    every = steps["every"]
    lines += [
        f"dump da all custom {every} dump/atoms.*.txt {ATOM_COLUMNS}",
        'dump_modify da sort id format "%d %d' + " %.17g" * 14 + '"',
        f"dump dp all local {every} dump/pairs.*.txt " + " ".join(f"c_pg[{k}]" for k in range(1, N_PAIR_COLUMNS + 1)),
        'dump_modify dp format "' + " ".join(["%.17g"] * N_PAIR_COLUMNS) + '"',
        f"run {steps['n_end'] - steps['n_avg_start']}",
        "undump da",
        "undump dp",
        f'write_dump all custom final.txt {ATOM_COLUMNS} modify sort id format "%d %d' + " %.17g" * 14 + '"',
    ]
    return "\n".join(lines) + "\n"


def read_dump(path: Path, columns: int) -> tuple[int, np.ndarray]:
    """(timestep, rows) of one LIGGGHTS dump file (9 header lines)."""
    with open(path) as f:
        head = [next(f) for _ in range(9)]
        data = np.loadtxt(f, ndmin=2)
    if data.size == 0:
        data = np.zeros((0, columns))
    if data.shape[1] != columns:
        raise RuntimeError(f"{path.name}: {data.shape[1]} columns, {columns} expected")
    return int(head[1]), data


def snapshot(atoms: np.ndarray, pairs: np.ndarray, cfg: dict, floor_z: float) -> dict:
    """One dump (atoms: ATOM_COLUMNS, pairs: PAIR_KEYWORDS) as the arguments of
    ToroidalAverager.accumulate_arrays: contacts with i mobile, normal from j to i, the force on i,
    partner 0 (mobile), 1 (wall particle) or 2 (smooth wall); the contact stress of
    docs/PHYSICS.md §6.3."""
    ids = atoms[:, 0].astype(np.int64)
    kind = atoms[:, 1].astype(np.int64) - 1
    pos, vel, omg = atoms[:, 2:5], atoms[:, 5:8], atoms[:, 8:11]
    rad, mass, ftot = atoms[:, 11], atoms[:, 12], atoms[:, 13:16]
    row = np.full(int(ids.max()) + 1, -1, np.int64)
    row[ids] = np.arange(len(ids))
    # unique contacts (an MPI rank boundary may list one twice)
    i1, i2 = pairs[:, 6].astype(np.int64), pairs[:, 7].astype(np.int64)
    _, first = np.unique(np.column_stack([np.minimum(i1, i2), np.maximum(i1, i2)]), axis=0, return_index=True)
    pairs = pairs[np.sort(first)]
    i1, i2 = pairs[:, 6].astype(np.int64), pairs[:, 7].astype(np.int64)
    x1, x2, f1, cp = pairs[:, 0:3], pairs[:, 3:6], pairs[:, 9:12], pairs[:, 12:15]
    k1, k2 = kind[row[i1]], kind[row[i2]]
    keep = (k1 == 0) | (k2 == 0)
    first_mobile = (k1 == 0)[keep]
    sel = lambda a, b: np.where(first_mobile[:, None], a[keep], b[keep])  # noqa: E731
    xi, xj, fi = sel(x1, x2), sel(x2, x1), sel(f1, -f1)
    id_i = np.where(first_mobile, i1[keep], i2[keep])
    id_j = np.where(first_mobile, i2[keep], i1[keep])
    kj = np.where(first_mobile, k2[keep], k1[keep])
    d = xi - xj
    n = d / np.linalg.norm(d, axis=1)[:, None]
    # smooth walls: the force f - (pair forces) - m g of every mobile atom that overlaps a wall
    fpair = np.zeros_like(ftot)
    np.add.at(fpair, row[id_i], fi)
    both = kj == 0
    np.add.at(fpair, row[id_j[both]], -fi[both])
    wall = smooth_wall_contacts(ids, kind, pos, rad, mass, ftot - fpair, cfg, floor_z)
    contacts = dict(
        id_i=np.concatenate([id_i, wall["id_i"]]),
        id_j=np.concatenate([id_j, wall["id_j"]]),
        position_i=np.concatenate([xi, wall["position_i"]]),
        position_j=np.concatenate([xj, wall["point"]]),
        point=np.concatenate([np.asarray(cp[keep]), wall["point"]]),
        normal=np.concatenate([n, wall["normal"]]),
        force=np.concatenate([fi, wall["force"]]),
        partner=np.concatenate([np.where(kj == 0, 0, 1), np.full(len(wall["id_i"]), 2)]).astype(np.int64),
    )
    return dict(
        position=pos,
        velocity=vel,
        radius=rad,
        mass=mass,
        kind=kind,
        ids=ids,
        angular_velocity=omg,
        contacts=contacts,
        residual_free=wall["residual_free"],
        n_multi_wall=wall["n_multi"],
    )


def smooth_wall_contacts(ids, kind, pos, rad, mass, rest, cfg, floor_z) -> dict:
    """Contacts of mobile atoms with the plane z = floor_z and the cylinders R_i, R_o: the atom's
    force not explained by its pair contacts and gravity (rest - m g), at the wall point below it,
    normal from the wall to the atom. An atom that overlaps two walls gets the whole force at the
    deeper one (counted in n_multi). residual_free: the largest |rest - m g| of mobile atoms that
    touch no wall [N] (a check of the dump conventions; round-off only)."""
    resid = rest - mass[:, None] * np.array([0.0, 0.0, -GRAVITY])
    r = np.hypot(pos[:, 0], pos[:, 1])
    e_r = pos.copy()
    e_r[:, 2] = 0.0
    e_r /= np.maximum(r, 1e-300)[:, None]
    depth = np.column_stack([floor_z - (pos[:, 2] - rad), cfg["r_inner"] - (r - rad), (r + rad) - cfg["r_outer"]])
    mob = kind == KIND_MOBILE
    touching = mob & (depth.max(axis=1) > 0)
    free = mob & ~touching
    which = np.argmax(depth, axis=1)[touching]
    p, er = pos[touching], e_r[touching]
    normal = np.where((which == 0)[:, None], np.array([0.0, 0.0, 1.0]), np.where((which == 1)[:, None], er, -er))
    radius_w = np.where(which == 1, cfg["r_inner"], cfg["r_outer"])
    point = np.where(
        (which == 0)[:, None],
        np.column_stack([p[:, 0], p[:, 1], np.full(len(p), floor_z)]),
        np.column_stack([er[:, 0] * radius_w, er[:, 1] * radius_w, p[:, 2]]),
    )
    return dict(
        id_i=ids[touching],
        id_j=-1 - which.astype(np.int64),
        position_i=p,
        point=point,
        normal=normal,
        force=resid[touching],
        residual_free=float(np.abs(resid[free]).max()) if free.any() else 0.0,
        n_multi=int(np.sum((depth[touching] > 0).sum(axis=1) > 1)),
    )


def ring_turn(start: np.ndarray, end: np.ndarray, angle: float) -> float:
    """Largest distance [m] between the rotating wall particles at the end and their start positions
    turned by angle = Omega t_end about +z (both in id order): 0 up to round-off if fix move
    rotate turns them as our kinematic wall particles (docs/PHYSICS.md §3.1)."""
    c, s = math.cos(angle), math.sin(angle)
    want = np.column_stack([c * start[:, 0] - s * start[:, 1], s * start[:, 0] + c * start[:, 1], start[:, 2]])
    return float(np.abs(want - end).max()) if len(end) else 0.0
