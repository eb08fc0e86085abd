"""The rough walls cut from a settled packing (scenarios/splitbottom/walls.py, docs/PHYSICS.md §3.3):
the rules on a hand-made set of particles, and the YADE host using the same function."""
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))
import split_bottom as sb  # noqa: E402

A = 1e-3  # <a> [m]
CFG = dict(sb.PRESETS["quick"], mean_radius=A, polydispersity=0.5, r_inner=0.03, r_split=0.06, r_outer=0.08)


def cells():
    """(name, x, y, z, radius): one particle for each rule, all on the φ = 0 ray."""
    return [
        ("inner", 0.0304, 0.0, 0.010, A),  # r - R_i = 0.4 mm < a + a/2: wall, static
        ("outer", 0.0796, 0.0, 0.010, A),  # R_o - r = 0.4 mm: wall, rotating
        ("bottom_in", 0.045, 0.0, 0.0015, A),  # z < a + 1.2 <a>: bottom, static (r < R_s)
        ("bottom_out", 0.070, 0.0, 0.0015, A),  # bottom, rotating
        ("straddle", 0.0604, 0.0, 0.0010, A),  # bottom, |r - R_s| < a: moved to r = R_s + a
        ("mobile_low", 0.050, 0.0, 0.0050, A),
        ("mobile_high", 0.050, 0.0, 0.0090, A),
        ("clash", 0.0618, 0.0, 0.0025, 0.8 * A),  # overlaps the moved straddler: dropped
    ]


def cut(n_mobile, side=None):
    rows = cells()
    P = np.array([[x, y, z] for _, x, y, z, _ in rows])
    R = np.array([r for *_, r in rows])
    names = [n for n, *_ in rows]
    return names, P, R, sb.cut_rough_walls(P, R, CFG, n_mobile, side=side)


def test_each_rule_on_hand_made_particles():
    names, P, R, c = cut(n_mobile=1)
    at = {n: k for k, n in enumerate(names)}
    wall = {n for n in names if c["wall"][at[n]]}
    assert wall == {"inner", "outer", "bottom_in", "bottom_out", "straddle"}
    assert {n for n in names if c["rotating"][at[n]]} == {"outer", "bottom_out", "straddle"}
    # The straddler is moved radially (its centre was outside R_s) until it touches r = R_s.
    k = at["straddle"]
    assert c["straddle"][k] and np.hypot(*P[k, :2]) == pytest.approx(CFG["r_split"] + R[k], rel=1e-12)
    assert c["clash"][at["clash"]]
    # The N lowest remaining mobile particles stay: N = 1 keeps mobile_low, not mobile_high.
    assert c["keep"][at["mobile_low"]] and not c["keep"][at["mobile_high"]] and not c["keep"][at["clash"]]
    # Layer sizes: the bottom reaches the top of the highest bottom particle; the cylinder layers
    # are as thick as their particles reach from the wall.
    assert c["bottom_layer_height"] == pytest.approx(0.0015 + A)
    assert c["wall_layer_thickness"] == pytest.approx(max(0.0304 + A - 0.03, 0.08 - (0.0796 - A)))


def test_too_few_mobile_particles_is_an_error():
    with pytest.raises(RuntimeError, match="only 2 mobile particles, 3 wanted"):
        cut(n_mobile=3)


def test_side_walls_are_wall_particles_and_not_cylinder_layers():
    side = np.zeros(len(cells()), bool)
    side[[n for n, *_ in cells()].index("mobile_high")] = True
    names, _, _, c = cut(n_mobile=1, side=side)
    k = names.index("mobile_high")
    assert c["wall"][k] and c["keep"][k] and not c["rotating"][k] and not c["cylinder"][k]


def test_the_yade_host_cuts_with_the_same_function():
    text = (ROOT / "scenarios" / "yade" / "split_bottom_yade.py").read_text()
    assert "sb.cut_rough_walls(P, R, cfg, n_mobile, side=side)" in text
    assert "straddle = bottom &" not in text  # no second copy of the rules
