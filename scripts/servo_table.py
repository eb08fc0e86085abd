#!/usr/bin/env python3
"""How well the element test's servo holds sigma_yy: for each run directory of
scenarios/simple_shear.py, the mean, standard deviation, minimum and maximum of the sampled
sigma_yy over the steady window (strain >= the run's steady_strain), against the target p0, with
the servo's gain and the steady-state mu, mu_yy and coordination number of summary.json.

    /usr/bin/python3 scripts/servo_table.py RUN_DIR... [--out TABLE.md]
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scenarios"))
import simple_shear as ss  # noqa: E402


def row(run_dir: Path) -> dict:
    cfg = json.loads((run_dir / "config.json").read_text())["parameters"]
    summary = json.loads((run_dir / "summary.json").read_text())
    with open(run_dir / "timeseries.csv") as f:
        samples = list(csv.DictReader(f))
    strain = np.array([float(r["strain"]) for r in samples])
    syy = np.array([float(r["sigma_yy"]) for r in samples])[strain >= cfg["steady_strain"]]
    return dict(
        run=run_dir.name,
        k1=cfg["k1"],
        gain=ss.servo_gain(cfg),
        target=cfg["pressure"],
        syy_mean=float(syy.mean()),
        syy_std=float(syy.std()),
        syy_min=float(syy.min()),
        syy_max=float(syy.max()),
        mu=summary["mu"]["mean"],
        mu_err=summary["mu"]["stderr"],
        inertial_number=summary["inertial_number"],
        coordination=summary["coordination"]["mean"],
    )


def table(rows: list[dict]) -> str:
    lines = [
        "| run | k1 [N/m] | gain [1/(Pa s)] | p0 [Pa] | sigma_yy mean | std | min | max | I | mu | Z |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['run']} | {r['k1']:g} | {r['gain']:.3g} | {r['target']:g} | {r['syy_mean']:.1f} | "
            f"{r['syy_std']:.1f} | {r['syy_min']:.0f} | {r['syy_max']:.0f} | {r['inertial_number']:.4f} | "
            f"{r['mu']:.4f} ± {r['mu_err']:.4f} | {r['coordination']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="servo_table.py", description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run directories of scenarios/simple_shear.py")
    ap.add_argument("--out", type=Path, help="write the table (Markdown) and TABLE.json here")
    ns = ap.parse_args(argv)
    missing = [str(d) for d in ns.runs if not (d / "summary.json").is_file()]
    if missing:
        print(
            f"servo_table.py: runs = {', '.join(missing)} is invalid: must be finished run directories "
            "(with summary.json)",
            file=sys.stderr,
        )
        return 2
    rows = [row(d) for d in ns.runs]
    text = table(rows)
    if ns.out:
        ns.out.write_text(text)
        ns.out.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
