"""A kc/kp sweep: one settled packing, one run directory per kc/kp value, described by sweep.json
so that --resume continues the whole sweep."""
from __future__ import annotations

import json
from pathlib import Path

from . import packing as _packing
from .files import atomic_json
from .parameters import PARAMETERS_ADDED_LATER, ConfigError, validate
from .start_resume import SWEEP_FILE, make_logger, resume_run, run_is_finished, start_run


def sweep_run_dir(out: Path, kc: float) -> Path:
    return out / f"kc_{kc:g}"


def read_sweep_json(out: Path, flag: str) -> tuple[dict, list]:
    """(parameters, kc/kp values) of sweep directory `out`; ConfigError naming `flag` if unreadable."""
    try:
        saved = json.loads((out / SWEEP_FILE).read_text())
        cfg = dict(PARAMETERS_ADDED_LATER, **saved["parameters"])  # a sweep from before them
        ratios = [float(k) for k in saved["kc_ratios"]]
        if not ratios:
            raise ValueError("kc_ratios is empty")
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as e:
        raise ConfigError(f"{flag} {out}: {SWEEP_FILE} is unreadable or incomplete ({type(e).__name__}: {e})")
    return cfg, ratios


def sweep_ratios(out: Path, cfg: dict, ratios: list) -> list:
    """The kc/kp list of sweep directory `out` once `ratios` are added: those already in its
    sweep.json first, then the new ones. Raises ConfigError if `out` holds a sweep with other
    parameters (its runs would not share one packing and one set of constants)."""
    if not (out / SWEEP_FILE).is_file():
        return [float(k) for k in ratios]
    old_cfg, old = read_sweep_json(out, "--out")
    differ = sorted(
        k for k in set(old_cfg) | set(cfg) if k not in ("threads", "kc_ratio") and old_cfg.get(k) != cfg.get(k)
    )
    if differ:
        raise ConfigError(
            f"--out {out} holds a sweep with other parameters ({', '.join(differ)}); " "choose another --out"
        )
    return old + [float(k) for k in ratios if float(k) not in old]


def write_sweep_json(out: Path, cfg: dict, ratios: list) -> None:
    """sweep.json: what a sweep directory is to hold (resolved parameters, kc/kp values in order),
    so that ``--resume DIR`` can continue the whole sweep."""
    atomic_json(out / SWEEP_FILE, dict(parameters=cfg, kc_ratios=[float(k) for k in ratios]))


def resume_sweep(ye, out: Path, quiet: bool, overrides: dict | None = None) -> None:
    """Continue a sweep: finished runs are kept, a run with a checkpoint is resumed, a run not yet
    started is started from the sweep's settled packing, in the order of sweep.json."""
    cfg, ratios = read_sweep_json(out, "--resume")
    if overrides and overrides.get("threads") is not None:
        cfg["threads"] = overrides["threads"]
    validate(cfg)
    for kc in ratios:
        if not 0 <= kc:
            raise ConfigError(f"--resume {out}: kc_ratios in {SWEEP_FILE} must be >= 0 (got {kc:g})")
    log = make_logger(out / "log.txt", quiet)
    packing = None
    for kc in ratios:
        run_dir = sweep_run_dir(out, kc)
        if run_is_finished(run_dir):
            log(f"sweep: kc/kp = {kc:g} is finished ({run_dir})")
        elif (run_dir / "checkpoint" / "state.npz").is_file():
            log(f"sweep: resuming kc/kp = {kc:g}")
            resume_run(ye, run_dir, quiet, overrides)
        else:
            if packing is None:
                packing = _packing.packing_for(ye, cfg, out, log)
            start_run(ye, cfg, kc, run_dir, packing, quiet)
