#!/usr/bin/env python3
"""Run a long sweep in stages, carried in the repository (runs/README.md): start a stage, stop it.

    start CARRIED RUN_DIR [--threads N]
        checks this build's engine fingerprint against CARRIED/FINGERPRINT (a different one would
        continue the runs with other bits; refused unless --other-bits), restores CARRIED into
        RUN_DIR if RUN_DIR does not exist yet (an existing RUN_DIR is newer: it is used as it is),
        and resumes the sweep in the background (`split_bottom.py --resume RUN_DIR`); its output
        goes to RUN_DIR/sweep.log, its process id to RUN_DIR/sweep.pid.
    stop CARRIED RUN_DIR [--wait-minutes M]
        waits for the next checkpoint (at most M minutes, default 15), stops the run with SIGINT
        (it exits keeping that checkpoint), and saves RUN_DIR into CARRIED (compressed).
    status RUN_DIR
        running or not, and the last checkpoint of every run.

Usage
    /usr/bin/python3 scripts/staged_sweep.py start runs/reduced_sweep results/reduced_sweep
    /usr/bin/python3 scripts/staged_sweep.py stop runs/reduced_sweep results/reduced_sweep
"""
from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
import carry_runs  # noqa: E402
import engine_fingerprint  # noqa: E402

FINGERPRINT = "FINGERPRINT"
CHECKPOINT_LINE = re.compile(r"checkpoint t = ([0-9.eE+-]+) s \(step (\d+)\)")


class StageError(Exception):
    pass


def _pid(run_dir: Path) -> int | None:
    """The process id of the stage's run if it is still alive."""
    try:
        pid = int((run_dir / "sweep.pid").read_text().strip())
    except (OSError, ValueError):
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return pid
    try:  # a zombie (exited, not yet reaped) is not running
        with open(f"/proc/{pid}/stat") as f:
            if f.read().split(") ")[-1].startswith("Z"):
                return None
    except OSError:
        pass
    return pid


def checkpoints(run_dir: Path) -> dict:
    """run name -> (t, step) of its last checkpoint line in log.txt; 'finished' if it has run_stats."""
    out = {}
    for d in sorted(p for p in run_dir.iterdir() if p.is_dir() and (p / "config.json").is_file()):
        if (d / "run_stats.json").is_file():
            out[d.name] = "finished"
            continue
        last = None
        if (d / "log.txt").is_file():
            for m in CHECKPOINT_LINE.finditer((d / "log.txt").read_text()):
                last = (float(m.group(1)), int(m.group(2)))
        out[d.name] = last
    return out


def describe(state) -> str:
    """One run's entry of `checkpoints` as text."""
    if state == "finished":
        return "finished"
    return f"checkpoint t = {state[0]:g} s (step {state[1]})" if state else "no checkpoint yet"


