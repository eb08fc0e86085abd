"""Every command that README.md and the other documentation files show runs as written.

Each test runs one documented command through the entry point the documentation shows (./run.sh,
``python3 -m analysis ...``, ``yade -x -n ...``), on a tiny cell: the documented words, with the
flags that make the run small appended, in a sandbox (a directory of links to this repository,
so that default output paths such as results/quick_kc0 land in the sandbox), and checks the exit
status and the files it promises. ``test_every_documented_command_is_run_here`` fails when the
documentation shows a command (by signature: program and flags, tests/python/documented_commands.py)
that no test below runs, or when a test below runs one that the documentation no longer shows.
"""
from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import documented_commands as dc  # noqa: E402

ROOT = dc.ROOT
sys.path.insert(0, str(ROOT / "scenarios"))
import kill_point  # noqa: E402
from tiny_cells import LIGGGHTS_RING  # noqa: E402

# Flags that shrink a scenario run to a few seconds (any preset's geometry).
SMALL = [
    "--n-particles",
    "400",
    "--t-end",
    "0.24",
    "--t-avg-start",
    "0.08",
    "--checkpoint-interval",
    "0.08",
    "--settle-max-time",
    "0.3",
    "--quiet",
]
YADE_SMALL = ["--quiet"]  # the YADE host's smoke preset is its small cell already
# Signatures that are not run here, with the reason.
NOT_RUN_HERE = {"./test.sh": "it runs this suite itself; CI runs it (.ci/run) on a clean clone"}
RUN_HERE: dict[str, str] = {}  # signature -> test function, filled by @documents


def documents(*signatures):
    def mark(fn):
        for s in signatures:
            RUN_HERE[s] = fn.__name__
        return fn

    return mark


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory):
    """A directory of links to the repository's top-level entries (not results/)."""
    box = tmp_path_factory.mktemp("sandbox")
    for entry in ROOT.iterdir():
        if entry.name not in ("results", ".git"):
            (box / entry.name).symlink_to(entry)
    return box


def run(box: Path, command: str, signature: str, extra=(), env_extra=None, timeout=900, check=True):
    """Runs a documented command (its signature checked) in the sandbox with `extra` flags."""
    assert dc.signature(command) == signature, (dc.signature(command), signature)
    words = shlex.split(command)
    if words[0] == "yade":
        words = [words[0], "-j", "1"] + words[1:]  # one thread: the suite may run beside other work
    env = {k: v for k, v in os.environ.items() if k != kill_point.ENV}
    env.update(env_extra or {})
    res = subprocess.run(words + list(extra), cwd=box, env=env, capture_output=True, text=True, timeout=timeout)
    if check:
        assert res.returncode == 0, f"{command}: status {res.returncode}\n{res.stdout[-2000:]}\n{res.stderr[-3000:]}"
    return res


def assert_run_files(d: Path, analysed=True):
    in_sweep = (d.parent / "sweep.json").is_file()  # a sweep's packing.npz is in the sweep directory
    assert (d.parent if in_sweep else d).joinpath("packing.npz").is_file()
    for name in (
        "config.json",
        "fields.npz",
        "fields.vts",
        "particles.npz",
        "run_stats.json",
        "checkpoint/state.npz",
        "log.txt",
    ):
        assert (d / name).is_file(), f"{d}: {name} missing"
    if analysed:
        for name in ("report.md", "summary.json", "yield_locus.csv", "yield_locus.png"):
            assert (d / name).is_file(), f"{d}: {name} missing"
        assert "mu_macro" in json.loads((d / "summary.json").read_text())


# ------------------------------------------------------------------------------------------------
def test_every_documented_command_is_run_here():
    documented = {}
    for path, cmd in dc.documented_commands():
        documented.setdefault(dc.signature(cmd), f"{path}: {cmd}")
    missing = [
        f"{s!r} ({where})" for s, where in sorted(documented.items()) if s not in RUN_HERE and s not in NOT_RUN_HERE
    ]
    assert not missing, "documented but run by no test in this file:\n" + "\n".join(missing)
    stale = sorted(set(RUN_HERE) - set(documented))
    assert not stale, f"run here but no longer documented: {stale}"


def test_the_extraction_finds_fenced_shell_commands_only():
    text = (
        "x\n```\n./run.sh --preset smoke \\\n   --out d   # a comment\n$ python3 -m analysis D\nls -l\n```\n"
        "```python\n./run.sh --not-shell\n```\n"
    )
    assert dc.commands_in(text) == ["./run.sh --preset smoke --out d", "python3 -m analysis D"]
    assert dc.signature("./run.sh --preset smoke --out d") == "./run.sh --out --preset"
    assert dc.signature("/usr/bin/python3 scripts/carry_runs.py save A B") == "python3 scripts/carry_runs.py save"
    assert dc.signature("yade -x -n scenarios/yade/x.py --help") == "yade scenarios/yade/x.py --help"


# ------------------------------------------------------------------------------------------------
# ./run.sh: one run, a sweep, resume, help
# ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def default_run(sandbox):
    run(sandbox, "./run.sh", "./run.sh", SMALL)
    return sandbox / "results" / "quick_kc0"


@documents("./run.sh")
def test_run_sh_runs_the_quick_preset_into_results_quick_kc0(default_run):
    assert_run_files(default_run)
    assert json.loads((default_run / "config.json").read_text())["preset"] == "quick"


