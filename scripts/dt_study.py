#!/usr/bin/python3
"""The time-step study: one settled packing sheared at several dt, the results against dt.

Settles the preset's packing once (with the preset's own dt, so that its settling time step is the
preset's), then runs the shear phase from that same packing for every kc/kp and every dt, two runs
at a time on one thread each. A run that was stopped is continued from its checkpoint, a finished
run is kept. `report` then analyses every run (`python3 -m analysis`, the documented defaults) and
writes OUT/dt_study.md and .json: per kc/kp and dt the macroscopic friction μ_macro, the locus by
pressure class, the surface band (R_c, W), the energy record over the averaging window
(energy.csv: mean kinetic and elastic energy, drive power) and the contacts per mobile particle,
and for each quantity whether it agrees with the smallest dt (the mean of its replicas, if it has
any) within the combined error (|x − x_ref| ≤ 2σ, σ the larger of the combined fit errors and √2 ×
the run-to-run spread measured by replicas: runs at dts within 1 % of each other, the same dt but
separate trajectories); the largest dt for which every one agrees is named. A quantity that cannot
be measured in a run (no locus to fit) counts as not agreeing.

A run outside the kc × dt grid (a replica, `dt_study.py one OUT KC DT`) is added to the study and
reported with it.

Usage: scripts/dt_study.py run OUT [--preset quick] [--kc-ratios 0,0.4] [--dts 1e-6,2e-6,4e-6,6e-6]
                                   [--config FILE]
       scripts/dt_study.py report OUT [--publish DIR]
(≈ 80 min for the quick preset's eight runs on this machine's two cores.)
"""
import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scenarios"))

import split_bottom as sb  # noqa: E402
from analysis import results  # noqa: E402
from analysis.errors import AnalysisInputError  # noqa: E402
from analysis.pipeline import AnalysisOptions, analyse  # noqa: E402
from analysis.report import _table  # noqa: E402
from analysis.rundir import load_run  # noqa: E402

PY = "/usr/bin/python3"
STUDY_FILE = "study.json"  # what the study is (preset, parameters, kc/kp, dt); the report is dt_study.*
CHECKPOINT_INTERVAL = 0.25  # [s] a row of energy.csv at each checkpoint: ≥ 20 in the quick window


def run_name(kc, dt):
    return f"kc{kc:g}_dt{dt * 1e6:g}us"


def _floats(text, flag, positive):
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        vals = []
    if not vals or not all(math.isfinite(v) and (v > 0 if positive else v >= 0) for v in vals):
        raise SystemExit(
            f"dt_study: error: {flag} = {text!r} is invalid: must be a comma-separated list "
            f"of numbers {'> 0' if positive else '>= 0'}"
        )
    return vals


def study_config(out):
    return json.loads((out / STUDY_FILE).read_text())


def study_runs(st):
    """The (kc/kp, dt) pairs of a study: its kc × dt grid and the runs added outside it by `one`."""
    grid = {(float(k), float(t)) for k in st["kc_ratios"] for t in st["dts"]}
    return sorted(grid | {(float(k), float(t)) for k, t in st.get("extra_runs", [])})


def one(out, kc, dt):
    """Shear run (kc, dt) from the study's packing, or continued from its checkpoint."""
    st = study_config(out)
    cfg = dict(st["parameters"], dt=dt, checkpoint_interval=CHECKPOINT_INTERVAL, threads=1)
    sb.validate(cfg)
    if (kc, dt) not in study_runs(st):  # a run outside the kc × dt grid (e.g. a replica): the report lists it
        st["extra_runs"] = st.get("extra_runs", []) + [[kc, dt]]
        sb.atomic_json(out / STUDY_FILE, st)
    ye = sb.import_engine()
    d = out / run_name(kc, dt)
    if sb.run_is_finished(d):
        return
    if (d / "checkpoint" / "state.npz").is_file():
        sb.resume_run(ye, d, quiet=True)
        return
    packing = sb.unpack_state(sb.load_npz(out / "packing.npz"))
    sb.start_run(ye, cfg, kc, d, packing, quiet=True)


