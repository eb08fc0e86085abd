"""``python3 -m analysis.paper_figures --group LABEL RUN_DIR [RUN_DIR ...] [--group ...] --out DIR``.

The paper's Fig. 1 and Fig. 2 from our run directories, for one or more groups of runs side by side
(e.g. the ``paper`` and the ``reduced`` preset), one row per kc/kp:

- fig1.png: per group the top view and the front view of the mobile particles coloured by their
  displacement per second r dφ/dt in the paper's classes ≤ 0.5, ≤ 2, ≤ 4, > 4 mm/s, the limits
  scaled by f_rotation / 0.01 1/s for another drive (:func:`analysis.plots.displacement_classes`);
- fig2.png: per group the yield locus |τ| against p coloured by strain-rate class, the paper's line
  μ = 0.15 and the fit τ = μ p through the origin (:func:`analysis.plots.draw_yield_locus`);
- paper_figures.md and paper_figures.json: per group and kc/kp the run directory, preset, drive,
  mobile particles, averaging window, μ_macro, and the surface band's R_c and W.

A (group, kc/kp) without a run is a blank cell marked "no run". Bad input: one line on stderr, exit
status 2, nothing written (the output folder is created only after every run is loaded and checked).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402
import numpy as np  # noqa: E402

from .errors import AnalysisInputError  # noqa: E402
from .locus import MU_REFERENCE  # noqa: E402
from .rundir import KIND_MOBILE  # noqa: E402
from .output import dumps_json, write_files  # noqa: E402
from .pipeline import AnalysisOptions, analyse  # noqa: E402
from .plots import (  # noqa: E402
    MM,
    displacement_legend,
    draw_front_view,
    draw_top_view,
    draw_yield_locus,
    fit_particle_markers,
    png_bytes,
)
from .rundir import PAPER_F_ROTATION, load_run  # noqa: E402

PROG = "python3 -m analysis.paper_figures"
EXIT_BAD_INPUT = 2
#: runs per group: the paper's Fig. 1 and Fig. 2 have three materials; up to six rows are readable.
MAX_RUNS_PER_GROUP = 6
#: kc/kp values closer than this are the same material (one row).
KC_TOLERANCE = 1e-9
#: Fig. 1 panel widths (top view, front view), row and header heights [inch]; the same for Fig. 2.
FIG1_TOP_WIDTH, FIG1_FRONT_WIDTH, FIG1_ROW_HEIGHT, FIG1_HEADER_HEIGHT = 3.6, 4.6, 2.4, 0.8
FIG2_WIDTH, FIG2_ROW_HEIGHT, FIG2_HEADER_HEIGHT = 5.0, 3.9, 0.3
#: resolution of the PNGs [dots per inch] (the size in pixels is the figure size times this).
DPI = 110
FIGURE_NAMES = {"fig1": "fig1.png", "fig2": "fig2.png"}


class BadInput(Exception):
    """Bad command-line input; the message is the one line printed on stderr."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, no usage dump
        sys.stderr.write(f"{PROG}: error: {message}\n")
        sys.exit(EXIT_BAD_INPUT)


@dataclass
class Panel:
    """One run of a group: the directory as given, the loaded run and its analysis."""

    run_dir: str
    run: object
    analysis: object

    @property
    def kc_ratio(self):
        return self.run.kc_ratio


@dataclass
class Group:
    """A labelled set of runs, ordered by kc/kp (config.json ``kc_ratio``)."""

    label: str
    panels: list = field(default_factory=list)

    def at(self, kc):
        """The panel of kc/kp = ``kc``, or None."""
        return next((p for p in self.panels if abs(p.kc_ratio - kc) <= KC_TOLERANCE), None)

    def header(self):
        """Column header: the label, the preset(s) and the drive(s), marked when not the paper's."""
        presets = "/".join(sorted({str(p.run.config.get("preset") or "?") for p in self.panels}))
        drives = sorted({float(p.run.config["f_rotation"]) for p in self.panels})
        text = f"{self.label}: preset {presets}, f_rotation = {'/'.join(f'{f:g}' for f in drives)} 1/s"
        if any(abs(f / PAPER_F_ROTATION - 1) > 1e-9 for f in drives):
            text += f" (paper: {PAPER_F_ROTATION:g} 1/s)"
        return text


