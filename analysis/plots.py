"""Figures (matplotlib, Agg, no pyplot state). Each ``plot_*`` returns a Figure; each ``draw_*``
draws one panel into a given Axes (the single-run figures and :mod:`analysis.paper_figures` share
them); :func:`png_bytes` renders a Figure. Lengths are shown in mm, everything else in SI."""

import io
import math

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
import numpy as np  # noqa: E402

from .band import erf_profile  # noqa: E402
from .rundir import KIND_MOBILE  # noqa: E402

MM = 1e3
#: Fig. 1 colours of the displacement-per-second classes.
DISPLACEMENT_COLOURS = ("tab:blue", "tab:green", "tab:orange", "tab:red")
#: Fig. 1 class limits at f_o = 0.01 1/s [m/s].
DISPLACEMENT_LIMITS = (0.5e-3, 2e-3, 4e-3)
CLASS_COLOURS = ("0.7", "tab:blue", "tab:green", "tab:red", "tab:purple", "tab:brown")


def png_bytes(fig, dpi=110):
    """Render ``fig`` to PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _fmt_class(g):
    return f"{g:.3g}"


def draw_yield_locus(ax, locus, mu_reference=0.15, title="", fits=("origin", "linear", "quadratic"), p_max=None):
    """Draw |tau| against p coloured by strain-rate class into ``ax`` (paper Fig. 2).

    Classes below gamma_dot_c are grey and marked "not fitted"; the line mu_reference p and the
    fitted loci named in ``fits`` ("origin": tau = mu p with mu +- its error, "linear": tau = c + m p,
    "quadratic": tau = mu p + b p^2) are drawn from p = 0 to 1.05 p_max (default: the largest p of
    the locus)."""
    pts = locus.points
    th = locus.class_thresholds
    for k, g in enumerate(th):
        sel = pts["class_index"] == k
        if not np.any(sel):
            continue
        used = g >= locus.gamma_dot_c * (1 - 1e-12)
        colour = CLASS_COLOURS[k % len(CLASS_COLOURS)] if used else "0.75"
        label = f"γ̇ ≥ {_fmt_class(g)} 1/s" + ("" if used else " (not fitted)")
        ax.scatter(pts["p"][sel], pts["tau"][sel], s=8, c=colour, label=label, alpha=0.8, lw=0)
    if p_max is None:
        p_max = float(np.max(pts["p"])) if pts["p"].size else 1.0
    pp = np.linspace(0, p_max * 1.05, 100)
    ax.plot(pp, mu_reference * pp, "k-", lw=1.2, label=f"μ = {mu_reference:g} (paper)")
    if "origin" in fits and locus.origin.ok:
        mu = locus.origin.params["mu"]
        ax.plot(pp, mu * pp, "r--", lw=1.2, label=f"fit τ = μp, μ = {mu:.4f} ± {locus.origin.errors['mu']:.4f}")
    if "linear" in fits and locus.linear.ok:
        ax.plot(
            pp, locus.linear.predict(pp), "m:", lw=1.2, label=f"fit τ = c + mp, m = {locus.linear.params['slope']:.4f}"
        )
    if "quadratic" in fits and locus.quadratic.ok:
        ax.plot(
            pp,
            locus.quadratic.predict(pp),
            "c-.",
            lw=1.0,
            label=f"fit τ = μp + bp², b = {locus.quadratic.params['b']:.3g} 1/Pa",
        )
    ax.set_xlabel("p [Pa]")
    ax.set_ylabel("|τ| [Pa]")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_title(title or "yield locus")
    ax.legend(fontsize=7, loc="upper left")


def plot_yield_locus(locus, mu_reference=0.15, title=""):
    """|tau| against p coloured by strain-rate class, with mu_reference p and the fits."""
    fig = Figure(figsize=(6.4, 4.8))
    draw_yield_locus(fig.add_subplot(), locus, mu_reference, title)
    fig.tight_layout()
    return fig


def plot_field_maps(run, band, mask, gamma_dot_c, nu_surface=0.3):
    """(r, z) maps of omega/Omega_o, strain rate, p and mu = |tau|/p."""
    f = run.fields
    r, z = run.r * MM, run.z * MM
    outside = f["volume_fraction"] < nu_surface
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.abs(f["tau"]) / f["p"]
    maps = [
        ("ω/Ω_o [1]", f["omega"] / run.omega_drive, (0, 1)),
        ("γ̇ [1/s]", f["strain_rate"], None),
        ("p [Pa]", f["p"], None),
        ("μ = |τ|/p [1]", mu, (0, 0.5)),
    ]
    fig = Figure(figsize=(10, 6.5))
    for n, (label, data, lim) in enumerate(maps):
        ax = fig.add_subplot(2, 2, n + 1)
        d = np.ma.masked_where(outside | ~np.isfinite(data), data)
        kw = {} if lim is None else {"vmin": lim[0], "vmax": lim[1]}
        im = ax.pcolormesh(r, z, d.T, shading="nearest", cmap="viridis", **kw)
        fig.colorbar(im, ax=ax, label=label)
        if n == 0:
            good = [s for s in band.slabs if s.centre_inside]  # extrapolated ones lie off the map
            if good:
                ax.plot([s.R_c * MM for s in good], [s.z * MM for s in good], "w.", ms=3, label="R_c(z)")
                ax.legend(fontsize=7, loc="lower left")
        inside = data[~outside & np.isfinite(data)]
        if n == 1 and inside.size and inside.min() < gamma_dot_c < inside.max():
            ax.contour(r, z, np.where(outside, np.nan, data).T, levels=[gamma_dot_c], colors="w", linewidths=0.8)
        if n == 3:
            ax.contour(r, z, mask.T.astype(float), levels=[0.5], colors="w", linewidths=0.6)
        ax.set_xlabel("r [mm]")
        ax.set_ylabel("z [mm]")
        ax.set_title(label.split(" [")[0], fontsize=9)
    fig.suptitle("time-averaged fields (white: R_c(z) / γ̇ = γ̇_c / bulk region)", fontsize=9)
    fig.tight_layout()
    return fig


def plot_surface_profile(run, band, mask):
    """omega/Omega_o against r in the surface slab, with the erf fit."""
    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.add_subplot()
    s = band.surface
    if band.surface_index >= 0:
        k = int(np.argmin(np.abs(run.z - s.z)))
        sel = mask[:, k]
        ax.plot(
            run.r[sel] * MM,
            run.fields["omega"][sel, k] / run.omega_drive,
            "ko",
            ms=3,
            label=f"data, z = {s.z * MM:.1f} mm",
        )
        rr = np.linspace(run.r[0], run.r[-1], 300)
        ax.plot(
            rr * MM,
            erf_profile(rr, s.R_c, s.W),
            "r-",
            label=f"erf fit: R_c = {s.R_c * MM:.2f} ± {s.R_c_err * MM:.2f} mm, "
            f"W = {s.W * MM:.2f} ± {s.W_err * MM:.2f} mm",
        )
        ax.axvline(s.R_c * MM, color="r", lw=0.6)
    if math.isfinite(band.R_c_fenistein):
        ax.axvline(
            band.R_c_fenistein * MM,
            color="b",
            ls="--",
            lw=0.8,
            label=f"Fenistein–van Hecke R_c = {band.R_c_fenistein * MM:.1f} mm",
        )
    ax.axvline(float(run.geometry["r_split"]) * MM, color="0.5", ls=":", lw=0.8, label="split R_s")
    ax.set_xlabel("r [mm]")
    ax.set_ylabel("ω/Ω_o [1]")
    ax.set_ylim(-0.05, 1.1)
    ax.set_title("surface angular-velocity profile")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def plot_band(run, band):
    """R_c(z) and W(z) with their standard errors."""
    fig = Figure(figsize=(9, 4.2))
    good = [s for s in band.slabs if s.centre_inside and math.isfinite(s.R_c_err)]
    out = [s for s in band.slabs if s.ok and not s.centre_inside]
    z = np.array([s.z for s in good]) * MM
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    if good:
        ax1.errorbar([s.R_c * MM for s in good], z, xerr=[s.R_c_err * MM for s in good], fmt="o", ms=3, label="R_c(z)")
        ax2.errorbar(
            [s.W * MM for s in good],
            z,
            xerr=[s.W_err * MM for s in good],
            fmt="o",
            ms=3,
            color="tab:green",
            label="W(z)",
        )
    if out:  # no step inside the cell: drawn at the edge of the fitted range, hollow
        ax1.plot(
            [min(max(s.R_c, s.r_min), s.r_max) * MM for s in out],
            [s.z * MM for s in out],
            "o",
            ms=4,
            mfc="none",
            color="0.5",
            label=f"extrapolated ({len(out)} slabs), shown at the range's edge",
        )
    ax1.axvline(float(run.geometry["r_split"]) * MM, color="0.5", ls=":", label="R_s")
    if math.isfinite(band.R_c_fenistein) and math.isfinite(band.fill_height):
        ax1.plot([band.R_c_fenistein * MM], [band.fill_height * MM], "b*", ms=10, label="Fenistein–van Hecke (surface)")
    if band.surface.centre_inside:
        ax1.plot([band.surface.R_c * MM], [band.surface.z * MM], "rs", ms=6, mfc="none", label="surface slab")
    for ax, xl in ((ax1, "R_c [mm]"), (ax2, "W [mm]")):
        if math.isfinite(band.fill_height):
            ax.axhline(band.fill_height * MM, color="0.6", lw=0.6, ls="--")
        ax.set_xlabel(xl)
        ax.set_ylabel("z [mm]")
        ax.legend(fontsize=7)
    ax1.set_title("band centre")
    ax2.set_title("band width")
    fig.tight_layout()
    return fig


def displacement_classes(disp, drive_ratio=1.0):
    """Class index 0..3 of |displacement per second| [m/s]: <= 0.5, <= 2, <= 4, > 4 mm/s
    at the paper's drive, the limits scaled by ``drive_ratio``."""
    lim = np.asarray(DISPLACEMENT_LIMITS) * drive_ratio
    return np.searchsorted(lim, np.abs(np.asarray(disp, dtype=float)), side="left")


