"""bench/lammps_reference.py: the LAMMPS data file, input and log parsing (pure Python: LAMMPS
itself is not a dependency, so these tests do not run it; the regexes are checked against a
log that Debian's lmp 20220106 wrote for this input)."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
import lammps_reference as lr  # noqa: E402

LOG_TAIL = """run 0
Loop time of 3.046e-06 on 1 procs for 0 steps with 3 atoms
Ave neighs/atom = 0.33333333
run 50
Step Atoms KinEng 
       0        3            0 
      50        3 1.6519703e-09 
Loop time of 0.000136137 on 1 procs for 50 steps with 3 atoms

38.9% CPU use with 1 MPI tasks x 1 OpenMP threads

MPI task timing breakdown:
Section |  min time  |  avg time  |  max time  |%varavg| %total
---------------------------------------------------------------
Pair    | 5.025e-06  | 5.025e-06  | 5.025e-06  |   0.0 |  3.69
Neigh   | 0          | 0          | 0          |   0.0 |  0.00
Comm    | 2.025e-06  | 2.025e-06  | 2.025e-06  |   0.0 |  1.49
Output  | 4.107e-06  | 4.107e-06  | 4.107e-06  |   0.0 |  3.02
Modify  | 0.00011436 | 0.00011436 | 0.00011436 |   0.0 | 84.00
Other   |            | 1.062e-05  |            |       |  7.80

Total # of neighbors = 1
Ave neighs/atom = 0.5
Neighbor list builds = 0
"""


def test_parse_log_takes_the_last_run():
    r = lr.parse_log(LOG_TAIL)
    assert (r["loop_time_s"], r["procs"], r["steps"], r["atoms"]) == (0.000136137, 1, 50, 3)
    assert r["percent"] == {"pair": 3.69, "neigh": 0.0, "comm": 1.49, "output": 3.02, "modify": 84.0, "other": 7.8}
    assert r["neighs_per_atom"] == 0.5
    with pytest.raises(ValueError, match="Loop time"):
        lr.parse_log("ERROR: Lost atoms")


def test_data_file_types_diameters_box_and_velocities(tmp_path):
    pos = np.array([[0.0, 0, 0.001], [0.0, 0, 0.003], [0.003, 0, 0.001]])
    vel = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.2, 0]], float)
    spin = np.array([[0, 0, 1.5], [0, 0, 0], [0, 0, 0]], float)
    rad = np.array([1e-3, 0.5e-3, 1e-3])
    info = lr.write_data(tmp_path / "d", pos, vel, spin, rad, np.array([1, 0, 2]), 2000.0, 1e-3)
    assert info["counts"] == {"free": 1, "fixed": 1, "kinematic": 1}
    np.testing.assert_allclose(info["box_lo"], [-2e-3, -2e-3, -1e-3])
    np.testing.assert_allclose(info["box_hi"], [5e-3, 2e-3, 4.5e-3])
    lines = (tmp_path / "d").read_text().splitlines()
    assert "3 atoms" in lines and "3 atom types" in lines
    atoms = lines[lines.index("Atoms # sphere") + 2 :][:3]
    cols = [a.split() for a in atoms]
    assert [c[1] for c in cols] == ["2", "1", "3"]  # fixed, free, rotating
    assert [float(c[2]) for c in cols] == [2e-3, 1e-3, 2e-3]  # diameters
    assert float(cols[1][6]) == 0.003 and float(cols[0][3]) == 2000.0
    v = lines[lines.index("Velocities") + 2 :][:3]
    assert [float(x) for x in v[0].split()[1:]] == [0, 0, 0, 0, 0, 1.5]
    assert float(v[1].split()[1]) == 0.1


def test_data_file_bad_input_names_the_problem(tmp_path):
    z = np.zeros((2, 3))
    with pytest.raises(ValueError, match=r"kind values \[7\]"):
        lr.write_data(tmp_path / "d", z, z, z, np.ones(2), np.array([0, 7]), 1.0, 0.0)
    with pytest.raises(ValueError, match="must be \\(N, 3\\)"):
        lr.write_data(tmp_path / "d", np.zeros((3, 3)), z, z, np.ones(2), np.zeros(2), 1.0, 0.0)
    with pytest.raises(ValueError, match="density = 0"):
        lr.write_data(tmp_path / "d", z, z, z, np.ones(2), np.zeros(2), 0.0, 0.0)


def test_input_rotates_the_kinematic_walls_at_omega():
    text = lr.lammps_input(2000, 4e-6, 2.2e-4, 100.0, 360.0, 0.01, 9.81, 0.125)
    assert "pair_style gran/hooke/history 100 NULL 360 NULL 0.01 1" in text
    period = float(text.split("move rotate 0 0 0 0 0 1 ")[1].split()[0])
    assert period == pytest.approx(2 * math.pi / 0.125, rel=1e-15)
    assert text.rstrip().endswith("run 2000") and "exclude type 2 2" in text
    assert "move rotate" not in lr.lammps_input(10, 1e-6, 1e-4, 1.0, 1.0, 0.0, 9.81, 0.0)