def build_parser():
    p = _Parser(
        prog=PROG,
        description="The paper's Fig. 1 (top and front views coloured by displacement per second) and Fig. 2 "
        "(yield locus by strain-rate class) from split-bottom run directories, one row per kc/kp, groups side "
        "by side. See analysis/README.md.",
    )
    p.add_argument(
        "--group",
        nargs="+",
        action="append",
        default=[],
        metavar=("LABEL", "RUN_DIR"),
        help=f"a group: its label, then 1 to {MAX_RUNS_PER_GROUP} run directories (each with particles.npz), "
        "at most one per kc_ratio; repeat for more groups",
    )
    p.add_argument("--out", required=True, metavar="OUT_DIR", help="output folder (created if absent)")
    return p


def _same_kc(a, b):
    return abs(a - b) <= KC_TOLERANCE


def _as_given(path):
    """The run directory as given on the command line; an absolute one relative to the working
    directory, so the report reads the same on any machine."""
    return os.path.relpath(path) if os.path.isabs(path) else os.path.normpath(path)


def check_groups(specs, out):
    """Every check that needs no run loaded: the groups' sizes and labels, and --out."""
    if not specs:
        raise BadInput(
            f"--group: none given; give at least one, as --group LABEL RUN_DIR [RUN_DIR ...] "
            f"(1 to {MAX_RUNS_PER_GROUP} run directories)"
        )
    seen = set()
    for label, *dirs in specs:
        if label in seen:
            raise BadInput(f"--group {label}: the label is given twice; each group needs its own label")
        seen.add(label)
        if os.path.isfile(os.path.join(label, "config.json")):
            raise BadInput(
                f"--group {label}: the first word of a group is its label, not a run directory; "
                f"give --group LABEL RUN_DIR [RUN_DIR ...]"
            )
        if not dirs:
            raise BadInput(f"--group {label}: no run directory; a group takes 1 to {MAX_RUNS_PER_GROUP}")
        if len(dirs) > MAX_RUNS_PER_GROUP:
            raise BadInput(f"--group {label}: {len(dirs)} run directories; a group takes 1 to {MAX_RUNS_PER_GROUP}")
    if os.path.exists(out) and not os.path.isdir(out):
        raise BadInput(f"--out {out}: exists and is not a directory; give a new or an existing directory")


def load_groups(specs, out):
    """Load, check and analyse every run; returns [Group] in command-line order.

    Raises:
        BadInput: see :func:`check_groups`; a run directory that :func:`analysis.load_run` refuses;
            a run without particles.npz or without a mobile particle in it (Fig. 1 draws them);
            two runs of one group with the same kc_ratio.
    """
    check_groups(specs, out)
    groups = []
    for label, *dirs in specs:
        group = Group(label)
        for d in dirs:
            try:
                run = load_run(d)
            except AnalysisInputError as exc:
                raise BadInput(f"--group {label}: {exc}") from None
            if run.particles is None:
                raise BadInput(
                    f"--group {label}: particles.npz: file not found in {d}; Fig. 1 draws the "
                    "particles, so every run needs its final particle state"
                )
            if not np.any(run.particles["kind"] == KIND_MOBILE):
                raise BadInput(
                    f"--group {label}: particles.npz: no mobile particle (kind 0) in {d}; Fig. 1 "
                    "draws the mobile particles"
                )
            twin = group.at(run.kc_ratio)
            if twin is not None:
                raise BadInput(
                    f"--group {label}: {twin.run_dir} and {d} both have kc_ratio = {run.kc_ratio:g} "
                    "(config.json); a group takes one run per kc_ratio"
                )
            group.panels.append(Panel(_as_given(d), run, None))
        groups.append(group)
    for group in groups:
        group.panels.sort(key=lambda p: p.kc_ratio)
        for panel in group.panels:
            panel.analysis = analyse(panel.run, AnalysisOptions(figures=False))
    return groups


