"""bench/whole_run.py tiles a periodic-wedge packing by rotation into a larger wedge (or the full
ring). The tiled state must get the new opening: with the old one the scene treats the copies
as periodic images of each other (complete overlaps, blow-up at step 0)."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
for p in (ROOT, ROOT / "scenarios", ROOT / "bench"):
    sys.path.insert(0, str(p))
import yade_ext as ye  # noqa: E402
import split_bottom as sb  # noqa: E402
import whole_run as wr  # noqa: E402


@pytest.mark.parametrize("tiles", [3, 18])  # 60° wedge; 18 × 20° = the full ring
def test_tiled_packing_has_the_new_opening_and_runs(tiles):
    cfg = sb.resolve("smoke", {"threads": 1})
    wedge = math.radians(cfg["wedge"])
    scene = sb.build_scene(ye, cfg, 0.0)
    pos, rad = sb.insert_particles(cfg, 150, np.random.default_rng(3))
    scene.add_spheres(pos, rad, material=0, kind="free")
    scene.dt = 5e-6
    scene.engines = sb.standard_engines(ye, scene, cfg)
    scene.run(20)  # a state with a neighbour history
    st = scene.get_state()
    tiled, opening = wr.tile(st, wedge, tiles)
    full = tiles * cfg["wedge"] >= 360
    assert opening == pytest.approx(0.0 if full else tiles * wedge)
    assert tiled["wedge"] == opening
    n = len(st["radius"])
    assert len(tiled["radius"]) == tiles * n
    # Copy m is copy 0 rotated by m Θ.
    c, s = math.cos(wedge), math.sin(wedge)
    np.testing.assert_allclose(
        tiled["position"][n : 2 * n], st["position"] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T
    )
    big = sb.build_scene(ye, dict(cfg, wedge=360.0 if full else tiles * cfg["wedge"]), 0.0)
    big.set_state(tiled)
    big.engines = sb.standard_engines(ye, big, cfg)
    big.run(20)  # the bug: BlowUpError at step 0
    assert big.step == tiled["step"] + 20


@pytest.mark.parametrize("flags, word", [(["--steps", "-1"], "--steps = -1"), (["--seconds", "0"], "--seconds = 0")])
def test_whole_run_refuses_bad_counts_before_any_work(flags, word, capsys):
    with pytest.raises(SystemExit) as e:
        wr.main(["--size", "2k"] + flags)
    assert e.value.code == 2
    assert word in capsys.readouterr().err
