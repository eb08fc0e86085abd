#!/usr/bin/env python3
"""Repeated pairs of bench/contention.py's points with one competing busy process: one thread
against the default (threads = 0, team chosen at run time), alternately, to see the spread of
single samples on this host (bench/results/contention_pairs.md).

    /usr/bin/python3 bench/contention_pairs.py [--repeats 2] [--seconds 20]
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import contention  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=2, help="pairs, >= 1")
    ap.add_argument("--seconds", type=float, default=20.0, help="measured wall time per point [s], > 0")
    a = ap.parse_args(argv)
    if a.repeats < 1 or not a.seconds > 0:
        ap.error("--repeats must be >= 1 and --seconds > 0")
    for rep in range(a.repeats):
        for threads in (1, 0):
            r = contention.point("2k", threads, {}, a.seconds, 1)
            print(rep, threads, round(r["steps_per_s"]), r["final_team"], r["decisions"][:2], flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
