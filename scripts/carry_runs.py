#!/usr/bin/env python3
"""Carry a long run or sweep from one stage to the next through the repository.

A run that is longer than a machine is available to it runs in stages; when the next stage starts
from a fresh checkout, a run directory outside the repository is lost (a reduced-preset run takes
≈ 4 h). `save` copies what `split_bottom.py --resume` and the analysis need into a directory that
is committed (NumPy archives re-saved compressed, the arrays bit for bit the same); `restore` puts
them back into a run directory.

Kept: sweep.json, packing.npz, log.txt and per run config.json, log.txt, energy.csv, checkpoint/state.npz;
of a finished run also run_stats.json, fields.npz, particles.npz and sensitivity/*/ (config.json,
fields.npz, run_stats.json). Left out: fields.vts, vtk/ (ParaView files, rewritten by the next
checkpoint of an unfinished run), analysis outputs (rerun ``python3 -m analysis``).

Usage
    /usr/bin/python3 scripts/carry_runs.py save results/reduced_sweep runs/reduced_sweep
    /usr/bin/python3 scripts/carry_runs.py restore runs/reduced_sweep results/reduced_sweep
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

TOP_FILES = ("sweep.json", "packing.npz", "log.txt")
RUN_FILES = ("config.json", "log.txt", "energy.csv", "checkpoint/state.npz")
FINISHED_FILES = ("run_stats.json", "fields.npz", "particles.npz")
VARIANT_FILES = ("config.json", "fields.npz", "run_stats.json")
KEPT_IN_DEST = ("README.md", "FINGERPRINT")  # notes of the carried directory, never pruned


class CarryError(Exception):
    pass


def is_run_dir(d: Path) -> bool:
    return (d / "config.json").is_file() and (
        (d / "checkpoint" / "state.npz").is_file() or (d / "run_stats.json").is_file()
    )


def files_to_carry(src: Path) -> list[Path]:
    """Paths relative to `src` (a sweep directory, or one run directory)."""
    out = [Path(f) for f in TOP_FILES if (src / f).is_file()]
    runs = [src] if is_run_dir(src) else sorted(d for d in src.iterdir() if d.is_dir() and is_run_dir(d))
    settled = (src / "sweep.json").is_file() and (src / "packing.npz").is_file()
    if not runs and not settled:
        raise CarryError(
            f"{src} holds no run to carry (a run has config.json and checkpoint/state.npz "
            "or run_stats.json; a sweep not yet at its first checkpoint has sweep.json and "
            "packing.npz)"
        )
    # A sweep stopped before its first checkpoint: its settled packing is what --resume starts from.
    for d in runs:
        rel = d.relative_to(src)
        finished = (d / "run_stats.json").is_file()
        names = list(RUN_FILES) + (list(FINISHED_FILES) if finished else [])
        if finished:
            names = [n for n in names if n != "checkpoint/state.npz"]  # no longer needed
            for v in sorted((d / "sensitivity").glob("*")) if (d / "sensitivity").is_dir() else []:
                names += [f"sensitivity/{v.name}/{n}" for n in VARIANT_FILES if (v / n).is_file()]
        out += [rel / n for n in dict.fromkeys(names) if (d / n).is_file()]
    return list(dict.fromkeys(out))


def _arrays(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def same_arrays(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    return all(x.dtype == b[k].dtype and x.shape == b[k].shape and x.tobytes() == b[k].tobytes() for k, x in a.items())


def copy_one(src: Path, dst: Path, compress: bool) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=dst.parent, prefix="." + dst.name + ".", suffix=".tmp")
    tmp = Path(tmp)
    try:
        with open(fd, "wb") as f:
            if src.suffix == ".npz":
                arrays = _arrays(src)
                (np.savez_compressed if compress else np.savez)(f, **arrays)
            else:
                with open(src, "rb") as g:
                    shutil.copyfileobj(g, f)
        if src.suffix == ".npz" and not same_arrays(arrays, _arrays(tmp)):
            raise CarryError(f"{src}: the copy does not read back bit for bit")
        tmp.replace(dst)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def carry(src: Path, dst: Path, compress: bool, prune: bool, say=print) -> list[Path]:
    """Copy the files of `src` needed to resume and analyse into `dst`. With `prune` (save), files
    in `dst` that are no longer carried (the checkpoint of a run that has finished since) are
    removed; restore never removes anything."""
    if not src.is_dir():
        raise CarryError(f"{src} is not a directory")
    if dst.resolve() == src.resolve():
        raise CarryError("source and destination are the same directory")
    files = files_to_carry(src)
    for rel in files:
        copy_one(src / rel, dst / rel, compress)
    if prune:
        keep = {(dst / f).resolve() for f in files}
        for p in sorted(dst.rglob("*"), reverse=True):
            if p.is_file() and p.resolve() not in keep and p.name not in KEPT_IN_DEST:
                p.unlink()
            elif p.is_dir() and not any(p.iterdir()):
                p.rmdir()
    size = sum((dst / f).stat().st_size for f in files)
    say(f"carried {len(files)} files from {src} to {dst} ({size / 1e6:.1f} MB)")
    return files


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="carry_runs.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("save", help="run/sweep directory → committed directory (compressed)")
    s.add_argument("run_dir")
    s.add_argument("dest")
    r = sub.add_parser("restore", help="committed directory → run/sweep directory")
    r.add_argument("carried")
    r.add_argument("run_dir")
    ns = ap.parse_args(argv)
    try:
        if ns.cmd == "save":
            carry(Path(ns.run_dir), Path(ns.dest), compress=True, prune=True)
        else:
            carry(Path(ns.carried), Path(ns.run_dir), compress=False, prune=False)
        return 0
    except (CarryError, OSError) as e:
        print(f"carry_runs.py: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
