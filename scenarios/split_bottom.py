#!/usr/bin/env python3
"""The split-bottom ring shear cell: the paper's single numerical experiment, end to end.

Purpose
    Polydisperse adhesive spheres under gravity in a periodic wedge of a split-bottom ring shear
    cell (Luding et al., CHoPS 2009; docs/PHYSICS.md §3). The inner cylinder and the inner bottom
    (r < R_s) stand still; the outer cylinder and the outer bottom ring rotate at Ω_o = 2π f_o.
    Walls are rough: one layer of fixed particles (cut from the settled packing, as MercuryDPM's
    "mold"), backed by smooth analytic walls.

Protocol
    random non-overlapping insertion → settling with kc = 0 and 10× damping until
    E_kin/E_el < threshold → wall particles frozen, surplus removed from the top so that exactly N
    mobile particles remain → the settled packing is saved (``packing.npz``) and reused by every kc
    run of a sweep → run parameters (kc, nominal damping) → shear until t_end, averaging in
    [t_avg_start, t_end].

Run time (this machine, 2 cores): smoke ≈ 30 s, quick ≈ 8 min, reduced and paper: hours/days
(see README.md, "Presets").

Outputs (docs/RUN_DIRECTORY.md)
    config.json, packing.npz, fields.npz, fields.vts, particles.npz, run_stats.json, checkpoint/,
    log.txt; then ``python3 -m analysis`` adds report.md, summary.json, figures.

Code
    The package splitbottom/ (this script is its command line): parameters.py (the parameter
    table, presets, validation, --config), cell.py (material, walls, engines, geometry), walls.py
    (the rough walls cut from the packing, shared with the YADE host), packing.py (insertion,
    settling, packing.npz), shear_run.py (the shear run: averagers, checkpoints, energy.csv, fields),
    start_resume.py (starting and resuming a run at any phase), sweep.py (kc/kp sweeps), cli.py.

Usage
    /usr/bin/python3 scenarios/split_bottom.py --preset smoke --out results/smoke
    /usr/bin/python3 scenarios/split_bottom.py --preset quick --kc-ratios 0,0.2,0.4 --out results/sweep
    /usr/bin/python3 scenarios/split_bottom.py --resume results/smoke
    /usr/bin/python3 scenarios/split_bottom.py --resume results/sweep   # a whole sweep (sweep.json)
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, ROOT / "scenarios"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

# The scenario's names, for the scripts and tests that use them as split_bottom.<name>.
from analysis.rundir import KIND_MOBILE, KIND_ROTATING_WALL, KIND_STATIC_WALL  # noqa: E402,F401
from splitbottom.cell import (
    build_scene,
    make_material,
    mean_particle_volume,
    n_from_height,  # noqa: E402,F401
    omega_drive,
    shear_floor_height,
    sim_dt,
    standard_engines,
    surface_height,
    wedge_area,
)
from splitbottom.cli import build_parser, drop_preliminary_config, main, stop_on_sigint_and_sigterm  # noqa: E402,F401
from splitbottom.files import (
    atomic_json,
    atomic_npz,
    atomic_write_bytes,
    load_npz,  # noqa: E402,F401
    remove_stale_temporaries,
)
from splitbottom.packing import (
    PACKING_FORMAT,
    PROGRESS_SECONDS,
    insert_particles,
    packing_for,  # noqa: E402,F401
    prepare_packing,
    subset_state,
    unpack_state,
)
from splitbottom.parameters import (
    INF,
    PAPER,
    PARAM,
    PARAMETERS,
    PARAMETERS_ADDED_LATER,
    PRESETS,
    ConfigError,
    _describe,  # noqa: E402,F401
    check_table,
    critical_dt_estimate,
    linear_model_errors,
    parse_overrides,
    parse_ratios,
    preset_and_overrides,
    read_config_file,
    resolve,
    validate,
)
from splitbottom.shear_run import (
    CHECKPOINT_VERSION,
    ENERGY_FILE,
    ENERGY_HEADER,
    Run,  # noqa: E402,F401
    averaging_meta,
    floor_contact_stats,
    make_averager,
    run_config_json,
    sensitivity_variants,
)
from splitbottom.start_resume import (
    SWEEP_FILE,
    clear_previous_run,
    import_engine,
    make_logger,  # noqa: E402,F401
    resume_run,
    run_is_finished,
    split_checkpoint_state,
    start_run,
    write_preliminary_config,
)
from splitbottom.sweep import (
    read_sweep_json,
    resume_sweep,
    sweep_ratios,
    sweep_run_dir,
    write_sweep_json,
)  # noqa: E402,F401
from splitbottom.walls import cut_rough_walls, split_zone_drop, split_zone_high  # noqa: E402,F401

if __name__ == "__main__":
    stop_on_sigint_and_sigterm()
    sys.exit(main())