@documents("./run.sh --kc-ratio --out --preset")
def test_run_sh_with_preset_kc_ratio_and_out(sandbox):
    run(
        sandbox,
        "./run.sh --preset smoke --kc-ratio 0.4 --out results/smoke04",
        "./run.sh --kc-ratio --out --preset",
        SMALL,
    )
    d = sandbox / "results" / "smoke04"
    assert_run_files(d)
    assert json.loads((d / "config.json").read_text())["kc_ratio"] == 0.4


@pytest.fixture(scope="module")
def quick_sweep(sandbox):
    # The documented sweep with two of its values (each run is the same command).
    run(sandbox, "./run.sh --preset quick --kc-ratios 0,0.4", "./run.sh --kc-ratios --preset", SMALL)
    return sandbox / "results" / "quick_sweep"


@documents("./run.sh --kc-ratios --preset")
def test_run_sh_sweep_writes_every_run_and_the_comparison(quick_sweep):
    for kc in ("kc_0", "kc_0.4"):
        assert_run_files(quick_sweep / kc)
    assert (quick_sweep / "packing.npz").is_file() and (quick_sweep / "sweep.json").is_file()
    assert (quick_sweep / "comparison" / "comparison.md").is_file()


@documents("./run.sh --resume")
def test_run_sh_resume_of_a_run_and_of_a_sweep(sandbox, default_run, quick_sweep):
    res = run(sandbox, "./run.sh --resume results/quick_kc0", "./run.sh --resume")
    assert "report: results/quick_kc0/report.md" in res.stdout
    res = run(sandbox, "./run.sh --resume results/quick_sweep", "./run.sh --resume")
    assert "comparison in results/quick_sweep/comparison/" in res.stdout
    # (a run killed in any phase: tests/python/test_resume_any_phase.py)


@documents("./run.sh --help")
def test_run_sh_help_lists_every_flag(sandbox):
    res = run(sandbox, "./run.sh --help", "./run.sh --help")
    import split_bottom as sb

    for name in sb.PARAM:
        assert "--" + name.replace("_", "-") in res.stdout


# ------------------------------------------------------------------------------------------------
# scenarios/split_bottom.py as docs/RESULTS.md and the YADE README show it
# ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def direct_sweep(sandbox):
    run(
        sandbox,
        "/usr/bin/python3 scenarios/split_bottom.py --preset quick --kc-ratios 0,0.4 --sensitivity 1 "
        "--threads 1 --out results/quick_sweep_direct",
        "python3 scenarios/split_bottom.py --kc-ratios --out --preset --sensitivity --threads",
        SMALL,
    )
    return sandbox / "results" / "quick_sweep_direct"


@documents("python3 scenarios/split_bottom.py --kc-ratios --out --preset --sensitivity --threads")
def test_split_bottom_sweep_with_sensitivity(direct_sweep):
    for kc in ("kc_0", "kc_0.4"):
        assert_run_files(direct_sweep / kc, analysed=False)
        for v in ("w0.5", "w2", "first_half", "second_half"):
            assert (direct_sweep / kc / "sensitivity" / v / "fields.npz").is_file()


@documents("python3 scenarios/split_bottom.py --kc-ratios --out --preset", "python3 scenarios/split_bottom.py --resume")
def test_split_bottom_reduced_sweep_killed_then_resumed(sandbox):
    # The reduced preset's sweep as docs/RESULTS.md starts it, killed after its first checkpoint
    # and continued as the next stage did; in a smaller ring (R_o = 45 mm) of the preset's 30°.
    res = run(
        sandbox,
        "/usr/bin/python3 scenarios/split_bottom.py --preset reduced --kc-ratios 0 " "--out results/reduced_sweep",
        "python3 scenarios/split_bottom.py --kc-ratios --out --preset",
        SMALL + ["--n-particles", "300", "--r-split", "0.03", "--r-outer", "0.045"],
        env_extra={kill_point.ENV: "shear:2"},
        check=False,
    )
    assert res.returncode == -signal.SIGKILL, res.stderr[-2000:]
    run(
        sandbox,
        "/usr/bin/python3 scenarios/split_bottom.py --resume results/reduced_sweep",
        "python3 scenarios/split_bottom.py --resume",
    )
    assert_run_files(sandbox / "results" / "reduced_sweep" / "kc_0", analysed=False)


@documents("python3 scenarios/split_bottom.py --kc-ratios --out --phi-f --preset --threads")
def test_split_bottom_phi_f_sweep_of_runs_readme(sandbox):
    # runs/README.md: the reduced preset's sweep at another plasticity depth, in the smaller ring of
    # the test above and with two kc/kp values; each run holds the plasticity depth it was given.
    run(
        sandbox,
        "/usr/bin/python3 scenarios/split_bottom.py --preset reduced --phi-f 0.2 --kc-ratios 0,0.2,0.4 "
        "--threads 1 --out results/reduced_phi_f0.2",
        "python3 scenarios/split_bottom.py --kc-ratios --out --phi-f --preset --threads",
        SMALL + ["--n-particles", "300", "--r-split", "0.03", "--r-outer", "0.045", "--kc-ratios", "0,0.4"],
    )
    for kc in ("kc_0", "kc_0.4"):
        d = sandbox / "results" / "reduced_phi_f0.2" / kc
        assert_run_files(d, analysed=False)
        assert json.loads((d / "config.json").read_text())["material"]["plasticity_depth"] == 0.2


