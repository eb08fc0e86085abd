"""scripts/engine_fingerprint.py: the fingerprint that says whether a build may continue a carried
run bit for bit. It must be a property of the build only: not of the thread count, not of the run."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import engine_fingerprint as ef  # noqa: E402

PY = "/usr/bin/python3"
SCRIPT = str(ROOT / "scripts" / "engine_fingerprint.py")


def test_fingerprint_is_the_same_on_1_and_2_threads_and_expect_compares_it():
    one = ef.fingerprint(threads=1)
    assert len(one) == 64 and int(one, 16) >= 0
    res = subprocess.run([PY, SCRIPT, "--threads", "2", "--expect", one], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == one
    res = subprocess.run([PY, SCRIPT, "--expect", "0" * 64], capture_output=True, text=True)
    assert res.returncode == 1 and "not bit-identical" in res.stderr
    assert res.stdout.strip() == one


def test_bad_thread_count_is_refused():
    res = subprocess.run([PY, SCRIPT, "--threads", "-1"], capture_output=True, text=True)
    assert res.returncode == 2 and "--threads" in res.stderr