def kc_rows(groups):
    """Every kc/kp present in any group, ascending (one figure row each)."""
    rows = []
    for kc in sorted(p.kc_ratio for g in groups for p in g.panels):
        if not rows or not _same_kc(rows[-1], kc):
            rows.append(kc)
    return rows


def _kc_label(kc):
    return f"kc/kp = {kc:g}"


def _legend_title(drive_ratio, f_rotation):
    """Title of the displacement-class legend; names the scaling when the drive is not the paper's."""
    if abs(drive_ratio - 1) <= 1e-9:
        return f"r dφ per second (paper's drive, f_rotation = {f_rotation:g} 1/s)"
    return f"r dφ per second (paper's limits × {drive_ratio:g}: f_rotation = {f_rotation:g} 1/s)"


def _blank(ax, row_label=None):
    """A cell without a run: no ticks, no frame, "no run" in its middle (and the row label)."""
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    ax.text(0.5, 0.5, "no run", ha="center", va="center", fontsize=10, color="0.4", transform=ax.transAxes)
    if row_label:
        ax.set_ylabel(row_label)


def _header(fig, cell, group, legends=False):
    """The header cell above a group's columns: its label, preset and drive and, for Fig. 1, the legend
    of the displacement classes at each drive of the group."""
    ax = fig.add_subplot(cell)
    ax.axis("off")
    ax.set_title(group.header(), fontsize=10)
    if legends:
        drives = sorted({(p.run.drive_ratio, float(p.run.config["f_rotation"])) for p in group.panels})
        for i, (ratio, f) in enumerate(drives):
            leg = displacement_legend(
                ax,
                ratio,
                _legend_title(ratio, f),
                loc="center",
                bbox_to_anchor=((i + 0.5) / len(drives), 0.5),
                ncol=4 if len(drives) == 1 else 2,
                fontsize=8,
                title_fontsize=8,
            )
            ax.add_artist(leg)
    return ax


def fig1_size(n_rows, n_groups):
    """Fig. 1 size [inch]: two panels (top, front) per group, a header and one row per kc/kp."""
    return n_groups * (FIG1_TOP_WIDTH + FIG1_FRONT_WIDTH), FIG1_HEADER_HEIGHT + n_rows * FIG1_ROW_HEIGHT


def fig2_size(n_rows, n_groups):
    """Fig. 2 size [inch]: a header and one panel per group and kc/kp."""
    return n_groups * FIG2_WIDTH, FIG2_HEADER_HEIGHT + n_rows * FIG2_ROW_HEIGHT


def figure1(groups, rows):
    """Top and front views (paper Fig. 1): rows kc/kp, per group the columns top view, front view.

    One grid for the whole figure, so the rows of every group line up; the header row holds each
    group's label, preset, drive and the legend of its displacement classes."""
    width, height = fig1_size(len(rows), len(groups))
    fig = Figure(figsize=(width, height), layout="constrained")
    grid = fig.add_gridspec(
        len(rows) + 1,
        2 * len(groups),
        width_ratios=[FIG1_TOP_WIDTH, FIG1_FRONT_WIDTH] * len(groups),
        height_ratios=[FIG1_HEADER_HEIGHT] + [FIG1_ROW_HEIGHT] * len(rows),
    )
    drawn = []
    for gi, group in enumerate(groups):
        _header(fig, grid[0, slice(2 * gi, 2 * gi + 2)], group, legends=True)
        for ri, kc in enumerate(rows):
            top, front = fig.add_subplot(grid[ri + 1, 2 * gi]), fig.add_subplot(grid[ri + 1, 2 * gi + 1])
            row_label = _kc_label(kc) if gi == 0 else None
            panel = group.at(kc)
            if panel is None:
                _blank(top, row_label)
                _blank(front)
                continue
            drawn.append(draw_top_view(top, fig, panel.run, legend=False))
            drawn.append(draw_front_view(front, fig, panel.run, legend=False))
            for ax in (top, front):
                ax.title.set_fontsize(9)
                ax.xaxis.label.set_fontsize(8)
                ax.yaxis.label.set_fontsize(8)
                ax.tick_params(labelsize=7)
            if row_label:
                top.set_ylabel(f"{row_label}\ny [mm]", fontsize=9)
    fit_particle_markers(fig, drawn)  # marker diameter = particle diameter at the final layout
    return fig