@documents("python3 scenarios/split_bottom.py --out")
def test_split_bottom_with_flags_and_out(sandbox):
    flags = "--preset smoke --kc-ratio 0.2"  # the README's $FLAGS: any flags of the scenario
    run(
        sandbox,
        f"/usr/bin/python3 scenarios/split_bottom.py {flags} --out results/ours_rs".replace(f"{flags} ", ""),
        "python3 scenarios/split_bottom.py --out",
        shlex.split(flags) + SMALL,
    )
    assert_run_files(sandbox / "results" / "ours_rs", analysed=False)


# ------------------------------------------------------------------------------------------------
# The analysis
# ------------------------------------------------------------------------------------------------
@documents("python3 -m analysis")
def test_analysis_of_one_run_and_of_several(sandbox, quick_sweep):
    d = quick_sweep / "kc_0"
    for name in ("report.md", "summary.json"):
        (d / name).unlink()
    run(sandbox, "/usr/bin/python3 -m analysis results/quick_sweep/kc_0", "python3 -m analysis")
    assert (d / "report.md").is_file() and (d / "summary.json").is_file()
    run(
        sandbox,
        "/usr/bin/python3 -m analysis results/quick_sweep/kc_0 results/quick_sweep/kc_0.4",
        "python3 -m analysis",
    )
    assert (quick_sweep / "comparison" / "comparison.json").is_file()


@documents(
    "python3 -m analysis.results --out",
    "python3 -m analysis.results --keep-published --out",
    "python3 -m analysis.results --keep-published --out --pressure-class-width",
)
def test_publishing_a_sweep(sandbox, quick_sweep):
    run(
        sandbox,
        "/usr/bin/python3 -m analysis.results results/quick_sweep --out results/published",
        "python3 -m analysis.results --out",
    )
    pub = sandbox / "results" / "published"
    assert (pub / "tables.md").is_file() and (pub / "sweep.json").is_file()
    run(
        sandbox,
        "/usr/bin/python3 -m analysis.results results/quick_sweep --out results/published --keep-published",
        "python3 -m analysis.results --keep-published --out",
    )
    run(
        sandbox,
        "/usr/bin/python3 -m analysis.results results/quick_sweep --out results/published "
        "--keep-published --pressure-class-width 110",
        "python3 -m analysis.results --keep-published --out --pressure-class-width",
    )
    assert "110" in (pub / "tables.md").read_text()


@documents("python3 -m analysis.contact_history --r-range-mm")
def test_contact_history_of_a_run(sandbox, quick_sweep):
    res = run(
        sandbox,
        "/usr/bin/python3 -m analysis.contact_history results/quick_sweep/kc_0.4 --r-range-mm 35,75",
        "python3 -m analysis.contact_history --r-range-mm",
    )
    assert res.stdout.strip()


# ------------------------------------------------------------------------------------------------
# The YADE host
# ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def yade_smoke(sandbox):
    run(
        sandbox,
        "yade -x -n scenarios/yade/split_bottom_yade.py --preset smoke --out results/yade_smoke",
        "yade scenarios/yade/split_bottom_yade.py --out --preset",
        YADE_SMALL,
    )
    return sandbox / "results" / "yade_smoke"


@documents("yade scenarios/yade/split_bottom_yade.py --out --preset")
def test_yade_smoke_preset_and_its_analysis(sandbox, yade_smoke):
    for name in ("config.json", "fields.npz", "particles.npz", "run_stats.json"):
        assert (yade_smoke / name).is_file()
    run(sandbox, "/usr/bin/python3 -m analysis results/yade_smoke", "python3 -m analysis")
    assert (yade_smoke / "report.md").is_file()


@documents("yade scenarios/yade/split_bottom_yade.py --out")
def test_yade_with_flags_and_out(sandbox):
    flags = "--preset smoke --t-end 0.06"
    run(
        sandbox,
        "yade -x -n scenarios/yade/split_bottom_yade.py --out results/yade_rs",
        "yade scenarios/yade/split_bottom_yade.py --out",
        shlex.split(flags) + YADE_SMALL,
    )
    assert (sandbox / "results" / "yade_rs" / "fields.npz").is_file()


@documents("yade scenarios/yade/split_bottom_yade.py --help", "yade scenarios/yade/split_bottom_yade.py --sign-check")
def test_yade_help_and_sign_check(sandbox):
    res = run(
        sandbox,
        "yade -x -n scenarios/yade/split_bottom_yade.py --help",
        "yade scenarios/yade/split_bottom_yade.py --help",
    )
    assert "--preset" in res.stdout and "smoke_ring" in res.stdout
    res = run(
        sandbox,
        "yade -x -n scenarios/yade/split_bottom_yade.py --sign-check",
        "yade scenarios/yade/split_bottom_yade.py --sign-check",
    )
    assert '"ok": true' in res.stdout


@documents("python3 -m analysis --compare --out", "python3 -m analysis --compare --gamma-dot-c --out")
def test_compare_ours_with_yade(sandbox, quick_sweep, yade_smoke):
    run(
        sandbox,
        "/usr/bin/python3 -m analysis --compare results/quick_sweep/kc_0 results/yade_smoke "
        "--out results/ours_vs_yade",
        "python3 -m analysis --compare --out",
    )
    assert (sandbox / "results" / "ours_vs_yade" / "comparison.md").is_file()
    run(
        sandbox,
        "/usr/bin/python3 -m analysis --compare results/quick_sweep/kc_0 results/yade_smoke "
        "--gamma-dot-c 0.4 --out results/cmp_rs",
        "python3 -m analysis --compare --gamma-dot-c --out",
    )
    assert (sandbox / "results" / "cmp_rs" / "comparison.md").is_file()


