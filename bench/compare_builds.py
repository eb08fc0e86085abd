#!/usr/bin/env python3
"""Engine throughput of this checkout against another commit's build, interleaved (A/B).

The other commit (`--ref`, e.g. the main branch before a change) is checked out as a git worktree
in bench/cache/ref_<commit>/ and built there (Release, as ./run.sh builds); its bench/cache is this
checkout's, so both builds step the same cached packing. Then, `--rounds` times, every (size,
threads) point runs once per build, in alternating order, each in its own process:
`bench/whole_run.py --size SIZE --threads T --steps N` of that build's tree (the same work for
both). A change of the machine's load hits both builds alike; the medians and the change are
reported with the range of the rounds.

    /usr/bin/python3 bench/compare_builds.py --ref f09be3d --sizes 13k --threads 1,2 --rounds 3 \\
        --steps 400 --out bench/results/compare_builds

writes OUT.json and OUT.md. Packings: bench/whole_run.py (13k: the reduced preset's settled 30°
packing; paper: the paper preset's 90° wedge, 34 518 mobile particles).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "bench" / "cache"
SIZES = ("2k", "10k", "13k", "paper", "40k", "150k")  # bench/whole_run.py's


class UsageError(ValueError):
    pass


def git(*args: str, cwd: Path = ROOT) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def resolve_ref(ref: str) -> str:
    try:
        return git("rev-parse", "--verify", f"{ref}^{{commit}}")
    except subprocess.CalledProcessError:
        raise UsageError(f"ref = {ref!r} is invalid: must name a commit of this repository")


def build_ref(commit: str, log) -> Path:
    """The worktree of `commit` with its module built; reused when already built."""
    tree = CACHE / f"ref_{commit[:12]}"
    if not (tree / ".git").exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        git("worktree", "add", "--detach", str(tree), commit)
    cache = tree / "bench" / "cache"
    if not cache.is_symlink():
        if cache.exists():
            subprocess.run(["rm", "-rf", str(cache)], check=True)
        cache.symlink_to(CACHE)
    build = tree / "build"
    log(f"building {commit[:12]} in {tree.relative_to(ROOT)}")
    subprocess.run(
        [
            "cmake",
            "-S",
            str(tree),
            "-B",
            str(build),
            "-DCMAKE_BUILD_TYPE=Release",
            "-DPython3_EXECUTABLE=/usr/bin/python3",
            "-DYADE_EXT_TESTS=OFF",
            "-DYADE_EXT_BENCH=OFF",
        ],  # fmt: skip
        check=True,
        capture_output=True,
    )
    subprocess.run(
        ["cmake", "--build", str(build), "-j", str(os.cpu_count() or 1), "--target", "_yade_ext"],
        check=True,
        capture_output=True,
    )
    return tree


def whole_run(tree: Path, size: str, threads: int, steps: int) -> dict:
    res = subprocess.run(
        [
            "/usr/bin/python3",
            str(tree / "bench" / "whole_run.py"),
            "--size",
            size,
            "--threads",
            str(threads),
            "--steps",
            str(steps),
        ],
        cwd=tree,
        capture_output=True,
        text=True,
        check=True,
        env=dict(os.environ, PYTHONPATH=str(tree)),
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def compare(builds: dict, sizes, threads, rounds: int, steps: int, runner=whole_run, log=print) -> list[dict]:
    """Rows of (round, size, threads, build, rate), builds alternating first per round."""
    names = list(builds)
    rows = []
    for r in range(rounds):
        for size in sizes:
            for t in threads:
                order = names if (r % 2 == 0) else names[::-1]
                for name in order:
                    m = runner(builds[name], size, t, steps)
                    rows.append(
                        dict(round=r, size=size, threads=t, build=name, particle_steps_per_s=m["particle_steps_per_s"])
                    )
                    log(f"round {r + 1}/{rounds} {size} {t} thread(s) {name}: {m['particle_steps_per_s']:.3g}")
    return rows


def summary(rows: list[dict], base: str, new: str) -> list[dict]:
    out = []
    for size in dict.fromkeys(r["size"] for r in rows):
        for t in dict.fromkeys(r["threads"] for r in rows):
            a = [r["particle_steps_per_s"] for r in rows if (r["size"], r["threads"], r["build"]) == (size, t, base)]
            b = [r["particle_steps_per_s"] for r in rows if (r["size"], r["threads"], r["build"]) == (size, t, new)]
            if not a or not b:
                continue
            # per-round ratios: the load of that round cancels
            ratios = [y / x for x, y in zip(a, b)]
            out.append(
                dict(
                    size=size,
                    threads=t,
                    base_median=statistics.median(a),
                    base_range=[min(a), max(a)],
                    new_median=statistics.median(b),
                    new_range=[min(b), max(b)],
                    change_median=statistics.median(ratios) - 1,
                    change_range=[min(ratios) - 1, max(ratios) - 1],
                    rounds=len(ratios),
                )
            )
    return out


def markdown(meta: dict, table: list[dict]) -> str:
    lines = [
        f"# Engine throughput: this build against {meta['base']}",
        "",
        f"Command: `{meta['command']}`",
        "",
        f"{meta['date']}, {meta['machine']}, load average before {meta['load_before']}, after {meta['load_after']}.",
        f"This build: {meta['new']}. Each point: `bench/whole_run.py --steps {meta['steps']}` in its own process, "
        "the two builds alternating; change = median over the rounds of (this build / base) − 1.",
        "",
        "| size | threads | base [particle-steps/s] | this build | change (median) | change (range) | rounds |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in table:
        lines.append(
            f"| {s['size']} | {s['threads']} | {s['base_median']:.3g} | {s['new_median']:.3g} | "
            f"{100 * s['change_median']:+.1f} % | {100 * s['change_range'][0]:+.1f} … "
            f"{100 * s['change_range'][1]:+.1f} % | {s['rounds']} |"
        )
    return "\n".join(lines) + "\n"


def parse(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ref", required=True, help="the commit to compare with (a git revision)")
    ap.add_argument("--sizes", default="13k", help="comma-separated sizes of bench/whole_run.py")
    ap.add_argument("--threads", default="1,2", help="comma-separated thread counts, each >= 1")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds, >= 1")
    ap.add_argument("--steps", type=int, default=400, help="steps per point, >= 1")
    ap.add_argument("--out", required=True, help="output path without extension")
    a = ap.parse_args(argv)
    sizes = [s for s in a.sizes.split(",") if s]
    bad = [s for s in sizes if s not in SIZES]
    if bad or not sizes:
        raise UsageError(f"sizes = {a.sizes!r} is invalid: must be a comma-separated list of {', '.join(SIZES)}")
    try:
        threads = [int(t) for t in a.threads.split(",")]
    except ValueError:
        threads = []
    if not threads or min(threads) < 1:
        raise UsageError(f"threads = {a.threads!r} is invalid: must be comma-separated integers >= 1")
    if a.rounds < 1:
        raise UsageError(f"rounds = {a.rounds} is invalid: must be >= 1")
    if a.steps < 1:
        raise UsageError(f"steps = {a.steps} is invalid: must be >= 1")
    return a, sizes, threads


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        a, sizes, threads = parse(argv)
        commit = resolve_ref(a.ref)
    except UsageError as e:
        print(f"compare_builds.py: {e}", file=sys.stderr)
        return 2
    log = lambda m: print(f"[compare_builds] {m}", file=sys.stderr, flush=True)  # noqa: E731
    load_before = os.getloadavg()[0]
    base = build_ref(commit, log)
    new_commit = git("rev-parse", "HEAD") + (" + uncommitted changes" if git("status", "--porcelain") else "")
    builds = {f"base {commit[:12]}": base, "this build": ROOT}
    rows = compare(builds, sizes, threads, a.rounds, a.steps, log=log)
    table = summary(rows, f"base {commit[:12]}", "this build")
    meta = dict(
        command="/usr/bin/python3 bench/compare_builds.py " + " ".join(argv),
        date=time.strftime("%Y-%m-%dT%H:%M:%S"),
        machine=f"{platform.platform()}, nproc {os.cpu_count()}",
        base=commit,
        new=new_commit,
        steps=a.steps,
        load_before=f"{load_before:.2f}",
        load_after=f"{os.getloadavg()[0]:.2f}",
    )
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(dict(meta=meta, summary=table, rows=rows), indent=1) + "\n")
    out.with_suffix(".md").write_text(markdown(meta, table))
    print(markdown(meta, table), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
