"""The command line of scenarios/split_bottom.py: flags from the parameter table, one run or a sweep,
--resume, and the exit statuses (0 done, 1 error, 2 refused input, 3 blow-up, 130 stopped)."""
from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from . import packing as _packing
from .parameters import PARAM, PARAMETERS, PRESETS, ConfigError, _describe, parse_ratios, preset_and_overrides, resolve
from .start_resume import (
    SWEEP_FILE,
    clear_previous_run,
    import_engine,
    make_logger,
    resume_run,
    run_is_finished,
    start_run,
    write_preliminary_config,
)
from .sweep import resume_sweep, sweep_ratios, sweep_run_dir, write_sweep_json

ROOT = Path(__file__).resolve().parents[2]


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="split_bottom.py",
        description="Split-bottom ring shear cell (Luding's adhesive hysteretic DEM), one run or a kc sweep. "
        "Every parameter defaults to the chosen preset's value.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="presets:\n"
        + "\n".join(
            f"  {k:8s} N = {v['n_particles']}, wedge {v['wedge']:g} deg, f_o = {v['f_rotation']:g}/s, "
            f"t_end = {v['t_end']:g} s, window [{v['t_avg_start']:g}, {v['t_end']:g}] s, dt = {v['dt']:g} s"
            for k, v in PRESETS.items()
        ),
    )
    ap.add_argument("--preset", default="quick", help="smoke | quick | reduced | paper (default quick)")
    ap.add_argument("--out", default=None, help="run directory (default results/<preset>_kc<ratio>)")
    ap.add_argument("--resume", default=None, metavar="DIR", help="continue a stopped run from its last checkpoint")
    ap.add_argument(
        "--kc-ratios",
        default=None,
        help="comma-separated kc/kp values: a sweep from one settled packing, one run directory each",
    )
    ap.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="JSON file of parameters (names as in config.json 'parameters', e.g. "
        '{"kc_ratio": 0.4}); command-line flags override it',
    )
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    for name, unit, typ, rng, doc in PARAMETERS:
        flag = "--" + name.replace("_", "-")
        default_txt = ", ".join(f"{k}: {PRESETS[k][name]}" for k in PRESETS)
        text = f"{doc} [{unit or '-'}], {_describe(PARAM[name])}; presets: {default_txt}"
        ap.add_argument(
            flag, dest=name, type=str, default=None, help=text.replace("%", "%%")
        )  # argparse %-formats help strings
    return ap


def drop_preliminary_config(run_dir: Path | None) -> None:
    """After refused input: the config.json that write_preliminary_config wrote goes again (a
    refused run leaves no run directory behind to resume)."""
    if run_dir is None:
        return
    path = Path(run_dir) / "config.json"
    try:
        if json.loads(path.read_text()).get("status") == "preparing":
            path.unlink()
    except (OSError, ValueError, AttributeError):
        pass


def _stop_on_signal(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def stop_on_sigint_and_sigterm() -> None:
    """`kill -INT` and `kill -TERM` stop a run as Ctrl-C does (exit 130, the last checkpoint kept):
    also a run started in the background by a shell, which starts it with SIGINT ignored."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _stop_on_signal)


def main(argv=None) -> int:
    ap = build_parser()
    preliminary = None  # the run directory whose preliminary config.json this call wrote
    ns = ap.parse_args(argv)
    for key, value in vars(ns).items():  # Python 3.11 argparse turns "--flag=--" into []
        if isinstance(value, list):
            ap.error(f"argument --{key.replace('_', '-')}: expected one value, got {value!r}")
    try:
        preset, over = preset_and_overrides(ns, argv if argv is not None else sys.argv[1:])
        ye = import_engine()
        if ns.resume:
            extra = sorted(k for k in over if k != "threads")
            given = argv if argv is not None else sys.argv[1:]
            for flag in ("--preset", "--out"):
                if any(a == flag or a.startswith(flag + "=") for a in given):
                    extra.append(flag)
            if extra or ns.kc_ratios is not None or ns.config:
                raise ConfigError(
                    "with --resume only --threads (and --quiet) may be given; the run's parameters "
                    f"come from its config.json (got {', '.join(extra) or '--kc-ratios/--config'})"
                )
            target = Path(ns.resume)
            if (target / SWEEP_FILE).is_file() and not (target / "config.json").is_file():
                resume_sweep(ye, target, ns.quiet, over)
            else:
                resume_run(ye, target, ns.quiet, over)
            return 0
        ratios = parse_ratios(ns.kc_ratios) if ns.kc_ratios is not None else None
        cfg = resolve(preset, over)
        ratios = ratios or [cfg["kc_ratio"]]
        out = (
            Path(ns.out)
            if ns.out
            else ROOT
            / "results"
            / (f"{preset}_sweep" if ns.kc_ratios is not None else f"{preset}_kc{cfg['kc_ratio']:g}")
        )
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out {out} is invalid: exists and is not a directory")
        if ns.kc_ratios is not None:  # a sweep never overwrites a run: it is continued with --resume
            started = [
                d
                for d in (sweep_run_dir(out, kc) for kc in ratios)
                if (d / "checkpoint").exists() or run_is_finished(d)
            ]
            if started:
                raise ConfigError(
                    f"--out {out}: {started[0].name} is already started or finished; continue the "
                    f"sweep with --resume {out}, or choose another --out"
                )
            all_ratios = sweep_ratios(out, cfg, ratios)
        out.mkdir(parents=True, exist_ok=True)
        log = make_logger(out / "log.txt", ns.quiet)
        if ns.kc_ratios is not None:  # written before the first step: --resume works from here on
            write_sweep_json(out, cfg, all_ratios)
        else:
            clear_previous_run(out, log)  # a fresh run: nothing of an older run in --out is continued
            write_preliminary_config(out, cfg, ratios[0])
            preliminary = out
        packing = _packing.packing_for(ye, cfg, out, log)
        if ns.kc_ratios is not None:
            for kc in ratios:
                start_run(ye, cfg, kc, sweep_run_dir(out, kc), packing, ns.quiet)
        else:
            start_run(ye, cfg, ratios[0], out, packing, ns.quiet)
        return 0
    except ConfigError as e:
        drop_preliminary_config(preliminary)
        print(f"split_bottom.py: error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:  # ParameterError from the engine
        drop_preliminary_config(preliminary)
        print(f"split_bottom.py: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        if type(e).__name__ == "BlowUpError":  # the last good checkpoint is kept
            drop_preliminary_config(preliminary)  # blown up while settling: nothing to resume
            print(f"split_bottom.py: run stopped: {e}", file=sys.stderr)
            return 3
        print(f"split_bottom.py: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("split_bottom.py: interrupted; continue with --resume DIR", file=sys.stderr)
        return 130
    except OSError as e:  # disk full, permissions: the last complete checkpoint is kept
        print(f"split_bottom.py: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    stop_on_sigint_and_sigterm()
    sys.exit(main())