# ------------------------------------------------------------------------------------------------
# runs/README.md: a sweep carried from one stage to the next
# ------------------------------------------------------------------------------------------------
@documents(
    "python3 scripts/staged_sweep.py start",
    "python3 scripts/staged_sweep.py status",
    "python3 scripts/staged_sweep.py stop",
    "python3 scripts/carry_runs.py restore",
)
def test_a_carried_sweep_is_continued_stopped_saved_and_restored(sandbox):
    sys.path.insert(0, str(ROOT / "scripts"))
    import carry_runs
    import engine_fingerprint

    first = sandbox / "results" / "smoke_sweep"
    long_small = SMALL + ["--t-end", "0.8", "--checkpoint-interval", "0.04"]
    res = run(
        sandbox,
        "./run.sh --preset smoke --kc-ratios 0",
        "./run.sh --kc-ratios --preset",
        long_small,
        env_extra={kill_point.ENV: "shear:2"},
        check=False,
    )
    assert res.returncode == 128 + signal.SIGKILL, res.stderr[-2000:]
    carried = sandbox / "results" / "carried"
    carry_runs.carry(first, carried, compress=True, prune=True, say=lambda *a: None)
    (carried / "FINGERPRINT").write_text(engine_fingerprint.fingerprint() + "\n")
    run(
        sandbox,
        "/usr/bin/python3 scripts/staged_sweep.py start results/carried results/second",
        "python3 scripts/staged_sweep.py start",
    )
    second = sandbox / "results" / "second"
    t0 = time.time()
    while "checkpoint t = 0.12" not in (second / "kc_0" / "log.txt").read_text():
        assert time.time() - t0 < 300, "the resumed run wrote no new checkpoint"
        time.sleep(0.2)
    res = run(
        sandbox,
        "/usr/bin/python3 scripts/staged_sweep.py status results/second",
        "python3 scripts/staged_sweep.py status",
    )
    assert res.stdout.strip()
    run(
        sandbox,
        "/usr/bin/python3 scripts/staged_sweep.py stop results/carried results/second",
        "python3 scripts/staged_sweep.py stop",
    )
    run(
        sandbox,
        "/usr/bin/python3 scripts/carry_runs.py restore results/carried results/third",
        "python3 scripts/carry_runs.py restore",
    )
    third = sandbox / "results" / "third"
    assert (third / "sweep.json").is_file() and (third / "kc_0" / "checkpoint" / "state.npz").is_file()
    run(sandbox, "./run.sh --resume results/third", "./run.sh --resume")
    assert_run_files(third / "kc_0")


# ------------------------------------------------------------------------------------------------
# The element test (README: "The element test")
# ------------------------------------------------------------------------------------------------
# The standard preset made as small as the smoke preset (the documented flags stay as written).
SHEAR_SMALL = [
    "--n-particles",
    "150",
    "--strain",
    "0.3",
    "--steady-strain",
    "0.1",
    "--prep-max-time",
    "0.5",
    "--dt",
    "5e-6",
    "--checkpoint-strain",
    "0.1",
    "--sample-strain",
    "0.005",
    "--n-blocks",
    "5",
    "--quiet",
]


def assert_shear_run(d: Path):
    for name in ("config.json", "packing.npz", "preparation.json", "timeseries.csv", "summary.json"):
        assert (d / name).is_file(), f"{d}: {name} missing"
    s = json.loads((d / "summary.json").read_text())
    assert s["mu"]["mean"] >= 0 and s["mu"]["stderr"] >= 0


@documents("python3 scenarios/simple_shear.py --out --preset")
def test_element_test_smoke_preset(sandbox):
    run(
        sandbox,
        "/usr/bin/python3 scenarios/simple_shear.py --preset smoke --out results/ss_smoke",
        "python3 scenarios/simple_shear.py --out --preset",
        ["--quiet"],
    )
    assert_shear_run(sandbox / "results" / "ss_smoke")


@documents(
    "python3 scenarios/simple_shear.py --friction --inertial-number --out --preset --pressure",
    "python3 scenarios/simple_shear.py --resume",
    "python3 scenarios/simple_shear.py --inertial-number --out --packing --preset",
)
def test_element_test_standard_run_resume_and_a_second_rate_from_its_packing(sandbox):
    res = run(
        sandbox,
        "/usr/bin/python3 scenarios/simple_shear.py --preset standard --friction 0 --pressure 100 "
        "--inertial-number 1e-2 --out results/ss_mu0",
        "python3 scenarios/simple_shear.py --friction --inertial-number --out --preset --pressure",
        SHEAR_SMALL,
    )
    d = sandbox / "results" / "ss_mu0"
    assert_shear_run(d)
    res = run(
        sandbox,
        "/usr/bin/python3 scenarios/simple_shear.py --resume results/ss_mu0",
        "python3 scenarios/simple_shear.py --resume",
    )  # finished: nothing to do
    assert "finished" in (d / "log.txt").read_text().splitlines()[-1], res.stderr
    run(
        sandbox,
        "/usr/bin/python3 scenarios/simple_shear.py --preset standard --inertial-number 3e-3 "
        "--packing results/ss_mu0/packing.npz --out results/ss_mu0_I3e-3",
        "python3 scenarios/simple_shear.py --inertial-number --out --packing --preset",
        [a for a in SHEAR_SMALL] + ["--friction", "0", "--pressure", "100"],
    )
    assert_shear_run(sandbox / "results" / "ss_mu0_I3e-3")