def run_all(out, preset, kcs, dts, overrides=None):
    cfg = sb.resolve(preset, overrides or {})
    out.mkdir(parents=True, exist_ok=True)
    if (out / STUDY_FILE).is_file():
        st = study_config(out)
        if st["parameters"] != cfg:
            raise SystemExit(f"dt_study: error: {out} holds a study of other parameters; choose another OUT")
        kcs, dts = kcs + st["kc_ratios"], dts + st["dts"]
    kcs, dts = sorted(set(kcs)), sorted(set(dts))
    sb.atomic_json(out / STUDY_FILE, dict(preset=preset, parameters=cfg, kc_ratios=kcs, dts=dts))
    ye = sb.import_engine()
    sb.packing_for(ye, cfg, out, sb.make_logger(out / "log.txt", quiet=False))
    # Longest runs first, two at a time.
    jobs = sorted(((k, t) for t in dts for k in kcs), key=lambda j: j[1])
    jobs = [j for j in jobs if not sb.run_is_finished(out / run_name(*j))]
    running = []
    while jobs or running:
        while jobs and len(running) < 2:
            k, t = jobs.pop(0)
            log = open(out / f"{run_name(k, t)}.out", "a")
            running.append(
                (
                    subprocess.Popen(
                        [PY, __file__, "one", str(out), f"{k!r}", f"{t!r}"], stdout=log, stderr=subprocess.STDOUT
                    ),
                    log,
                    run_name(k, t),
                )
            )
        p, log, name = running.pop(0)
        if p.wait() != 0:
            raise SystemExit(f"dt_study: the run {name} failed (exit {p.returncode}); see {log.name}")
        log.close()


def energy_window(run_dir, t0):
    """Mean and standard error of the energy record over the window t ≥ t0."""
    a = np.genfromtxt(run_dir / sb.ENERGY_FILE, delimiter=",", names=True)
    a = a[a["time_s"] >= t0 - 1e-9]
    out = {"n_rows": int(a.size)}
    for k in ("kinetic_J", "elastic_J", "drive_power_W", "contacts"):
        x = np.asarray(a[k], float)
        out[k] = float(np.mean(x)) if x.size else None
        out[k + "_err"] = float(np.std(x, ddof=1) / math.sqrt(x.size)) if x.size > 1 else None
    return out


