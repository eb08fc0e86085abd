"""Command line: ``/usr/bin/python3 -m analysis RUN_DIR [RUN_DIR ...]``.

One run directory: report.md, summary.json, yield_locus.csv and PNG figures are written
into it (or into --out). Several directories, or --compare: each run gets its own outputs
(unless --no-per-run) and a comparison (comparison.md, comparison.json,
comparison_yield_locus.png, comparison_band.png) goes to --out, default
<parent of the first run>/comparison. Bad input: one line on stderr, exit status 2, nothing
written.
"""

import argparse
import math
import sys

from .compare import default_out_dir, write_comparison
from .consolidation import LOCUS_CHOICES
from .errors import AnalysisInputError
from .pipeline import AnalysisOptions, analyse
from .report import write_run_outputs
from .rundir import load_run

EXIT_BAD_INPUT = 2


def _positive(text):
    v = float(text)
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text} is invalid: must be a number > 0")
    return v


def _non_negative(text):
    v = float(text)
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"{text} is invalid: must be a number >= 0")
    return v


def _fraction(text):
    v = float(text)
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"{text} is invalid: must be in (0, 1)")
    return v


def build_parser():
    """The argparse parser (also documents the flags in --help)."""
    p = argparse.ArgumentParser(
        prog="python3 -m analysis",
        description="Yield locus, shear band and ring-shear-tester numbers of split-bottom "
        "run directories (docs/RUN_DIRECTORY.md). See analysis/README.md.",
    )
    p.add_argument("runs", nargs="*", metavar="RUN_DIR", help="run directories; two or more switch to comparison mode")
    p.add_argument(
        "--compare",
        nargs="+",
        metavar="RUN_DIR",
        default=[],
        help="comparison mode over these run directories (after any positional "
        "ones); the first run listed is the reference, e.g. "
        "--compare OUR_RUN YADE_RUN",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="output folder (one run: default the run directory; comparison: "
        "default <parent of the first run>/comparison)",
    )
    p.add_argument(
        "--labels", nargs="+", metavar="LABEL", help="names of the runs in the comparison (default host:dirname)"
    )
    p.add_argument("--no-per-run", action="store_true", help="comparison mode: do not write each run's own report")
    p.add_argument(
        "--gamma-dot-c",
        type=_positive,
        metavar="1/s",
        help="strain-rate threshold of the yield locus (default 0.12 1/s x "
        "f_rotation / 0.01 1/s, doubled if the field has no 1/2)",
    )
    p.add_argument(
        "--wall-margin",
        type=_non_negative,
        metavar="m",
        help="exclude bins closer than this to walls and bottom (default 2w)",
    )
    p.add_argument(
        "--nu-surface",
        type=_fraction,
        default=0.3,
        metavar="NU",
        help="volume fraction marking the free surface (default 0.3)",
    )
    p.add_argument(
        "--mu-reference",
        type=_positive,
        default=0.15,
        metavar="MU",
        help="reference line in the yield-locus figure (default 0.15, paper)",
    )
    p.add_argument(
        "--depths",
        type=_fraction,
        nargs="+",
        default=[0.25, 0.5, 0.75],
        metavar="F",
        help="consolidation levels as depth/H below the surface " "(default 0.25 0.5 0.75)",
    )
    p.add_argument(
        "--rst-locus",
        choices=LOCUS_CHOICES,
        default="linear",
        help="locus for the ring-shear-tester numbers (default linear: " "tau = c + m p)",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    return p


def main(argv=None):
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    dirs = list(args.runs) + list(args.compare)
    if not dirs:
        parser.error("give at least one RUN_DIR")
    comparison = len(dirs) > 1 or bool(args.compare)
    if comparison and len(dirs) < 2:
        parser.error("--compare needs at least two run directories")
    if args.labels and len(args.labels) != len(dirs):
        parser.error(f"--labels has {len(args.labels)} names for {len(dirs)} runs")
    opts = AnalysisOptions(
        gamma_dot_c=args.gamma_dot_c,
        wall_margin=args.wall_margin,
        nu_surface=args.nu_surface,
        mu_reference=args.mu_reference,
        depth_fractions=tuple(args.depths),
        rst_locus=args.rst_locus,
        figures=not args.no_figures,
    )
    try:
        runs = [load_run(d) for d in dirs]
    except AnalysisInputError as exc:
        print(f"analysis: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    analyses = [analyse(r, opts) for r in runs]
    say = (lambda *a: None) if args.quiet else print
    if not comparison or not args.no_per_run:
        for a in analyses:
            out = args.out if not comparison else None
            paths = write_run_outputs(a, out)
            s = a.summary
            say(
                f"{a.run.path}: mu_macro = {fmt_or_none(s['mu_macro'])}, R_c_surface = "
                f"{fmt_or_none(s['R_c_surface'])} m, {len(paths)} files written to "
                f"{out or a.run.path}"
            )
    if comparison:
        out = args.out or default_out_dir(dirs)
        write_comparison(analyses, out, args.labels, figures=not args.no_figures, mu_reference=args.mu_reference)
        say(f"comparison of {len(analyses)} runs written to {out}/comparison.md")
    return 0


def fmt_or_none(x):
    """Short number for the console."""
    return "undefined" if x is None or not math.isfinite(x) else f"{x:.5g}"