@documents(
    "python3 scenarios/simple_shear.py --friction --inertial-number --n-particles --out --preset --pressure --strain",
    "python3 scenarios/simple_shear.py --friction --inertial-number --kc-ratio --n-particles --out --packing "
    "--preset --pressure --strain",
    "python3 -m analysis.element --out --split-bottom",
)
def test_element_sweep_of_results_md_and_its_report(sandbox):
    # docs/RESULTS.md "μ(I), the walk and the audit": a preparation at p0, an adhesive run from its
    # packing, and the report against the published split-bottom bands.
    run(
        sandbox,
        "/usr/bin/python3 scenarios/simple_shear.py --preset standard --n-particles 1000 --strain 1.5 "
        "--pressure 400 --friction 0 --inertial-number 1e-2 --out results/et/mu0_p400_I1e-2",
        "python3 scenarios/simple_shear.py --friction --inertial-number --n-particles --out --preset --pressure "
        "--strain",
        SHEAR_SMALL,
    )
    run(
        sandbox,
        "/usr/bin/python3 scenarios/simple_shear.py --preset standard --n-particles 1000 --strain 1.5 "
        "--pressure 400 --packing results/et/mu0_p400_I1e-2/packing.npz --friction 0.01 --inertial-number 3e-3 "
        "--kc-ratio 0.1 --out results/et/kc01_p400_I3e-3",
        "python3 scenarios/simple_shear.py --friction --inertial-number --kc-ratio --n-particles --out --packing "
        "--preset --pressure --strain",
        SHEAR_SMALL,
    )
    for name in ("mu0_p400_I1e-2", "kc01_p400_I3e-3"):
        assert_shear_run(sandbox / "results" / "et" / name)
    run(
        sandbox,
        "/usr/bin/python3 -m analysis.element results/et/mu0_p400_I1e-2 results/et/kc01_p400_I3e-3 "
        "--out results/et/report --split-bottom docs/results/reduced/kc_0 docs/results/reduced/kc_0.1",
        "python3 -m analysis.element --out --split-bottom",
    )
    rep = sandbox / "results" / "et" / "report"
    data = json.loads((rep / "element_test.json").read_text())
    # the frictionless preparation meets no band (the published ones have μp = 0.01); the adhesive run meets kc_0.1
    assert len(data["series"]) == 2 and {m["split_bottom"] for m in data["matched"]} == {"kc_0.1"}
    assert (rep / "mu_I.png").is_file()


@documents("python3 -m analysis.band_audit")
def test_band_audit_of_analysis_readme(sandbox, default_run):
    # analysis/README.md: the split-bottom band in its own frame, on the default run of ./run.sh.
    run(sandbox, "/usr/bin/python3 -m analysis.band_audit results/quick_kc0", "python3 -m analysis.band_audit")
    a = json.loads((default_run / "band_audit.json").read_text())
    assert set(a["measures"]) == {"tau_over_p", "s_nphi_over_p", "s_nphi_over_s_nn_median"}
    assert (default_run / "band_audit.md").read_text().startswith("# Band audit")


@documents("python3 -m analysis.paper_figures --group --out")
def test_paper_figures_of_analysis_readme(sandbox):
    # analysis/README.md: the paper's Fig. 1 and Fig. 2 for two groups side by side, on synthetic runs
    # (analysis/testing.py) of three kc/kp each in place of the paper and reduced sweeps.
    sys.path.insert(0, str(ROOT))
    from analysis.testing import make_synthetic_run

    base = sandbox / "results" / "paper_figures_runs"
    for group, f_rotation in (("paper", 0.01), ("reduced", 0.02)):
        for kc in (0, 0.4, 1):
            make_synthetic_run(
                str(base / group / f"kc_{kc:g}"),
                mu=0.15 + 0.1 * kc,
                kc_ratio=kc,
                f_rotation=f_rotation,
                n_particles=300,
            )
    dirs = {
        g: " ".join(f"results/paper_figures_runs/{g}/kc_{kc:g}" for kc in (0, 0.4, 1)) for g in ("paper", "reduced")
    }
    run(
        sandbox,
        f"/usr/bin/python3 -m analysis.paper_figures --group paper {dirs['paper']} --group reduced "
        f"{dirs['reduced']} --out results/paper_figures",
        "python3 -m analysis.paper_figures --group --out",
    )
    out = sandbox / "results" / "paper_figures"
    data = json.loads((out / "paper_figures.json").read_text())
    assert [[r["kc_ratio"] for r in g["runs"]] for g in data["groups"]] == [[0, 0.4, 1]] * 2
    assert (out / "fig1.png").is_file() and (out / "fig2.png").is_file() and (out / "paper_figures.md").is_file()


@documents("python3 bench/hosts_speed.py --repeats")
def test_hosts_speed_of_scaling_md(sandbox, tmp_path):
    # docs/SCALING.md: the three hosts interleaved, on a 300-particle ring for 0.01 s, one round.
    out = tmp_path / "hosts"
    run(
        sandbox,
        "/usr/bin/python3 bench/hosts_speed.py --repeats 2",
        "python3 bench/hosts_speed.py --repeats",
        ["--repeats", "1", "--n-particles", "300", "--t-end", "0.01", "--t-avg-start", "0.005", "--out", str(out)],
    )
    res = json.loads((out / "hosts_speed.json").read_text())
    assert [(s["host"], s["cores"]) for s in res["summary"]] == [
        ("ours", 1),
        ("ours", 2),
        ("liggghts", 1),
        ("liggghts", 2),
        ("yade", 1),
    ]
    assert all(s["n_particles"] == 300 and s["particle_steps_per_s"] > 0 for s in res["summary"])


