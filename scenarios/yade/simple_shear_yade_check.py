"""Deterministic checks of the YADE periodic shear cell used by simple_shear_yade.py (its --check).

Each case is a fresh YADE scene with a few spheres in a cell sheared by O.cell.velGrad[0,1] = gamma_dot
(x flow, y gradient), steps of a vanishing dt (nothing moves), and a comparison with a hand
computation. Compression positive, sigma = (sum m v'v' + sum f (x) l)/V, l from the partner's image
to the body the force acts on (the branch convention of docs/PHYSICS.md §6.3).

    face      two spheres touching across the periodic y face: the interaction's cellDist is
              (0, +-1, 0); the image of the partner moves at velGrad hSize cellDist = gamma_dot L_y e_x
              relative to the partner; state.vel holds the affine velocity gamma_dot y (YADE's vel is the
              full velocity); the contact stress of Shear.measure() equals f_A (x) (x_A - x_B')/V with
              f_A = O.forces.f(A), and sigma_yy > 0; YADE's law sees the normal relative velocity
              n . (v_1 - v_2 + shiftVel) instead of n . (v_1 - v_2 - shiftVel) (the sign error that
              simple_shear_yade.shift_velocity_error() estimates), and that estimate equals the stress
              of the force difference.
    kinetic   one free sphere with a velocity v' relative to the affine field: the kinetic stress
              is m v' v'/V, and after a step state.vel is still velGrad x + v'.
    friction  a frictional contact with a shear force (after steps of dt = 1e-5 s, so with velocities
              v' too): Shear.measure() equals sum m v'v'/V - (f_n + f_t) (x) l / V, its normal-only
              part (Shear.measure() - Shear.shear_part()) sum m v'v'/V - (f_n n) (x) l / V.
    lattice   a dilute simple cubic lattice started on the affine field (velocities from velGrad):
              after 200 steps of shear the stress is zero and v' stays zero; YADE gives every body
              the mean spin of velGrad too, w = -gamma_dot/2 e_z (ours starts the shear at w = 0).
"""
from __future__ import annotations

import math

import numpy as np

import simple_shear as ss
import simple_shear_yade as ssy

K1, KP, G0, A = 100.0, 500.0, 0.002, 1e-3
GAMMA_DOT = 3.0
L = np.array([0.010, 0.012, 0.011])


def _scene(mu=0.0, dt=1e-12):
    from yade import O
    from yade.minieigenHP import Matrix3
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

    O.reset()
    O.periodic = True
    O.cell.setBox(*map(float, L))
    mat = O.materials.append(
        LudingMat(k1=K1, kp=KP, kc=0.0, PhiF=0.05, G0=G0, ks=20.0, frictionAngle=math.atan(mu), density=2000.0)
    )
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()]),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom()], [Ip2_LudingMat_LudingMat_LudingPhys()], [Law2_ScGeom_LudingPhys_Basic()]
        ),
        NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
    ]
    O.dt = dt
    O.cell.velGrad = Matrix3(0, GAMMA_DOT, 0, 0, 0, 0, 0, 0, 0)
    return O, mat


def _v(x):
    return np.array(tuple(x), float)


def _cfg():
    return dict(ss.PRESETS["smoke"], shear_rate=GAMMA_DOT, inertial_number=0.0, control="volume")


def _face_pair(mu=0.0, dt=1e-12, steps=2):
    """Spheres A (near y = L_y) and B (near y = 0) touching through the +y face, normal n from A to
    B's image; returns (O, A, B, n, d)."""
    from yade import utils

    O, mat = _scene(mu, dt)
    n = np.array([0.6, 0.8, 0.0])
    d = 2 * A - 2e-5
    xa = np.array([0.004, L[1] - 0.0006, 0.005])
    xb = xa + d * n - np.array([0.0, L[1], 0.0])
    O.bodies.append(utils.sphere(tuple(xa), A, material=mat))
    O.bodies.append(utils.sphere(tuple(xb), A, material=mat))
    for _ in range(steps):  # the first step adds the affine velocity (velGrad changed from 0)
        O.step()
    return O, n, d


