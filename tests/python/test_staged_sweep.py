"""scripts/staged_sweep.py: a sweep carried in the repository, one stage started and stopped."""
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import carry_runs  # noqa: E402
import engine_fingerprint  # noqa: E402
import staged_sweep as ss  # noqa: E402

PY = "/usr/bin/python3"
# A tiny sweep whose runs last long enough to be stopped in the middle (a checkpoint every 0.04 s).
TINY = [
    "--preset",
    "smoke",
    "--n-particles",
    "250",
    "--t-end",
    "0.6",
    "--t-avg-start",
    "0.08",
    "--checkpoint-interval",
    "0.04",
    "--settle-max-time",
    "0.3",
    "--quiet",
    "--threads",
    "1",
]


def wait_for(cond, timeout=300.0):
    t0 = time.time()
    while not cond():
        assert time.time() - t0 < timeout, "timed out"
        time.sleep(0.2)


@pytest.fixture(scope="module")
def carried(tmp_path_factory):
    """A sweep stopped after its first checkpoint, carried into a 'repository' directory."""
    root = tmp_path_factory.mktemp("stage")
    first = root / "first"
    proc = subprocess.Popen(
        [PY, str(ROOT / "scenarios" / "split_bottom.py"), *TINY, "--kc-ratios", "0,0.1", "--out", str(first)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    wait_for(lambda: (first / "kc_0" / "checkpoint" / "state.npz").is_file() or proc.poll() is not None)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130, proc.stderr.read()
    repo = root / "repo" / "sweep"
    carry_runs.carry(first, repo, compress=True, prune=True, say=lambda *a: None)
    (repo / "FINGERPRINT").write_text(engine_fingerprint.fingerprint() + "\n")
    return root, repo


def test_start_refuses_another_build_and_stop_saves_a_later_checkpoint(carried):
    root, repo = carried
    step0 = ss.checkpoints(repo)["kc_0"][1]
    # a build with other bits is refused, nothing is restored
    good = (repo / "FINGERPRINT").read_text()
    (repo / "FINGERPRINT").write_text("0" * 64 + "\n")
    with pytest.raises(ss.StageError, match="differs"):
        ss.start(repo, root / "second", threads=1, other_bits=False, say=lambda *a: None)
    assert not (root / "second").exists()
    (repo / "FINGERPRINT").write_text(good)

    run_dir = root / "second"
    pid = ss.start(repo, run_dir, threads=1, other_bits=False, say=lambda *a: None)
    assert ss._pid(run_dir) == pid
    with pytest.raises(ss.StageError, match="already running"):
        ss.start(repo, run_dir, threads=1, other_bits=False, say=lambda *a: None)
    said = []
    state = ss.stop(repo, run_dir, wait_minutes=5, say=said.append, poll=0.2)
    assert ss._pid(run_dir) is None
    assert state["kc_0"] == "finished" or state["kc_0"][1] > step0
    carried_now = ss.checkpoints(repo)
    assert carried_now["kc_0"] == state["kc_0"]
    assert (repo / "FINGERPRINT").read_text() == good  # notes of the carried directory stay
    with np.load(run_dir / "kc_0" / "checkpoint" / "state.npz") as a, np.load(
        repo / "kc_0" / "checkpoint" / "state.npz"
    ) as b:
        assert int(a["step"]) == int(b["step"])
    out = subprocess.run(
        [PY, str(ROOT / "scripts" / "staged_sweep.py"), "status", str(run_dir)], capture_output=True, text=True
    )
    assert out.returncode == 0 and "not running" in out.stdout and "kc_0" in out.stdout


def test_bad_input_is_refused(tmp_path):
    script = str(ROOT / "scripts" / "staged_sweep.py")
    res = subprocess.run(
        [PY, script, "stop", str(tmp_path / "c"), str(tmp_path / "missing")], capture_output=True, text=True
    )
    assert res.returncode == 2 and "is not a directory" in res.stderr
    res = subprocess.run(
        [PY, script, "start", str(tmp_path / "c"), str(tmp_path / "r"), "--threads", "-2"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "--threads" in res.stderr
    res = subprocess.run(
        [PY, script, "start", str(tmp_path / "c"), str(tmp_path / "r")], capture_output=True, text=True
    )
    assert res.returncode == 2 and "FINGERPRINT" in res.stderr
    assert not (tmp_path / "r").exists()
