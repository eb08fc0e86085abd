"""scripts/carry_runs.py: a sweep directory carried through the repository and back, bit for bit."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import carry_runs as cr  # noqa: E402

PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scripts" / "carry_runs.py")


def make_sweep(d: Path):
    rng = np.random.default_rng(3)
    d.mkdir(parents=True)
    (d / "sweep.json").write_text(json.dumps(dict(kc_ratios=[0.1, 0.2])))
    np.savez(d / "packing.npz", position=rng.random((50, 3)), kind=np.zeros(50, np.uint8))
    (d / "log.txt").write_text("settled\n")
    running = d / "kc_0.1"
    (running / "checkpoint").mkdir(parents=True)
    (running / "config.json").write_text("{}")
    (running / "log.txt").write_text("checkpoint t = 1 s\n")
    np.savez(
        running / "checkpoint" / "state.npz",
        position=rng.random((50, 3)),
        step=np.array(7),
        averager__sum=np.zeros((10, 8)),
        key=np.array("text"),
    )
    (running / "fields.vts").write_text("<VTK/>")  # ParaView file: not carried
    done = d / "kc_0.2"
    (done / "checkpoint").mkdir(parents=True)
    (done / "sensitivity" / "w2").mkdir(parents=True)
    for f in ("config.json", "run_stats.json", "log.txt"):
        (done / f).write_text("{}")
    np.savez(done / "checkpoint" / "state.npz", x=np.ones(3))
    np.savez(done / "fields.npz", p=rng.random((4, 5)))
    np.savez(done / "particles.npz", id=np.arange(50))
    (done / "sensitivity" / "w2" / "config.json").write_text("{}")
    np.savez(done / "sensitivity" / "w2" / "fields.npz", p=rng.random((4, 5)))
    return d


def arrays(p):
    with np.load(p) as z:
        return {k: z[k] for k in z.files}


def test_save_keeps_what_resume_and_analysis_need_and_restore_gives_the_same_bits(tmp_path):
    src = make_sweep(tmp_path / "sweep")
    carried = tmp_path / "repo" / "runs" / "sweep"
    assert cr.main(["save", str(src), str(carried)]) == 0
    names = sorted(str(p.relative_to(carried)) for p in carried.rglob("*") if p.is_file())
    assert names == sorted(
        [
            "sweep.json",
            "packing.npz",
            "log.txt",
            "kc_0.1/config.json",
            "kc_0.1/log.txt",
            "kc_0.1/checkpoint/state.npz",
            "kc_0.2/config.json",
            "kc_0.2/log.txt",
            "kc_0.2/run_stats.json",
            "kc_0.2/fields.npz",
            "kc_0.2/particles.npz",
            "kc_0.2/sensitivity/w2/config.json",
            "kc_0.2/sensitivity/w2/fields.npz",
        ]
    )
    back = tmp_path / "restored"
    assert cr.main(["restore", str(carried), str(back)]) == 0
    for rel in names:
        a, b = src / rel, back / rel
        if rel.endswith(".npz"):
            assert cr.same_arrays(arrays(a), arrays(b)), rel
        else:
            assert a.read_bytes() == b.read_bytes(), rel


def test_save_compresses_and_prunes_a_checkpoint_that_is_no_longer_needed(tmp_path):
    src = make_sweep(tmp_path / "sweep")
    carried = tmp_path / "carried"
    cr.main(["save", str(src), str(carried)])
    (carried / "README.md").write_text("kept")
    # kc_0.1 finishes: its checkpoint is no longer carried, the README stays
    (src / "kc_0.1" / "run_stats.json").write_text("{}")
    np.savez(src / "kc_0.1" / "fields.npz", p=np.zeros((100, 100)))
    cr.main(["save", str(src), str(carried)])
    assert not (carried / "kc_0.1" / "checkpoint").exists()
    assert (carried / "kc_0.1" / "fields.npz").stat().st_size < (src / "kc_0.1" / "fields.npz").stat().st_size
    assert (carried / "README.md").read_text() == "kept"


def test_restore_never_removes_files_of_the_run_directory(tmp_path):
    src = make_sweep(tmp_path / "sweep")
    carried = tmp_path / "carried"
    cr.main(["save", str(src), str(carried)])
    cr.main(["restore", str(carried), str(src)])
    assert (src / "kc_0.1" / "fields.vts").is_file()


def test_a_sweep_stopped_before_its_first_checkpoint_carries_its_settled_packing(tmp_path):
    src = tmp_path / "sweep"
    src.mkdir()
    (src / "sweep.json").write_text(json.dumps(dict(kc_ratios=[0.0])))
    np.savez(src / "packing.npz", position=np.random.default_rng(1).random((20, 3)))
    (src / "kc_0").mkdir()
    (src / "kc_0" / "config.json").write_text("{}")  # started, no checkpoint yet: nothing of it to keep
    carried = tmp_path / "carried"
    cr.main(["save", str(src), str(carried)])
    assert sorted(str(p.relative_to(carried)) for p in carried.rglob("*") if p.is_file()) == [
        "packing.npz",
        "sweep.json",
    ]
    back = tmp_path / "back"
    cr.main(["restore", str(carried), str(back)])
    assert arrays(back / "packing.npz")["position"].tobytes() == arrays(src / "packing.npz")["position"].tobytes()


@pytest.mark.parametrize(
    "setup, message",
    [
        (lambda t: t / "missing", "is not a directory"),
        (lambda t: (t / "empty").mkdir() or t / "empty", "holds no run"),
    ],
)
def test_bad_input_is_refused(tmp_path, setup, message):
    src = setup(tmp_path)
    res = subprocess.run([PY, SCRIPT, "save", str(src), str(tmp_path / "dst")], capture_output=True, text=True)
    assert res.returncode == 2 and message in res.stderr
    assert not (tmp_path / "dst").exists()