def figure2(groups, rows, mu_reference=MU_REFERENCE):
    """Yield loci (paper Fig. 2): rows kc/kp, one column per group; the panels of a row share their axes."""
    width, height = fig2_size(len(rows), len(groups))
    fig = Figure(figsize=(width, height), layout="constrained")
    grid = fig.add_gridspec(
        len(rows) + 1, len(groups), height_ratios=[FIG2_HEADER_HEIGHT] + [FIG2_ROW_HEIGHT] * len(rows)
    )
    for gi, group in enumerate(groups):
        _header(fig, grid[0, gi], group)
    for ri, kc in enumerate(rows):
        row = [(fig.add_subplot(grid[ri + 1, gi]), g.at(kc)) for gi, g in enumerate(groups)]
        p_max = max(
            (
                float(np.max(p.analysis.locus.points["p"]))
                for _, p in row
                if p is not None and p.analysis.locus.points["p"].size
            ),
            default=1.0,
        )
        y_top = [1.0]
        for gi, (ax, panel) in enumerate(row):
            row_label = _kc_label(kc) if gi == 0 else None
            if panel is None:
                _blank(ax, row_label)
                continue
            loc = panel.analysis.locus
            draw_yield_locus(
                ax,
                loc,
                mu_reference,
                f"{_kc_label(kc)}: {loc.n_used} bins with γ̇ ≥ γ̇_c = {loc.gamma_dot_c:.3g} 1/s",
                fits=("origin",),
                p_max=p_max,
            )
            ax.title.set_fontsize(9)
            if row_label:
                ax.set_ylabel(f"{row_label}\n|τ| [Pa]")
            y_top.append(ax.get_ylim()[1])
        for ax, panel in row:  # one scale per row, so the groups compare at a glance
            if panel is not None:
                ax.set_xlim(0, p_max * 1.05)
                ax.set_ylim(0, max(y_top))
    return fig


def _num(x):
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def _pm(v, e, scale=1.0, decimals=4):
    """``v ± e`` (both times ``scale``) with a fixed number of decimals; "–" when v is undefined."""
    if not _num(v):
        return "–"
    if not _num(e):
        return f"{v * scale:.{decimals}f}"
    return f"{v * scale:.{decimals}f} ± {e * scale:.{decimals}f}"


def entries(groups, rows):
    """paper_figures.json content: per group, per kc/kp row, the run and its numbers (SI)."""
    out = {
        "figures": dict(FIGURE_NAMES),
        "units": "SI: f_rotation [1/s], t_start/t_end [s], gamma_dot_c [1/s], R_c_surface and W_surface [m]",
        "mu_reference": MU_REFERENCE,
        "kc_ratios": rows,
        "groups": [],
    }
    for group in groups:
        g = {"label": group.label, "header": group.header(), "runs": [], "missing_kc_ratios": []}
        for ri, kc in enumerate(rows):
            panel = group.at(kc)
            if panel is None:
                g["missing_kc_ratios"].append(kc)
                continue
            run, s = panel.run, panel.analysis.summary
            g["runs"].append(
                {
                    "kc_ratio": run.kc_ratio,
                    "row": ri + 1,
                    "run_dir": panel.run_dir,
                    "preset": run.config.get("preset"),
                    "f_rotation": float(run.config["f_rotation"]),
                    "drive_ratio": run.drive_ratio,
                    "n_mobile": int(np.count_nonzero(run.particles["kind"] == KIND_MOBILE)),
                    "t_start": run.metadata.get("t_start"),
                    "t_end": run.metadata.get("t_end"),
                    "gamma_dot_c": s["gamma_dot_c"],
                    "n_locus_points": s["n_locus_points"],
                    "mu_macro": s["mu_macro"],
                    "mu_macro_err": s["mu_macro_err"],
                    "R_c_surface": s["R_c_surface"],
                    "R_c_surface_err": s["R_c_surface_err"],
                    "R_c_surface_inside": s["R_c_surface_inside"],
                    "W_surface": s["W_surface"],
                    "W_surface_err": s["W_surface_err"],
                }
            )
        out["groups"].append(g)
    return out