def displacement_legend(ax, drive_ratio, title="r dφ per second", **legend_kw):
    """Legend of the Fig. 1 displacement classes in ``ax``, the limits scaled by ``drive_ratio``
    (:func:`displacement_classes`); ``legend_kw`` overrides the placement (default upper right).
    Returns the Legend."""
    lim = [x * drive_ratio * MM for x in DISPLACEMENT_LIMITS]
    labels = [f"≤ {lim[0]:.3g} mm/s", f"≤ {lim[1]:.3g} mm/s", f"≤ {lim[2]:.3g} mm/s", f"> {lim[2]:.3g} mm/s"]
    handles = [Line2D([], [], marker="o", ls="", color=c) for c in DISPLACEMENT_COLOURS]
    kw = dict(fontsize=7, loc="upper right", title=title, title_fontsize=7)
    kw.update(legend_kw)
    return ax.legend(handles, labels, **kw)


def _marker_sizes(ax, fig, radius, span):
    width_pt = fig.get_figwidth() * 72 * ax.get_position().width
    return (2 * radius / span * width_pt) ** 2


def _mobile(run):
    """Positions [m], radii [m] and Fig. 1 colours of the mobile particles (kind 0)."""
    pa = run.particles
    mob = pa["kind"] == KIND_MOBILE
    cls = displacement_classes(pa["displacement_per_second"][mob], run.drive_ratio)
    return pa["position"][mob], pa["radius"][mob], np.asarray(DISPLACEMENT_COLOURS)[cls]