def case_face() -> dict:
    O, n, d = _face_pair()
    it = O.interactions[0, 1]
    cd = _v(it.cellDist)
    H, G = ssy.mat3(O.cell.hSize), ssy.mat3(O.cell.velGrad)
    shift_vel = G @ H @ cd
    xa, xb = _v(O.bodies[0].state.pos), _v(O.bodies[1].state.pos)
    va, vb = _v(O.bodies[0].state.vel), _v(O.bodies[1].state.vel)
    x_img = xb + H @ cd
    delta = float(it.geom.penetrationDepth)
    fn = float(_v(it.phys.normalForce) @ _v(it.geom.normal))
    v_law = (fn - K1 * delta) / G0  # YADE's normal relative velocity (approach > 0)
    v_true = float(n @ (va - (vb + shift_vel)))  # A relative to the partner's image
    v_yade_formula = float(n @ (va - vb + shift_vel))
    f_a = _v(O.forces.f(0))
    V = float(O.cell.volume)
    hand = np.outer(f_a, xa - x_img) / V
    shear = ssy.Shear(_cfg(), 0.0)
    total = shear.measure()
    normal = total - shear.shear_part()
    err_hand = (fn - (K1 * delta + G0 * v_true)) * d * np.outer(n, n) / V
    err = ssy.shift_velocity_error()
    scale = np.abs(hand).max()
    res = dict(
        cell_dist=cd.tolist(),
        image_velocity=shift_vel.tolist(),
        gamma_dot_L_y=GAMMA_DOT * L[1],
        affine_velocity_A=va.tolist(),
        gamma_dot_y_A=GAMMA_DOT * xa[1],
        law_normal_velocity=v_law,
        true_normal_velocity=v_true,
        yade_formula_normal_velocity=v_yade_formula,
        stress_contact=total.tolist(),
        stress_hand=hand.tolist(),
        sigma_yy=float(total[1, 1]),
        shift_error_estimate=err.tolist(),
        shift_error_hand=err_hand.tolist(),
    )
    res["ok"] = bool(
        abs(abs(cd[1]) - 1) < 1e-12
        and cd[0] == 0
        and cd[2] == 0
        and np.allclose(shift_vel, [GAMMA_DOT * L[1] * cd[1], 0, 0], rtol=1e-9, atol=1e-12)
        and abs(va[0] - GAMMA_DOT * xa[1]) < 1e-6 * GAMMA_DOT * L[1]
        and np.allclose(total, hand, rtol=1e-9, atol=1e-9 * scale)
        and total[1, 1] > 0
        and np.allclose(normal, total, rtol=1e-9, atol=1e-9 * scale)
        and abs(v_law - v_yade_formula) < 1e-6 * GAMMA_DOT * L[1]
        and abs(v_law - v_true) > 0.5 * GAMMA_DOT * L[1]
        and np.allclose(err, err_hand, rtol=1e-6, atol=1e-6 * np.abs(err_hand).max())
    )
    return res


def case_kinetic() -> dict:
    from yade import utils
    from yade.minieigenHP import Vector3

    O, mat = _scene(dt=1e-3)
    x = np.array([0.005, 0.007, 0.004])
    O.bodies.append(utils.sphere(tuple(x), A, material=mat))
    O.step()
    vp = np.array([0.01, -0.02, 0.005])
    G = ssy.mat3(O.cell.velGrad)
    s = O.bodies[0].state
    s.vel = Vector3(*(G @ _v(s.pos) + vp))
    total = ssy.Shear.measure()
    hand = s.mass * np.outer(vp, vp) / float(O.cell.volume)
    O.step()
    vp_after = _v(s.vel) - G @ _v(s.pos)
    res = dict(stress_kinetic=total.tolist(), stress_hand=hand.tolist(), fluctuation_after_step=vp_after.tolist())
    res["ok"] = bool(
        np.allclose(total, hand, rtol=1e-9, atol=1e-12 * np.abs(hand).max())
        and np.allclose(vp_after, vp, rtol=1e-9, atol=1e-12)
    )
    return res