def report(data):
    """paper_figures.md: what the figures show, the figures, and a table per group."""
    fig1, fig2 = data["figures"]["fig1"], data["figures"]["fig2"]
    lines = [
        "# The paper's Fig. 1 and Fig. 2 from our runs",
        "",
        "Fig. 1: top view (drawn from the bottom up: the free surface is seen) and front view (perpendicular to "
        "the wedge's first periodic face) of the mobile particles, coloured by their displacement per second "
        "r dφ/dt over the averaging window: ≤ 0.5, ≤ 2, ≤ 4, > 4 mm/s (blue, green, orange, red) at the paper's "
        f"f_rotation = {PAPER_F_ROTATION:g} 1/s, the limits scaled by f_rotation / {PAPER_F_ROTATION:g} 1/s "
        "for another drive (the legend says so).",
        "",
        "Fig. 2: |τ| against p of the bulk bins, coloured by strain-rate class γ̇ ≥ {0.5, 1, 2, 4} γ̇_c (the "
        f"grey 0.5 class is not fitted), the paper's line μ = {data['mu_reference']:g} and the fit τ = μ p "
        "through the origin of the bins with γ̇ ≥ γ̇_c (μ_macro ± its error: OLS × the kernel correlation "
        "factor, analysis/README.md). The panels of a row share their axes.",
        "",
        "R_c and W: the erf fit of ω/Ω_o in the slab below the free surface (analysis/README.md); "
        '"outside" marks a centre outside the fitted range (no step inside the cell). N mobile: the '
        "kind-0 particles of particles.npz. t_avg: the averaging window of fields.npz (t_start – t_end).",
        "",
        f"![Fig. 1: top and front views]({fig1})",
        "",
        f"![Fig. 2: yield loci]({fig2})",
    ]
    for g in data["groups"]:
        lines += [
            "",
            f"## {g['label']}",
            "",
            g["header"] + ".",
            "",
            "| kc/kp | run directory | preset | f_rotation [1/s] | N mobile | t_avg [s] | μ_macro | "
            "R_c [mm] | W [mm] | panels |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        by_kc = {r["row"]: r for r in g["runs"]}
        for ri, kc in enumerate(data["kc_ratios"], start=1):
            r = by_kc.get(ri)
            if r is None:
                lines.append(f"| {kc:g} | no run | | | | | | | | |")
                continue
            window = f"{r['t_start']:g} – {r['t_end']:g}" if _num(r["t_start"]) and _num(r["t_end"]) else "–"
            rc = _pm(r["R_c_surface"], r["R_c_surface_err"], MM, 2)
            if not r["R_c_surface_inside"] and rc != "–":
                rc += " (outside)"
            lines.append(
                f"| {kc:g} | `{r['run_dir']}` | {r['preset'] or '–'} | {r['f_rotation']:g} | {r['n_mobile']} | "
                f"{window} | {_pm(r['mu_macro'], r['mu_macro_err'])} | {rc} | "
                f"{_pm(r['W_surface'], r['W_surface_err'], MM, 2)} | [Fig. 1]({fig1}) row {ri}, "
                f"[Fig. 2]({fig2}) row {ri} |"
            )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        groups = load_groups(args.group, args.out)
    except BadInput as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    rows = kc_rows(groups)
    data = entries(groups, rows)
    files = {
        FIGURE_NAMES["fig1"]: png_bytes(figure1(groups, rows), dpi=DPI),
        FIGURE_NAMES["fig2"]: png_bytes(figure2(groups, rows), dpi=DPI),
        "paper_figures.md": report(data),
        "paper_figures.json": dumps_json(data),
    }
    write_files(Path(args.out), files)
    n = sum(len(g.panels) for g in groups)
    print(f"[analysis.paper_figures] {n} runs in {len(groups)} groups, {len(rows)} kc/kp rows -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
