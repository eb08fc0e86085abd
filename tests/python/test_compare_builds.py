"""bench/compare_builds.py without building anything: the interleaving of the two builds (the
order alternates per round), the per-round ratios of the summary, the Markdown table, and the
refusals of bad arguments (one line naming the parameter, exit 2)."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
import compare_builds as cb  # noqa: E402


def test_rounds_alternate_the_builds_and_the_change_is_the_median_ratio():
    calls = []
    rate = {"base": 100.0, "new": 110.0}

    def runner(tree, size, threads, steps):
        calls.append((tree, size, threads, steps))
        load = 1.0 if len(calls) <= 4 else 0.5  # the machine gets busy in the second round
        return {"particle_steps_per_s": rate[tree] * threads * load}

    rows = cb.compare({"a": "base", "b": "new"}, ["13k"], [1, 2], 2, 50, runner=runner, log=lambda m: None)
    assert [c[0] for c in calls] == ["base", "new", "base", "new", "new", "base", "new", "base"]
    assert all(c[3] == 50 for c in calls)
    table = cb.summary(rows, "a", "b")
    assert [(s["size"], s["threads"]) for s in table] == [("13k", 1), ("13k", 2)]
    for s in table:
        assert s["change_median"] == pytest.approx(0.1) and s["rounds"] == 2
        assert s["base_range"][0] == pytest.approx(50.0 * s["threads"])
    md = cb.markdown(
        dict(base="abc", new="def", command="cmd", date="d", machine="m", load_before="0", load_after="0", steps=50),
        table,
    )
    assert "| 13k | 2 |" in md and "+10.0 %" in md


@pytest.mark.parametrize(
    "args, name",
    [
        (["--ref", "HEAD", "--sizes", "99k"], "sizes"),
        (["--ref", "HEAD", "--threads", "0"], "threads"),
        (["--ref", "HEAD", "--rounds", "0"], "rounds"),
        (["--ref", "HEAD", "--steps", "0"], "steps"),
        (["--ref", "no-such-commit"], "ref"),
    ],
)
def test_bad_arguments_are_refused_in_one_line(args, name, tmp_path):
    res = subprocess.run(
        ["/usr/bin/python3", str(ROOT / "bench" / "compare_builds.py"), *args, "--out", str(tmp_path / "x")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.count("\n") == 1 and f"{name} = " in res.stderr, res.stderr
    assert not (tmp_path / "x.json").exists()
