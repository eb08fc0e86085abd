"""Starting a run, and resuming one at any phase: from its last checkpoint, from the beginning
when it was stopped before the first one (its packing reused), or not at all when it is finished."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from . import packing as _packing
from .files import atomic_json, load_npz, remove_stale_temporaries
from .parameters import PARAMETERS_ADDED_LATER, ConfigError, validate
from .shear_run import CHECKPOINT_VERSION, Run, averaging_meta, run_config_json

SWEEP_FILE = "sweep.json"


def import_engine():
    try:
        import yade_ext as ye
    except ImportError as e:  # pragma: no cover - message for users without a build
        raise SystemExit(f"error: cannot import yade_ext ({e}); build first with ./run.sh or ./test.sh")
    return ye


def make_logger(path: Path | None, quiet: bool, prefix: str = "split_bottom"):
    def log(msg):
        line = f"[{prefix}] {msg}"
        if not quiet:
            print(line, flush=True)
        if path is not None:
            with open(path, "a") as f:
                f.write(line + "\n")

    def progress(msg):  # progress lines go to the terminal only, not to log.txt
        if not quiet:
            print(f"[{prefix}] {msg}", flush=True)

    log.progress = progress
    return log


def write_preliminary_config(run_dir: Path, cfg: dict, kc: float) -> None:
    """config.json before the first step (the resolved parameters, status "preparing"), so that a
    run killed while its packing is made is a run directory that ``--resume`` restarts. start_run
    replaces it with the complete one (averaging, rough-layer sizes) once the packing exists."""
    run_dir.mkdir(parents=True, exist_ok=True)
    if not (run_dir / "config.json").is_file():
        atomic_json(run_dir / "config.json", run_config_json(cfg, kc, dict(status="preparing")))


def clear_previous_run(run_dir: Path, log) -> None:
    """A run started afresh into a directory that held one: its config.json, checkpoint and
    run_stats.json go (a later --resume must continue this run, not the old one); its settled
    packing.npz stays and is reused if it matches."""
    old = [p for p in (run_dir / "config.json", run_dir / "run_stats.json") if p.is_file()]
    if old or (run_dir / "checkpoint").is_dir():
        log(f"{run_dir} held an earlier run: its config.json, run_stats.json and checkpoint/ are replaced")
    for p in old:
        p.unlink()
    if (run_dir / "checkpoint").is_dir():
        shutil.rmtree(run_dir / "checkpoint")


def start_run(ye, cfg, kc, run_dir: Path, packing: dict, quiet: bool):
    run_dir.mkdir(parents=True, exist_ok=True)
    log = make_logger(run_dir / "log.txt", quiet)
    r = Run(ye, cfg, kc, run_dir, log, quiet)
    r.setup(dict(packing))
    atomic_json(
        run_dir / "config.json",
        run_config_json(
            cfg,
            kc,
            dict(
                averaging=averaging_meta(cfg, r.averager),
                fill_height_settled=r.fill_height,
                wall_layer_thickness=float(packing.get("wall_layer_thickness", 0.0)),
                bottom_layer_height=float(packing.get("bottom_layer_height", 0.0)),
            ),
        ),
    )
    log(
        f"shear run kc/kp = {kc} into {run_dir}: {len(r.scene)} particles, dt = {r.scene.dt:g} s, "
        f"{int(round(cfg['t_end'] / r.scene.dt))} steps"
    )
    r.run()
    return run_dir


def split_checkpoint_state(st: dict) -> tuple[dict, dict, dict]:
    """A checkpoint's arrays → (scene state with its scalars converted, averager state, sensitivity
    averagers' state). KeyError/TypeError/ValueError where the checkpoint is incomplete."""
    averager_state = {k[len("averager__") :]: v for k, v in st.items() if k.startswith("averager__")}
    sensitivity_state = {k: v for k, v in st.items() if k.startswith("sensitivity__")}
    scene_state = {k: v for k, v in st.items() if not k.startswith(("averager__", "sensitivity__"))}
    for k in ("time", "dt", "wedge"):
        scene_state[k] = float(scene_state[k])
    scene_state["step"] = int(scene_state["step"])
    scene_state["state_version"] = int(scene_state["state_version"])
    return scene_state, averager_state, sensitivity_state