def summarise(out):
    st = study_config(out)
    rows, points = [], []
    for kc, dt in study_runs(st):
        d = out / run_name(kc, dt)
        if not sb.run_is_finished(d):
            rows.append({"kc_ratio": kc, "dt": dt, "finished": False})
            continue
        a = analyse(load_run(d), AnalysisOptions(figures=False))
        s = a.summary
        stats = json.loads((d / "run_stats.json").read_text())
        row = {
            "kc_ratio": kc,
            "dt": dt,
            "finished": True,
            "mu_macro": s["mu_macro"],
            "mu_macro_err": s["mu_macro_err"],
            "linear_intercept": s["linear_intercept"],
            "linear_intercept_err": s["linear_intercept_err"],
            "R_c_surface": s["R_c_surface"],
            "R_c_surface_err": s["R_c_surface_err"],
            "W_surface": s["W_surface"],
            "W_surface_err": s["W_surface_err"],
            "fill_height": s["fill_height"],
            "n_particles": stats["n_particles"],
            "particle_steps_per_s": stats["particle_steps_per_s"],
            "steps": stats["steps"],
        }
        row["energy"] = energy_window(d, st["parameters"]["t_avg_start"])
        row["contacts_per_particle"] = (
            row["energy"]["contacts"] / stats["n_particles"] if row["energy"]["contacts"] is not None else None
        )
        rows.append(row)
        points.append((kc, dt, a.locus.used("p"), a.locus.used("tau")))
    edges = results.pressure_edges(max((float(np.max(p)) for _, _, p, _ in points if len(p)), default=0.0))
    classes = results.pressure_classes(points, [], edges)["rows"]  # "factor" holds dt here
    verdict = {}
    for kc in st["kc_ratios"]:
        done = [r for r in rows if r["kc_ratio"] == kc and r["finished"]]
        if not done:
            continue
        ref = min(done, key=lambda r: r["dt"])
        spread = realisation_spread(done)
        # The smallest dt with its replicas: the mean of the group is the reference.
        group = next((g for g in replica_groups(done) if ref in g), [ref])
        reference = {k: _group_mean([_value(r, k) for r in group]) for k in QUANTITIES}
        for r in done:
            r["agrees"] = {k: _agree(_value(r, k), reference[k], spread.get(k)) for k in QUANTITIES}
        # The largest dt up to which every dt agrees with the smallest (replicas count as their group).
        largest = None
        for r in sorted(done, key=lambda r: r["dt"]):
            if not all(r["agrees"].values()):
                break
            largest = r["dt"]
        verdict[f"{kc:g}"] = {
            "reference_dt": ref["dt"],
            "reference_runs": [r["dt"] for r in group],
            "reference": {k: list(v) for k, v in reference.items()},
            "largest_agreeing_dt": largest,
            "realisation_spread": spread,
        }
    return {
        "preset": st["preset"],
        "parameters": st["parameters"],
        "rows": rows,
        "classes": classes,
        "pressure_edges": edges,
        "verdict": verdict,
    }


QUANTITIES = ("mu_macro", "linear_intercept", "R_c_surface", "W_surface", "drive_power_W", "contacts")
REPLICA_TOLERANCE = 0.01  # dts within 1 % of each other: the same dt, another trajectory


def _value(r, k):
    """(value, error) of quantity k of a row (the energy record's quantities from its window)."""
    src = r["energy"] if k in ("drive_power_W", "contacts") else r
    return src.get(k), src.get(k + "_err")


def replica_groups(rows):
    """Rows whose dt differ by less than REPLICA_TOLERANCE: physically the same dt, but separate
    trajectories (the flow is chaotic), so their scatter is the run-to-run spread of one realisation."""
    groups = []
    for r in sorted(rows, key=lambda r: r["dt"]):
        # chained: 3.98, 4, 4.02; "within 1 %" inclusive (1.01e-6 against 1e-6 * 1.01 = 1.0099999999999999e-6)
        if groups and r["dt"] <= groups[-1][-1]["dt"] * (1 + REPLICA_TOLERANCE) * (1 + 1e-12):
            groups[-1].append(r)
        else:
            groups.append([r])
    return [g for g in groups if len(g) > 1]


def realisation_spread(rows):
    """Per quantity, the pooled standard deviation of single runs within the replica groups (None
    without replicas)."""
    out = {}
    for k in QUANTITIES:
        ss, dof = 0.0, 0
        for g in replica_groups(rows):
            x = [_value(r, k)[0] for r in g]
            if any(v is None or not math.isfinite(v) for v in x):
                continue
            ss += float(np.sum((np.asarray(x) - np.mean(x)) ** 2))
            dof += len(x) - 1
        out[k] = math.sqrt(ss / dof) if dof else None
    return out