def case_friction() -> dict:
    O, n, d = _face_pair(mu=0.5, dt=1e-5, steps=3)
    O.dt = 1e-12
    O.step()  # nothing moves: the positions are those at which the forces were computed
    it = O.interactions[0, 1]
    cd = _v(it.cellDist)
    H = ssy.mat3(O.cell.hSize)
    xa, xb = _v(O.bodies[0].state.pos), _v(O.bodies[1].state.pos)
    l = xa - (xb + H @ cd)  # noqa: E741
    fN, fS = _v(it.phys.normalForce), _v(it.phys.shearForce)
    V = float(O.cell.volume)
    total = ssy.Shear.measure()
    normal = total - ssy.Shear.shear_part()
    G = ssy.mat3(O.cell.velGrad)
    kin = sum(b.state.mass * np.outer(*(2 * [_v(b.state.vel) - G @ _v(b.state.pos)])) for b in O.bodies) / V
    hand_total = kin + np.outer(-(fN + fS), l) / V
    hand_normal = kin + np.outer(-fN, l) / V
    shear_part = np.abs(hand_total - hand_normal).max()
    res = dict(
        shear_force=fS.tolist(),
        stress_normal=normal.tolist(),
        stress_normal_hand=hand_normal.tolist(),
        stress_total=total.tolist(),
        stress_total_hand=hand_total.tolist(),
    )
    scale = np.abs(hand_total).max()
    res["ok"] = bool(
        np.linalg.norm(fS) > 0
        and shear_part > 1e-3 * scale
        and np.allclose(total, hand_total, rtol=1e-9, atol=1e-9 * scale)
        and np.allclose(normal, hand_normal, rtol=1e-9, atol=1e-9 * scale)
    )
    return res


def case_lattice() -> dict:
    from yade import utils

    O, mat = _scene(dt=2e-5)
    m = 4
    g = (np.arange(m) + 0.5) / m
    pts = np.array(np.meshgrid(g * L[0], g * L[1], g * L[2], indexing="ij")).reshape(3, -1).T
    O.bodies.append([utils.sphere(tuple(p), 0.3 * L.min() / m, material=mat) for p in pts])
    O.step()
    shear = ssy.Shear(_cfg(), 0.0)
    from yade.wrapper import PyRunner
    import builtins

    builtins.shear = shear
    O.engines = O.engines[:3] + [PyRunner(command="shear.step()", iterPeriod=1)] + O.engines[3:]
    O.run(200, True)
    S = shear.sum / shear.samples
    G = ssy.mat3(O.cell.velGrad)
    vp = max(float(np.abs(_v(b.state.vel) - G @ _v(b.state.pos)).max()) for b in O.bodies)
    spin = np.array([_v(b.state.angVel) for b in O.bodies])
    res = dict(
        strain=shear.strain,
        stress=S.tolist(),
        max_fluctuation_velocity=vp,
        angular_velocity_first=spin[0].tolist(),
        contacts=int(O.interactions.countReal()),
    )
    res["ok"] = bool(
        abs(shear.strain - 200 * GAMMA_DOT * 2e-5) < 1e-12
        and np.abs(S).max() < 1e-9
        and vp < 1e-12 * GAMMA_DOT * L[1]
        and res["contacts"] == 0
        and np.allclose(spin, [0.0, 0.0, -0.5 * GAMMA_DOT], rtol=0, atol=1e-12)
    )
    return res


def check() -> dict:
    res = dict(face=case_face(), kinetic=case_kinetic(), friction=case_friction(), lattice=case_lattice())
    res["ok"] = all(v["ok"] for v in res.values())
    return res