def resume_run(ye, run_dir: Path, quiet: bool, overrides: dict | None = None):
    """Continue the run in run_dir from its last checkpoint; a run killed before its first
    checkpoint starts again from the beginning (its packing reused if it was finished), a finished
    run is left as it is."""
    run_dir = Path(run_dir)
    cfg_path, ck = run_dir / "config.json", run_dir / "checkpoint" / "state.npz"
    if not cfg_path.is_file():
        raise ConfigError(
            f"--resume {run_dir}: no config.json there (not a run directory: a run writes it "
            "before its first step, so none was started here; start one with --out)"
        )
    if (run_dir / "checkpoint").exists() and not (run_dir / "checkpoint").is_dir():
        raise ConfigError(f"--resume {run_dir}: checkpoint/state.npz is unreadable (checkpoint is not a directory)")
    if (
        (run_dir / "checkpoint").is_dir()
        and not ck.is_file()
        and any((run_dir / "checkpoint").iterdir())
        and not all(p.name.endswith(".tmp") for p in (run_dir / "checkpoint").iterdir())
    ):
        raise ConfigError(
            f"--resume {run_dir}: checkpoint/ holds no checkpoint/state.npz but other files; "
            "move them away or start the run again with --out"
        )
    try:
        saved = json.loads(cfg_path.read_text())
        cfg = dict(saved["parameters"])
        for key, value in PARAMETERS_ADDED_LATER.items():  # a run from before the parameter existed
            cfg.setdefault(key, value)
        kc = saved["kc_ratio"]
        if isinstance(kc, bool) or not isinstance(kc, (int, float)):
            raise TypeError(f"kc_ratio = {kc!r} is not a number")
        kc = float(kc)
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as e:
        raise ConfigError(f"--resume {run_dir}: config.json is unreadable or incomplete " f"({type(e).__name__}: {e})")
    if overrides:
        cfg.update({k: v for k, v in overrides.items() if v is not None and k == "threads"})
    validate(cfg)
    log = make_logger(run_dir / "log.txt", quiet)
    if run_is_finished(run_dir):
        log(f"--resume {run_dir}: the run is finished (run_stats.json); nothing to do")
        return run_dir
    remove_stale_temporaries(run_dir)
    if not ck.is_file():
        sweep_dir = run_dir.parent if (run_dir.parent / SWEEP_FILE).is_file() else run_dir
        log(
            f"--resume {run_dir}: no checkpoint yet (stopped before the first one); starting the run again "
            "from the beginning"
        )
        packing = _packing.packing_for(ye, cfg, sweep_dir, log)
        start_run(ye, cfg, kc, run_dir, packing, quiet)
        return run_dir
    try:
        st = load_npz(ck)
    except Exception as e:  # noqa: BLE001 - corrupted or foreign file
        raise ConfigError(f"--resume {run_dir}: checkpoint/state.npz is unreadable ({e})")
    try:
        version = int(st.get("checkpoint_version", -1))
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{ck}: checkpoint_version is unreadable ({e})")
    if version != CHECKPOINT_VERSION:
        raise ConfigError(
            f"checkpoint version {version} in {ck} is not supported: this build reads version "
            f"{CHECKPOINT_VERSION}; rerun from the start"
        )
    try:
        scene_state, averager_state, sensitivity_state = split_checkpoint_state(st)
        phi_start, t_phi_start = st["phi_start"], float(st["t_phi_start"])
        wall_time = float(st["wall_time_s"])
        # CPU time: a checkpoint that does not store cpu_time_s (written before it was recorded)
        # counts it from this resumption (cpu_time_from_step says from where).
        cpu_time = float(st["cpu_time_s"]) if "cpu_time_s" in st else None
        cpu_from_step = int(st["cpu_time_from_step"]) if "cpu_time_from_step" in st else None
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"{ck}: checkpoint is incomplete or corrupted ({type(e).__name__}: {e})")
    r = Run(ye, cfg, kc, run_dir, log, quiet)
    r.setup(scene_state, averager_state, resuming=True, sensitivity_state=sensitivity_state)
    r.scene.dt = float(scene_state["dt"])
    log(f"resumed at t = {r.scene.time:.4g} s (step {r.scene.step})")
    r.run(
        phi_start=phi_start,
        t_phi_start=t_phi_start,
        wall_time=wall_time,
        cpu_time=cpu_time,
        cpu_from_step=cpu_from_step,
    )
    return run_dir


def run_is_finished(run_dir: Path) -> bool:
    return (run_dir / "run_stats.json").is_file()  # written last by Run.finish