def publish(out, dest, s):
    """The study's files that its report and `python3 -m analysis` need, without checkpoints."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in (STUDY_FILE, "dt_study.json", "dt_study.md", "log.txt"):
        (dest / name).write_bytes((out / name).read_bytes())
    for r in s["rows"]:
        if not r["finished"]:
            continue
        src, d = out / run_name(r["kc_ratio"], r["dt"]), dest / run_name(r["kc_ratio"], r["dt"])
        d.mkdir(exist_ok=True)
        for name in ("config.json", "run_stats.json", sb.ENERGY_FILE, "log.txt"):
            (d / name).write_bytes((src / name).read_bytes())
        with np.load(src / "fields.npz", allow_pickle=False) as z:
            np.savez_compressed(d / "fields.npz", **{k: z[k] for k in z.files})


def _group_mean(values):
    """(mean, error of the mean) of (value, error) pairs; (None, None) if one is missing."""
    if any(x is None or e is None or not (math.isfinite(x) and math.isfinite(e)) for x, e in values):
        return (None, None) if len(values) > 1 else values[0]
    n = len(values)
    return (sum(x for x, _ in values) / n, math.sqrt(sum(e * e for _, e in values)) / n)


def _agree(a, ref, spread=None):
    """|x − x_ref| ≤ 2 σ, σ the larger of the combined fit errors and √2 × the run-to-run spread
    (the difference of two single runs)."""
    (x, e), (x0, e0) = a, ref
    if None in (x, x0, e, e0) or not all(math.isfinite(v) for v in (x, x0, e, e0)):
        return False
    sigma = math.hypot(e, e0)
    if spread is not None and math.isfinite(spread):
        sigma = max(sigma, math.sqrt(2.0) * spread)
    return abs(x - x0) <= 2.0 * sigma


def markdown(s):
    num, pm = results._num, results._pm
    main_rows, class_rows = [], []
    for r in s["rows"]:
        if not r["finished"]:
            main_rows.append([f"{r['kc_ratio']:g}", f"{r['dt'] * 1e6:g}", "not finished"] + [""] * 7)
            continue
        e, ok = r["energy"], r["agrees"]
        mark = lambda k: "" if ok[k] else " ✗"  # noqa: E731

        def spm(src, k, scale, fmt):  # value ± error in display units; "–" where there is none
            x, err = src.get(k), src.get(k + "_err")
            if x is None:
                return "–"
            return num(scale * x, fmt) if err is None else pm(scale * x, scale * err, fmt)

        main_rows.append(
            [
                f"{r['kc_ratio']:g}",
                f"{r['dt'] * 1e6:g}",
                spm(r, "mu_macro", 1.0, ".4f") + mark("mu_macro"),
                spm(r, "linear_intercept", 1.0, ".3g") + mark("linear_intercept"),
                spm(r, "R_c_surface", 1e3, ".2f") + mark("R_c_surface"),
                spm(r, "W_surface", 1e3, ".2f") + mark("W_surface"),
                spm(e, "drive_power_W", 1e6, ".3g") + mark("drive_power_W"),
                spm(e, "kinetic_J", 1e6, ".3g"),
                spm(e, "elastic_J", 1e6, ".3g"),
                num(r["contacts_per_particle"], ".4f") + mark("contacts"),
            ]
        )
    for c in s["classes"]:
        class_rows.append(
            [
                f"{c['kc_ratio']:g}",
                f"{c['factor'] * 1e6:g}",
                f"{c['p_lo']:g}–{c['p_hi']:g}",
                c["n"],
                num(c["median_mu"], ".3f"),
                num(c["mean_tau"], ".1f"),
            ]
        )
    verdict = [
        [
            k,
            f"{v['reference_dt'] * 1e6:g}",
            "none" if v["largest_agreeing_dt"] is None else f"{v['largest_agreeing_dt'] * 1e6:g}",
        ]
        for k, v in s["verdict"].items()
    ]
    scale = {"R_c_surface": 1e3, "W_surface": 1e3, "drive_power_W": 1e6}
    spread_rows = [
        [k]
        + [
            num(
                None if v["realisation_spread"].get(q) is None else scale.get(q, 1.0) * v["realisation_spread"][q],
                ".3g",
            )
            for q in QUANTITIES
        ]
        for k, v in s["verdict"].items()
    ]
    P = s["parameters"]
    L = [
        f"# Time-step study, {s['preset']} preset",
        "",
        "Written by `scripts/dt_study.py report`. One settled packing (settled with the preset's dt = "
        f"{P['dt'] * 1e6:g} µs), sheared to t = {P['t_end']:g} s at each dt; analysis with the documented "
        f"defaults; energy record and contacts averaged over the window t ≥ {P['t_avg_start']:g} s (one row per "
        f"{CHECKPOINT_INTERVAL:g} s; error = standard error of the rows, which are correlated: a lower bound). "
        "✗: differs from the smallest dt (the mean of its replicas, if it has any) by more than 2σ (σ: the "
        "larger of the combined fit errors and √2 × the run-to-run spread below).",
        "",
        "## Results against dt",
        "",
        _table(
            [
                "kc/kp",
                "dt [µs]",
                "μ_macro",
                "c [Pa]",
                "R_c [mm]",
                "W [mm]",
                "drive power [µW]",
                "E_kin [µJ]",
                "E_el [µJ]",
                "contacts / particle",
            ],
            main_rows,
        ),
        "",
        "## Run-to-run spread (replicas: dts within 1 % of each other)",
        "",
        "Pooled standard deviation of single runs at the same dt (separate trajectories of one realisation); "
        "where it is larger than the fit errors, the agreement test uses √2 × it.",
        "",
        _table(["kc/kp", "μ_macro", "c [Pa]", "R_c [mm]", "W [mm]", "drive power [µW]", "contacts"], spread_rows),
        "",
        "## Largest dt that agrees with the smallest in every quantity",
        "",
        _table(["kc/kp", "reference dt [µs]", "largest agreeing dt [µs]"], verdict),
        "",
        "## Locus by pressure class",
        "",
        _table(["kc/kp", "dt [µs]", "p [Pa]", "bins", "median |τ|/p", "mean |τ| [Pa]"], class_rows),
        "",
    ]
    return "\n".join(L)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="dt_study.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="settle once, then shear at every dt (continues a stopped study)")
    r.add_argument("out")
    r.add_argument("--preset", default="quick", choices=sorted(sb.PRESETS))
    r.add_argument("--kc-ratios", default="0,0.4")
    r.add_argument("--dts", default="1e-6,2e-6,4e-6,6e-6")
    r.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="JSON object of parameters that replace the preset's (as split_bottom.py --config)",
    )
    o = sub.add_parser("one", help="one run (KC, DT) of the study from its packing, e.g. a replica; added to the study")
    o.add_argument("out")
    o.add_argument("kc", type=float)
    o.add_argument("dt", type=float)
    p = sub.add_parser("report", help="analyse the finished runs: OUT/dt_study.md and .json")
    p.add_argument("out")
    p.add_argument(
        "--publish",
        default=None,
        metavar="DIR",
        help="also copy the study (study.json, the report, per run config.json, run_stats.json, "
        "energy.csv, log.txt and fields.npz compressed) into DIR, itself a study directory "
        "that `report` reads",
    )
    a = ap.parse_args(argv)
    out = Path(a.out)
    try:
        if a.cmd == "run":
            kcs = _floats(a.kc_ratios, "--kc-ratios", positive=False)
            dts = _floats(a.dts, "--dts", positive=True)
            over = sb.read_config_file(a.config) if a.config else {}
            over.pop("preset", None)
            for t in dts:
                sb.validate(dict(sb.resolve(a.preset, over), dt=t))
            run_all(out, a.preset, kcs, dts, over)
        elif a.cmd == "one":
            one(out, a.kc, a.dt)
        else:
            if not (out / STUDY_FILE).is_file():
                raise SystemExit(f"dt_study: error: {out} holds no {STUDY_FILE} (run `dt_study.py run {out}` first)")
            s = summarise(out)
            sb.atomic_json(out / "dt_study.json", s)
            (out / "dt_study.md").write_text(markdown(s))
            print(markdown(s))
            if a.publish:
                publish(out, Path(a.publish), s)
    except (sb.ConfigError, AnalysisInputError) as e:
        raise SystemExit(f"dt_study: error: {e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