@documents(
    "python3 scripts/dt_study.py run --dts --kc-ratios --preset",
    "python3 scripts/dt_study.py one",
    "python3 scripts/dt_study.py report",
)
def test_dt_study_of_results_md(sandbox):
    # docs/RESULTS.md "The time step": the quick preset's study, on a 250-particle cell sheared for
    # 0.1 s (--config appended), then its report.
    tiny = sandbox / "results" / "dt_tiny.json"
    tiny.parent.mkdir(exist_ok=True)
    tiny.write_text(
        json.dumps(dict(n_particles=250, t_end=0.1, t_avg_start=0.04, avg_interval=0.02, settle_max_time=0.3))
    )
    run(
        sandbox,
        "/usr/bin/python3 scripts/dt_study.py run results/dt_quick --preset quick --kc-ratios 0,0.4 "
        "--dts 1e-6,2e-6,4e-6,6e-6",
        "python3 scripts/dt_study.py run --dts --kc-ratios --preset",
        ["--config", str(tiny)],
    )
    run(
        sandbox,
        "/usr/bin/python3 scripts/dt_study.py one results/dt_quick 0.4 1.01e-6",
        "python3 scripts/dt_study.py one",
    )
    run(sandbox, "/usr/bin/python3 scripts/dt_study.py report results/dt_quick", "python3 scripts/dt_study.py report")
    s = json.loads((sandbox / "results" / "dt_quick" / "dt_study.json").read_text())
    assert sorted((r["kc_ratio"], r["dt"]) for r in s["rows"] if r["finished"]) == sorted(
        [(k, t) for k in (0.0, 0.4) for t in (1e-6, 2e-6, 4e-6, 6e-6)] + [(0.4, 1.01e-6)]
    )
    assert set(s["verdict"]) == {"0", "0.4"}


@documents(
    "python3 scenarios/simple_shear.py --friction --out --preset",
    "python3 scenarios/simple_shear.py --out --packing --preset",
)
def test_element_test_runs_of_results_md(sandbox):
    # docs/RESULTS.md "The element test": a frictionless run, then μp = 0.01 from its packing.
    run(
        sandbox,
        "/usr/bin/python3 scenarios/simple_shear.py --preset standard --friction 0 --out results/std_mu0",
        "python3 scenarios/simple_shear.py --friction --out --preset",
        SHEAR_SMALL,
    )
    assert_shear_run(sandbox / "results" / "std_mu0")
    run(
        sandbox,
        "/usr/bin/python3 scenarios/simple_shear.py --preset standard --packing results/std_mu0/packing.npz "
        "--out results/std_mu001",
        "python3 scenarios/simple_shear.py --out --packing --preset",
        SHEAR_SMALL,
    )
    assert_shear_run(sandbox / "results" / "std_mu001")
    cfg = json.loads((sandbox / "results" / "std_mu001" / "config.json").read_text())
    assert cfg["parameters"]["friction"] == 0.01  # the standard preset's (the paper's) friction


# ------------------------------------------------------------------------------------------------
# scenarios/liggghts/README.md: the LIGGGHTS law probe, ours on the same path, LIGGGHTS by hand
# ------------------------------------------------------------------------------------------------
LIGGGHTS_LOOP = (
    "--kp 500 --k1 100 --kc 200 --phi-f 0.05 --gamma-n 0 --radius 1e-3 "
    "--path 0,0.06,0.02,0,0.10,0.03,-0.01 --speed 0.01 --dt 1e-6"
)


def read_csv_columns(path: Path) -> dict:
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    rows = [[float(v) for v in line.split(",")] for line in lines[1:]]
    return {n: [r[i] for r in rows] for i, n in enumerate(names)}