def start(carried: Path, run_dir: Path, threads: int, other_bits: bool, say=print) -> int:
    # Absolute: the resumed run starts in the repository root, not in the caller's directory.
    carried, run_dir = Path(carried).resolve(), Path(run_dir).resolve()
    if _pid(run_dir) is not None:
        raise StageError(f"{run_dir}: a stage is already running (pid {_pid(run_dir)}); stop it first")
    fp_file = carried / FINGERPRINT
    if not fp_file.is_file():
        raise StageError(f"{fp_file} is missing: it holds the engine fingerprint of the build that ran the sweep")
    expected = fp_file.read_text().strip()
    say("engine fingerprint of this build (a tiny run, ≈ 10 s) ...")
    fp = engine_fingerprint.fingerprint(threads=1)
    if fp != expected:
        if not other_bits:
            raise StageError(
                f"this build's engine fingerprint {fp} differs from the sweep's {expected}: "
                "it would continue the runs with other bits (build the commit of the sweep, or "
                "pass --other-bits and say so in the results)"
            )
        say(f"warning: engine fingerprint {fp} differs from the sweep's {expected}; continuing with other bits")
    if run_dir.exists():
        say(f"{run_dir} exists: resuming it as it is (not restored from {carried})")
    else:
        carry_runs.carry(carried, run_dir, compress=False, prune=False, say=say)
    log = open(run_dir / "sweep.log", "ab")
    proc = subprocess.Popen(
        [
            sys.executable,
            str(ROOT / "scenarios" / "split_bottom.py"),
            "--resume",
            str(run_dir),
            "--threads",
            str(threads),
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
        cwd=ROOT,
    )
    (run_dir / "sweep.pid").write_text(f"{proc.pid}\n")
    team = f"{threads} thread(s)" if threads > 0 else "threads chosen at run time"
    say(f"resumed {run_dir} on {team}: pid {proc.pid}, output in {run_dir / 'sweep.log'}")
    return proc.pid


def stop(carried: Path, run_dir: Path, wait_minutes: float, say=print, poll: float = 5.0) -> dict:
    if not run_dir.is_dir():
        raise StageError(f"{run_dir} is not a directory")
    pid = _pid(run_dir)
    if pid is not None:
        before = checkpoints(run_dir)
        deadline = time.time() + 60.0 * wait_minutes
        say(f"waiting for the next checkpoint (at most {wait_minutes:g} min) ...")
        while time.time() < deadline and _pid(run_dir) is not None and checkpoints(run_dir) == before:
            time.sleep(poll)
        if _pid(run_dir) is not None:
            os.kill(pid, signal.SIGINT)  # split_bottom.py exits with status 130, keeping its checkpoint
            for _ in range(int(120 / 0.5)):
                if _pid(run_dir) is None:
                    break
                time.sleep(0.5)
            else:  # checkpoints are atomic: the last complete one survives a kill
                os.kill(pid, signal.SIGKILL)
                time.sleep(1.0)
        say(f"stopped pid {pid}")
    else:
        say(f"{run_dir}: no stage running")
    state = checkpoints(run_dir)
    carry_runs.carry(run_dir, carried, compress=True, prune=True, say=say)
    for name, c in state.items():
        say(f"  {name}: {describe(c)}")
    return state


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="staged_sweep.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("start", help="check the build, restore, resume in the background")
    s.add_argument("carried")
    s.add_argument("run_dir")
    s.add_argument("--threads", type=int, default=0, help="threads of the resumed run (default 0: chosen at run time)")
    s.add_argument("--other-bits", action="store_true", help="resume although the engine fingerprint differs")
    t = sub.add_parser("stop", help="wait for a checkpoint, stop, save into the repository")
    t.add_argument("carried")
    t.add_argument("run_dir")
    t.add_argument("--wait-minutes", type=float, default=15.0)
    u = sub.add_parser("status", help="running or not, last checkpoints")
    u.add_argument("run_dir")
    ns = ap.parse_args(argv)
    try:
        if ns.cmd == "start":
            if ns.threads < 0:
                raise StageError("--threads must be >= 0 (0 = chosen at run time)")
            start(Path(ns.carried), Path(ns.run_dir), ns.threads, ns.other_bits)
        elif ns.cmd == "stop":
            if not ns.wait_minutes >= 0:
                raise StageError("--wait-minutes must be >= 0")
            stop(Path(ns.carried), Path(ns.run_dir), ns.wait_minutes)
        else:
            run_dir = Path(ns.run_dir)
            if not run_dir.is_dir():
                raise StageError(f"{run_dir} is not a directory")
            pid = _pid(run_dir)
            print(f"{run_dir}: " + (f"running (pid {pid})" if pid else "not running"))
            for name, c in checkpoints(run_dir).items():
                print(f"  {name}: {describe(c)}")
        return 0
    except (StageError, carry_runs.CarryError, RuntimeError, OSError) as e:
        print(f"staged_sweep.py: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