def draw_top_view(ax, fig, run, legend=True, legend_title="r dφ per second"):
    """Top view (x, y) of the mobile particles into ``ax``, drawn from the bottom up so the free
    surface is what is seen, coloured by :func:`displacement_classes`. Marker diameters are the
    particle diameters at the width ``ax`` has in ``fig`` now (:func:`fit_particle_markers` sets
    them at the final layout). Returns the scatter collection, with the particle radii [m] in draw
    order as its ``particle_radius``."""
    pos, rad, colours = _mobile(run)
    ax.set_aspect("equal")
    order = np.argsort(pos[:, 2])
    span = max(np.ptp(pos[:, 0]), np.ptp(pos[:, 1]), 1e-9) * 1.05
    sizes = _marker_sizes(ax, fig, rad[order], span)
    coll = ax.scatter(pos[order, 0] * MM, pos[order, 1] * MM, s=sizes, c=colours[order], lw=0)
    coll.particle_radius = rad[order]
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title("top view")
    if legend:
        displacement_legend(ax, run.drive_ratio, legend_title)
    return coll


def draw_front_view(ax, fig, run, legend=True, legend_title="r dφ per second"):
    """Front view of the wedge into ``ax``: seen perpendicular to its first periodic face
    phi = phi_min, the particles nearest to that face drawn last, coloured by
    :func:`displacement_classes`. Returns the scatter collection, as :func:`draw_top_view`."""
    pos, rad, colours = _mobile(run)
    phi = np.arctan2(pos[:, 1], pos[:, 0])
    phi0 = float(np.min(phi))
    along = pos[:, 0] * math.cos(phi0) + pos[:, 1] * math.sin(phi0)
    depth = -pos[:, 0] * math.sin(phi0) + pos[:, 1] * math.cos(phi0)
    ax.set_aspect("equal")
    order = np.argsort(-depth)
    span = max(np.ptp(along), 1e-9) * 1.05
    coll = ax.scatter(
        along[order] * MM, pos[order, 2] * MM, s=_marker_sizes(ax, fig, rad[order], span), c=colours[order], lw=0
    )
    coll.particle_radius = rad[order]
    ax.set_xlabel("distance from the axis along the periodic face [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title("front view")
    if legend:
        displacement_legend(ax, run.drive_ratio, legend_title)
    return coll


def fit_particle_markers(fig, collections):
    """Set the marker diameters of particle scatters (from :func:`draw_top_view` or
    :func:`draw_front_view`) to the particle diameters at the final layout of ``fig``:
    the layout is computed once, then each marker is 2 a times the drawn points per mm of its
    equal-aspect axes."""
    fig.draw_without_rendering()
    for coll in collections:
        ax = coll.axes
        x0, x1 = ax.get_xlim()
        pt_per_mm = ax.get_window_extent().width * 72.0 / fig.dpi / abs(x1 - x0)
        coll.set_sizes((2 * coll.particle_radius * MM * pt_per_mm) ** 2)


def plot_particle_views(run):
    """Top and front views of the mobile particles coloured like the paper's Fig. 1.

    Top: (x, y) drawn from the bottom up, so the free surface is what is seen. Front: the
    wedge seen perpendicular to its first periodic face phi = phi_min, particles nearest to
    that face drawn last. Returns (top_figure, front_figure).
    """
    figs = []
    fig = Figure(figsize=(6.4, 6.0))
    draw_top_view(fig.add_subplot(), fig, run)
    fig.tight_layout()
    figs.append(fig)
    fig = Figure(figsize=(8.0, 3.6))
    draw_front_view(fig.add_subplot(), fig, run)
    fig.tight_layout()
    figs.append(fig)
    return tuple(figs)


def plot_compare_loci(items, mu_reference=0.15):
    """Overlay of the yield loci of several runs; items = [(label, YieldLocus), ...]."""
    fig = Figure(figsize=(6.8, 5.0))
    ax = fig.add_subplot()
    pmax = 1.0
    for n, (label, loc) in enumerate(items):
        colour = f"C{n % 10}"
        p, t = loc.used("p"), loc.used("tau")
        if p.size:
            pmax = max(pmax, float(np.max(p)))
        ax.scatter(p, t, s=6, color=colour, alpha=0.5, lw=0)
        mu = loc.origin.params["mu"]
        txt = f"{label}: μ = {mu:.4f} ± {loc.origin.errors['mu']:.4f}" if loc.origin.ok else f"{label}: no fit"
        ax.plot([], [], "o", color=colour, label=txt)
        if loc.origin.ok:
            pp = np.linspace(0, pmax * 1.05, 50)
            ax.plot(pp, mu * pp, "-", color=colour, lw=1)
    pp = np.linspace(0, pmax * 1.05, 50)
    ax.plot(pp, mu_reference * pp, "k--", lw=1, label=f"μ = {mu_reference:g} (paper)")
    ax.set_xlabel("p [Pa]")
    ax.set_ylabel("|τ| [Pa]")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_title("yield loci (γ̇ ≥ γ̇_c)")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def plot_loci_by_threshold(points, pressure, factors, gamma_dot_c=None, mu_reference=0.15):
    """The sweep's loci at several strain-rate thresholds, one panel per factor of γ̇_c.

    points: [(kc/kp, factor, p, |τ|), ...] (the pressure-class table's point sets);
    pressure: :func:`analysis.results.pressure_classes` output, whose class means
    (mean p, mean |τ|) are drawn as lines over the scatter (the shape of each locus);
    gamma_dot_c: the sweep's γ̇_c [1/s] for the titles (None: factors only)."""
    fig = Figure(figsize=(5.2 * len(factors), 4.8))
    kcs = sorted({kc for kc, *_ in points})
    colours = {kc: f"C{n % 10}" for n, kc in enumerate(kcs)}
    pmax = max((float(np.max(p)) for *_, p, _ in points if len(p)), default=1.0)
    for i, factor in enumerate(factors):
        ax = fig.add_subplot(1, len(factors), i + 1)
        for kc, f, p, tau in sorted(points, key=lambda x: x[0]):
            if f != factor or not len(p):
                continue
            ax.scatter(p, tau, s=5, color=colours[kc], alpha=0.35, lw=0)
            rows = [r for r in pressure.get("rows", []) if r["kc_ratio"] == kc and r["factor"] == f and r["n"]]
            ax.plot(
                [r["mean_p"] for r in rows],
                [r["mean_tau"] for r in rows],
                "o-",
                ms=4,
                color=colours[kc],
                label=f"kc/kp = {kc:g} ({len(p)} bins)",
            )
        pp = np.linspace(0, pmax * 1.05, 50)
        ax.plot(pp, mu_reference * pp, "k--", lw=1, label=f"μ = {mu_reference:g} (paper)")
        ax.set_xlabel("p [Pa]")
        ax.set_ylabel("|τ| [Pa]")
        ax.set_xlim(0, pmax * 1.05)
        ax.set_ylim(bottom=0)
        rate = f" = {factor * gamma_dot_c:.3g} 1/s" if gamma_dot_c else ""
        ax.set_title(f"γ̇ ≥ {factor:g} γ̇_c{rate}; lines: class means")
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def plot_compare_band(items):
    """Overlay of R_c(z) and W(z); items = [(label, ShearBand), ...]."""
    fig = Figure(figsize=(9, 4.2))
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for n, (label, band) in enumerate(items):
        good = [s for s in band.slabs if s.centre_inside]
        z = [s.z * MM for s in good]
        if not good:
            label += " (no band inside the cell)"
        ax1.plot([s.R_c * MM for s in good], z, "o-", ms=3, color=f"C{n % 10}", label=label)
        ax2.plot([s.W * MM for s in good], z, "o-", ms=3, color=f"C{n % 10}", label=label)
    for ax, xl in ((ax1, "R_c [mm]"), (ax2, "W [mm]")):
        ax.set_xlabel(xl)
        ax.set_ylabel("z [mm]")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