@documents(
    "python3 scenarios/liggghts/law_probe_liggghts.py --dt --gamma-n --k1 --kc --kp --out --path --phi-f "
    "--radius --speed",
    "python3 scenarios/contact_loop.py --dt --gamma-n --k1 --kc --kp --no-plot --out --path --phi-f --radius "
    "--speed",
    "python3 scenarios/liggghts/law_probe_liggghts.py --kc --kt --mu --out --path --shear-path",
    "python3 scenarios/liggghts/law_probe_liggghts.py --kc --np --out",
    "mpirun --allow-run-as-root --oversubscribe",
)
def test_liggghts_probe_ours_on_the_same_path_and_liggghts_by_hand(sandbox):
    out = sandbox / "results" / "liggghts"
    run(
        sandbox,
        f"/usr/bin/python3 scenarios/liggghts/law_probe_liggghts.py {LIGGGHTS_LOOP} " "--out results/liggghts/loop.csv",
        "python3 scenarios/liggghts/law_probe_liggghts.py --dt --gamma-n --k1 --kc --kp --out --path --phi-f "
        "--radius --speed",
    )
    run(
        sandbox,
        f"/usr/bin/python3 scenarios/contact_loop.py {LIGGGHTS_LOOP} --out results/liggghts/ours.csv " "--no-plot",
        "python3 scenarios/contact_loop.py --dt --gamma-n --k1 --kc --kp --no-plot --out --path --phi-f --radius "
        "--speed",
    )
    theirs, ours = read_csv_columns(out / "loop.csv"), read_csv_columns(out / "ours.csv")
    assert len(theirs["fn"]) == len(ours["fn"]) == 33001
    assert max(abs(a - b) for a, b in zip(theirs["fn"], ours["fn"])) <= 1e-12  # [N], as the README says
    run(
        sandbox,
        "/usr/bin/python3 scenarios/liggghts/law_probe_liggghts.py --kc 200 --kt 20 --mu 0.05 "
        "--path 0,0.04 --shear-path 0,0.06,-0.06,0 --out results/liggghts/shear.csv",
        "python3 scenarios/liggghts/law_probe_liggghts.py --kc --kt --mu --out --path --shear-path",
    )
    shear = read_csv_columns(out / "shear.csv")
    assert max(shear["ft"]) > 5e-4 and min(shear["x"]) < 0 < max(shear["x"])
    run(
        sandbox,
        "/usr/bin/python3 scenarios/liggghts/law_probe_liggghts.py --kc 200 --np 2 "
        "--out results/liggghts/loop_np2.csv",
        "python3 scenarios/liggghts/law_probe_liggghts.py --kc --np --out",
    )
    assert read_csv_columns(out / "loop_np2.csv")["fn"] == theirs["fn"]
    # LIGGGHTS by hand, in the probe's directory, on the input the first probe run left there
    command = "mpirun --allow-run-as-root --oversubscribe -np 2 liggghts -in loop.in -log loop_np2.log"
    assert dc.signature(command) == "mpirun --allow-run-as-root --oversubscribe"
    res = subprocess.run(shlex.split(command), cwd=out, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    grid = [
        line.split() for line in (out / "loop_np2.log").read_text().splitlines() if line.endswith("MPI processor grid")
    ]
    assert grid and int(grid[0][0]) * int(grid[0][2]) * int(grid[0][4]) == 2  # "1 by 1 by 2 MPI ..."
    assert (out / "loop.dump").is_file()


@documents("python3 scenarios/liggghts/pile_mpi.py --np --out")
def test_liggghts_stack_on_one_and_two_ranks(sandbox):
    res = run(
        sandbox,
        "/usr/bin/python3 scenarios/liggghts/pile_mpi.py --np 2 --out results/liggghts/pile",
        "python3 scenarios/liggghts/pile_mpi.py --np --out",
    )
    result = json.loads((sandbox / "results" / "liggghts" / "pile" / "result.json").read_text())
    # the numbers scenarios/liggghts/README.md quotes
    assert result["force_np1"] == pytest.approx(-5.259780093247251e-3, rel=1e-15)
    assert result["force_np2"] == pytest.approx(-5.259780093247252e-3, rel=1e-15)
    assert result["weight"] == pytest.approx(5.259780084346175e-3, rel=1e-15)
    assert result["max_position_difference"] == 0.0
    assert "largest position difference 0.0 m" in res.stdout
    assert "1 by 2 by 1 MPI processor grid" in (sandbox / "results" / "liggghts" / "pile" / "np2.log").read_text()


# The element test in YADE (scenarios/yade/README.md: "The element test in YADE")
# ------------------------------------------------------------------------------------------------
# The documented production run made small: 150 particles (the smoke packing), strain 0.03.
YADE_SHEAR_SMALL = [
    "--n-particles",
    "150",
    "--strain",
    "0.03",
    "--steady-strain",
    "0.01",
    "--sample-strain",
    "0.005",
    "--n-blocks",
    "2",
    "--quiet",
]


@documents(
    "yade scenarios/yade/simple_shear_yade.py --out --preset",
    "yade scenarios/yade/simple_shear_yade.py --check",
    "yade scenarios/yade/simple_shear_yade.py --friction --inertial-number --n-particles --out --packing "
    "--preset --steady-strain --strain --threads",
)
def test_yade_element_test_smoke_check_and_a_run_from_our_packing(sandbox):
    run(
        sandbox,
        "yade -x -n scenarios/yade/simple_shear_yade.py --preset smoke --out results/yade_ss_smoke",
        "yade scenarios/yade/simple_shear_yade.py --out --preset",
        ["--quiet"],
    )
    smoke = sandbox / "results" / "yade_ss_smoke"
    assert_shear_run(smoke)
    assert json.loads((smoke / "config.json").read_text())["host"] == "yade"
    res = run(
        sandbox,
        "yade -x -n scenarios/yade/simple_shear_yade.py --check",
        "yade scenarios/yade/simple_shear_yade.py --check",
    )
    assert '"ok": true' in res.stdout
    # The README's run from our N = 1000 packing, here from the smoke packing (150 particles) put where
    # the README's packing lies.
    packing = sandbox / "results" / "et" / "mu0_I1e-2" / "packing.npz"
    packing.parent.mkdir(parents=True)
    packing.write_bytes((smoke / "packing.npz").read_bytes())
    run(
        sandbox,
        "yade -x -n scenarios/yade/simple_shear_yade.py --preset standard --n-particles 1000 "
        "--packing results/et/mu0_I1e-2/packing.npz --friction 0 --inertial-number 0.01 --strain 1.5 "
        "--steady-strain 0.5 --threads 1 --out results/yade_et/mu0_I1e-2",
        "yade scenarios/yade/simple_shear_yade.py --friction --inertial-number --n-particles --out --packing --preset "
        "--steady-strain --strain --threads",
        YADE_SHEAR_SMALL,
    )
    assert_shear_run(sandbox / "results" / "yade_et" / "mu0_I1e-2")


# ------------------------------------------------------------------------------------------------
# scenarios/liggghts/README.md: the split-bottom cell on LIGGGHTS
# ------------------------------------------------------------------------------------------------
# The smoke-sized cell shrunk to the tiny ring of tests/python/test_liggghts_split_bottom.py (the
# flags appended override the documented ones).
LIGGGHTS_TINY = LIGGGHTS_RING


@documents(
    "python3 scenarios/liggghts/split_bottom_liggghts.py --avg-interval --out --preset --t-avg-start " "--t-end",
    "python3 scenarios/liggghts/split_bottom_liggghts.py --avg-interval --hostfile --np --out --packing "
    "--preset --t-avg-start --t-end",
    "python3 scenarios/split_bottom.py --out --preset",
    "python3 -m analysis --compare",
    "python3 scenarios/liggghts/split_bottom_liggghts.py --out --packing --preset",
    "python3 -m analysis --compare --out",
)
def test_liggghts_split_bottom_on_one_and_two_ranks_analysed_and_compared(sandbox):
    res = sandbox / "results" / "liggghts"
    flags = "--preset smoke --t-end 0.02 --t-avg-start 0.01 --avg-interval 0.005"
    script = "/usr/bin/python3 scenarios/liggghts/split_bottom_liggghts.py"
    run(
        sandbox,
        f"{script} {flags} --out results/liggghts/smoke_np1",
        "python3 scenarios/liggghts/split_bottom_liggghts.py --avg-interval --out --preset --t-avg-start --t-end",
        LIGGGHTS_TINY,
    )
    run(
        sandbox,
        f"{script} {flags} --np 2 --hostfile scenarios/liggghts/hostfile.localhost "
        "--packing results/liggghts/smoke_np1/packing.npz --out results/liggghts/smoke_np2",
        "python3 scenarios/liggghts/split_bottom_liggghts.py --avg-interval --hostfile --np --out --packing "
        "--preset --t-avg-start --t-end",
        LIGGGHTS_TINY,
    )
    s1, s2 = (json.loads((res / d / "run_stats.json").read_text()) for d in ("smoke_np1", "smoke_np2"))
    assert s1["n_ranks"] == 1 and s2["n_ranks"] == 2 and s1["n_particles"] == s2["n_particles"] == 1000
    assert s2["processor_grid"] == "1 by 2 by 1 MPI processor grid"
    assert "--hostfile" in (res / "smoke_np2" / "log.txt").read_text()
    run(sandbox, "/usr/bin/python3 -m analysis results/liggghts/smoke_np1", "python3 -m analysis", ["--no-figures"])
    assert "mu_macro" in json.loads((res / "smoke_np1" / "summary.json").read_text())
    run(
        sandbox,
        "/usr/bin/python3 scenarios/split_bottom.py --preset smoke --out results/liggghts/smoke_ours",
        "python3 scenarios/split_bottom.py --out --preset",
        LIGGGHTS_TINY,
    )
    out = run(
        sandbox,
        "/usr/bin/python3 -m analysis --compare results/liggghts/smoke_ours " "results/liggghts/smoke_np1",
        "python3 -m analysis --compare",
        ["--no-figures"],
    )
    assert "liggghts" in out.stdout + "".join(p.read_text() for p in sandbox.glob("results/liggghts/**/*.md"))
    run(
        sandbox,
        f"{script} --preset smoke --packing results/liggghts/smoke_np1/packing.npz "
        "--out results/liggghts/smoke_full",
        "python3 scenarios/liggghts/split_bottom_liggghts.py --out --packing " "--preset",
        LIGGGHTS_TINY,
    )
    run(
        sandbox,
        "/usr/bin/python3 -m analysis --compare results/liggghts/smoke_ours results/liggghts/smoke_full "
        "--out results/liggghts/smoke_compare",
        "python3 -m analysis --compare --out",
        ["--no-figures"],
    )
    table = (res / "smoke_compare" / "comparison.md").read_text()
    assert "liggghts:smoke_full" in table and "yade_ext:smoke_ours" in table
    # the numbers the README quotes are those of the committed outputs
    m1, m2 = (
        json.loads((ROOT / "scenarios" / "liggghts" / "measured" / d / "run_stats.json").read_text())
        for d in ("smoke_np1", "smoke_np2")
    )
    assert round(m1["wall_time_s"], 1) == 19.8 and round(m2["wall_time_s"], 1) == 66.7
    assert m1["n_particles"] + m1["n_wall_particles"] == 12348 and m1["steps"] == m2["steps"] == 4000
    full = json.loads((ROOT / "scenarios" / "liggghts" / "measured" / "smoke_full" / "run_stats.json").read_text())
    assert round(full["wall_time_s"], 1) == 732.5 and full["steps"] == 120000 and full["n_snapshots"] == 21
    assert abs(full["wall_force_over_weight"]["mean"] - 1) < 0.002
    assert max(abs(w - 1) for w in full["wall_force_over_weight"]["per_snapshot"]) < 0.012
    compared = (ROOT / "scenarios" / "liggghts" / "measured" / "smoke_compare" / "comparison.md").read_text()
    assert "| liggghts:smoke_full | liggghts | 0 | 0.2074 ± 0.011 |" in compared
    assert "| yade_ext:smoke_ours | yade_ext | 0 | 0.1969 ± 0.034 |" in compared
