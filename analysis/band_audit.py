"""``python3 -m analysis.band_audit RUN_DIR [--out DIR]``: is the split-bottom |τ|/p the element test's μ?

The element test measures μ = |σ_xy|/p in the frame of its flow (x), gradient (y) and vorticity (z).
The split-bottom locus uses |τ| = √(σ̄_rφ² + σ̄_zφ²) (docs/PHYSICS.md §6.4), the whole shear traction
on the φ direction. In the band's own frame — flow e_φ, gradient n = (D_rφ, D_zφ)/|D| in the (r, z)
plane (§5), vorticity b = e_φ × n — the element test's σ_xy is σ_nφ = σ̄_rφ n_r + σ̄_zφ n_z and
|τ|² = σ_nφ² + σ_bφ²; they agree when the shear traction is aligned with the strain rate
(coaxiality, §11). This module measures, on the locus bins of a run (the bins of
``analysis.locus.yield_locus``):

- μ_macro of |τ| (the published one), of |σ_nφ| and of |σ_nφ|/σ_nn (the element test's μ_yy);
- the angle between the shear traction (σ̄_rφ, σ̄_zφ) and −(D_rφ, D_zφ);
- μ_macro with larger margins to the walls, the bottom and the free surface;
- μ_loc against the local inertial number over every sheared bulk bin (engineering shear rate,
  ×2 for the ½ of §5), the creeping tails included.

Writes band_audit.md and band_audit.json into --out (default the run directory).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from .errors import AnalysisInputError
from .locus import fit_origin, inertial_number, kernel_correlation_factor
from .output import dumps_json, write_files
from .rundir import load_run
from .selection import bulk_mask, default_gamma_dot_c, surface_height

EXIT_BAD_INPUT = 2
R, PHI, Z = 0, 1, 2


def band_frame(run) -> dict:
    """Per bin: n (unit strain-rate direction in (r, z)), σ_nφ, σ_bφ, σ_nn, the misalignment angle
    [rad] and the engineering inertial number."""
    f = run.fields
    s = np.asarray(f["sigma"], float)
    s = 0.5 * (s + np.swapaxes(s, -1, -2))
    omega = np.asarray(f["omega"], float)
    d_r, d_z = np.gradient(omega, run.r, run.z, edge_order=1)
    rr = run.r[:, None]
    D_r, D_z = 0.5 * rr * d_r, 0.5 * rr * d_z  # D_rφ, D_zφ (§5)
    norm = np.hypot(D_r, D_z)
    with np.errstate(invalid="ignore", divide="ignore"):
        n_r, n_z = D_r / norm, D_z / norm
    t_r, t_z = s[..., R, PHI], s[..., Z, PHI]
    s_nphi = t_r * n_r + t_z * n_z
    s_bphi = -t_r * n_z + t_z * n_r
    s_nn = n_r**2 * s[..., R, R] + 2 * n_r * n_z * s[..., R, Z] + n_z**2 * s[..., Z, Z]
    # compression positive: the shear traction points against the strain rate
    angle = np.arctan2(np.abs(s_bphi), -s_nphi)
    half = 2.0 if run.strain_rate_half else 1.0
    p = np.asarray(f["p"], float)
    inertial = inertial_number(half * np.asarray(f["strain_rate"], float), p, run.mean_radius, run.material_density)
    return dict(
        s_nphi=s_nphi,
        s_bphi=s_bphi,
        s_nn=s_nn,
        angle=angle,
        inertial_eng=inertial,
        p=p,
        tau=np.abs(np.asarray(f["tau"], float)),
    )


def locus_mask(run, gamma_dot_c, wall_margin, surface_margin=0.0, nu_surface=0.3):
    """The locus bins of ``analysis.locus.yield_locus`` (γ̇ ≥ γ̇_c, p > 0, bulk), optionally also
    ``surface_margin`` below the local free surface."""
    f = run.fields
    mask = bulk_mask(run, wall_margin, nu_surface)
    sr, p, tau = f["strain_rate"], f["p"], f["tau"]
    mask &= np.isfinite(sr) & np.isfinite(p) & np.isfinite(tau) & (sr >= gamma_dot_c) & (p > 0)
    if surface_margin > 0:
        h = surface_height(run.r, run.z, f["volume_fraction"], nu_surface)
        mask &= run.z[None, :] <= (h[:, None] - surface_margin)
    return mask


def audit(run) -> dict:
    fr = band_frame(run)
    g_c = default_gamma_dot_c(run)
    w = run.width
    d = 2 * run.mean_radius
    factor = kernel_correlation_factor(
        w, float(np.median(np.diff(run.r))), float(np.median(np.diff(run.z))), run.kernel
    )

    def mu_fit(mask, tau):
        if int(mask.sum()) < 3:
            return dict(n=int(mask.sum()), mu=math.nan, err=math.nan)
        fit = fit_origin(fr["p"][mask], tau[mask], factor)
        return dict(n=int(mask.sum()), mu=fit.params["mu"], err=fit.errors["mu"])

    base = locus_mask(run, g_c, 2 * w)
    out = dict(run=run.name, gamma_dot_c=g_c, correlation_factor=factor, strain_rate_half=bool(run.strain_rate_half))
    out["measures"] = {
        "tau_over_p": mu_fit(base, fr["tau"]),
        "s_nphi_over_p": mu_fit(base, np.abs(fr["s_nphi"])),
    }
    m = base & (fr["s_nn"] > 0)
    ratio = np.abs(fr["s_nphi"][m]) / fr["s_nn"][m]
    out["measures"]["s_nphi_over_s_nn_median"] = dict(
        n=int(m.sum()), mu=float(np.median(ratio)) if ratio.size else math.nan
    )
    ang = np.degrees(fr["angle"][base])
    out["misalignment_deg"] = (
        dict(median=float(np.median(ang)), p90=float(np.percentile(ang, 90)), max=float(np.max(ang)))
        if ang.size
        else {}
    )
    out["margins"] = [
        dict(wall_margin=mw, surface_margin=ms, **mu_fit(locus_mask(run, g_c, mw, ms), fr["tau"]))
        for mw, ms in ((2 * w, 0.0), (3 * d, 0.0), (5 * d, 0.0), (2 * w, 3 * d), (5 * d, 5 * d))
    ]
    sheared = bulk_mask(run, 2 * w) & np.isfinite(fr["inertial_eng"]) & (fr["p"] > 0) & np.isfinite(fr["tau"])
    rows = []
    edges = 10.0 ** np.arange(-6, -0.99, 0.5)
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = sheared & (fr["inertial_eng"] >= lo) & (fr["inertial_eng"] < hi)
        if sel.sum() >= 3:
            mu = fr["tau"][sel] / fr["p"][sel]
            rows.append(
                dict(
                    I_lo=lo,
                    I_hi=hi,
                    n=int(sel.sum()),
                    mu_median=float(np.median(mu)),
                    mu_p25=float(np.percentile(mu, 25)),
                    mu_p75=float(np.percentile(mu, 75)),
                    p_median=float(np.median(fr["p"][sel])),
                )
            )
    out["mu_of_I"] = rows
    return out


def report(a: dict) -> str:
    def pm(x):
        return (
            "–"
            if not math.isfinite(x.get("mu", math.nan))
            else (f"{x['mu']:.4f} ± {x['err']:.4f}" if "err" in x else f"{x['mu']:.4f}")
        )

    m = a["measures"]
    lines = [
        f"# Band audit: `{a['run']}`",
        "",
        f"Locus bins: γ̇ ≥ γ̇_c = {a['gamma_dot_c']:.3g} 1/s, bulk (docs/PHYSICS.md §6.4); fits through the "
        f"origin, errors OLS × {a['correlation_factor']:.2f} (§6.7). Band frame: n = D/|D| in (r, z) (§5).",
        "",
        "| measure | bins | μ |",
        "|---|---|---|",
        f"| \\|τ\\|/p (published) | {m['tau_over_p']['n']} | {pm(m['tau_over_p'])} |",
        f"| \\|σ_nφ\\|/p (element test's μ) | {m['s_nphi_over_p']['n']} | {pm(m['s_nphi_over_p'])} |",
        f"| \\|σ_nφ\\|/σ_nn, median (element test's μ_yy) | {m['s_nphi_over_s_nn_median']['n']} | "
        f"{pm(m['s_nphi_over_s_nn_median'])} |",
        "",
    ]
    if a["misalignment_deg"]:
        md = a["misalignment_deg"]
        lines += [
            f"Angle between the shear traction (σ̄_rφ, σ̄_zφ) and −D: median {md['median']:.1f}°, "
            f"90 % below {md['p90']:.1f}°, largest {md['max']:.1f}°.",
            "",
        ]
    lines += ["| wall/bottom margin [mm] | surface margin [mm] | bins | μ_macro of \\|τ\\| |", "|---|---|---|---|"]
    for r in a["margins"]:
        lines.append(f"| {1e3 * r['wall_margin']:.1f} | {1e3 * r['surface_margin']:.1f} | {r['n']} | {pm(r)} |")
    lines += [
        "",
        "μ_loc = |τ|/p against the local inertial number (engineering shear rate, every sheared bulk "
        "bin, the creeping tails included):",
        "",
        "| I range | bins | μ_loc median | 25–75 % | p median [Pa] |",
        "|---|---|---|---|---|",
    ]
    for r in a["mu_of_I"]:
        lines.append(
            f"| {r['I_lo']:.2g} – {r['I_hi']:.2g} | {r['n']} | {r['mu_median']:.4f} | "
            f"{r['mu_p25']:.3f} – {r['mu_p75']:.3f} | {r['p_median']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python3 -m analysis.band_audit",
        description="Split-bottom locus bins in the band's own frame: |tau|/p against "
        "the element test's |sigma_n phi|/p, coaxiality, margins, mu(I).",
    )
    ap.add_argument("run", metavar="RUN_DIR", help="a split-bottom run directory with fields.npz")
    ap.add_argument("--out", metavar="DIR", help="output folder (default the run directory)")
    args = ap.parse_args(argv)
    try:
        run = load_run(args.run)
        if "sigma" not in run.fields:
            raise AnalysisInputError(f"fields.npz: missing key 'sigma' in {args.run}")
        a = audit(run)
    except AnalysisInputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.out) if args.out else Path(args.run)
    write_files(out, {"band_audit.md": report(a), "band_audit.json": dumps_json(a)})
    print(
        f"[analysis.band_audit] {a['run']}: tau/p {a['measures']['tau_over_p']['mu']:.4f}, "
        f"s_nphi/p {a['measures']['s_nphi_over_p']['mu']:.4f} -> {out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
