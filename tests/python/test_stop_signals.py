"""A run is stopped by `kill -INT` or `kill -TERM` as by Ctrl-C (exit 130, "continue with --resume"),
also when a shell started it in the background (where SIGINT starts out ignored), and is then
finished by --resume."""
import json
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scenarios" / "split_bottom.py"
# A run long enough to be caught in its shear phase (smoke cell, 250 particles).
ARGS = [
    "--preset",
    "smoke",
    "--n-particles",
    "250",
    "--t-end",
    "0.8",
    "--t-avg-start",
    "0.1",
    "--checkpoint-interval",
    "0.05",
    "--settle-max-time",
    "0.3",
    "--threads",
    "1",
]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_background_run_stops_on_the_signal_and_resumes(tmp_path, sig):
    out = tmp_path / "run"
    line = " ".join(["/usr/bin/python3", str(SCRIPT)] + ARGS + ["--out", str(out)])
    # `sh -c "... &"`: a non-interactive shell starts the job with SIGINT ignored.
    sh = subprocess.run(
        ["sh", "-c", f"{line} >{tmp_path}/out.txt 2>&1 & echo $!"], capture_output=True, text=True, timeout=60
    )
    pid = int(sh.stdout.strip())
    deadline = time.time() + 300
    while time.time() < deadline:
        log = (out / "log.txt").read_text() if (out / "log.txt").is_file() else ""
        if "checkpoint t = " in log:
            break
        time.sleep(0.2)
    else:
        pytest.fail("the run did not reach its first checkpoint")
    subprocess.run(["kill", f"-{sig.name[3:]}", str(pid)], check=True)
    deadline = time.time() + 60
    while time.time() < deadline and Path(f"/proc/{pid}").exists():
        time.sleep(0.1)
    assert not Path(f"/proc/{pid}").exists(), "the run did not stop on the signal"
    said = (tmp_path / "out.txt").read_text()
    assert "interrupted; continue with --resume DIR" in said and "Traceback" not in said
    assert not (out / "run_stats.json").exists() and (out / "checkpoint" / "state.npz").is_file()
    res = subprocess.run(
        ["/usr/bin/python3", str(SCRIPT), "--resume", str(out), "--quiet", "--threads", "1"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert json.loads((out / "run_stats.json").read_text())["steps"] == round(0.8 / 5e-6)
