"""scripts/bootstrap.sh: a failed build fails loudly with the compiler's message; after it,
`import yade_ext` works from any directory and inside YADE (the .pth file it writes)."""
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BOOTSTRAP = ROOT / "scripts" / "bootstrap.sh"


def test_a_failing_build_exits_1_and_shows_the_compiler_error(tmp_path):
    """A copy of the sources with one broken file: the bootstrap must not report success."""
    src = tmp_path / "src"
    for part in ("CMakeLists.txt", "yade_ext", "tests/cpp", "bench", "scripts"):
        target = src / part
        if (ROOT / part).is_dir():
            shutil.copytree(ROOT / part, target, ignore=shutil.ignore_patterns("*.so", "__pycache__", "cache"))
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / part, target)
    broken = src / "yade_ext" / "core" / "parameter.hpp"
    broken.write_text(broken.read_text() + "\nthis_is_not_cpp bootstrap_failure_test;\n")
    pth = sorted(Path("/usr/local/lib").glob("python3*/dist-packages/yade_ext.pth"))
    saved = {p: p.read_bytes() for p in pth}  # a bootstrap that wrongly succeeded would repoint them
    try:
        res = subprocess.run(
            ["bash", str(src / "scripts" / "bootstrap.sh")],
            capture_output=True,
            text=True,
            env={"PATH": "/usr/bin:/bin", "YADE_EXT_BUILD_DIR": str(tmp_path / "build"), "HOME": str(tmp_path)},
            timeout=900,
        )
    finally:
        for p, data in saved.items():
            p.write_bytes(data)
    assert res.returncode == 1, (res.returncode, res.stderr[-2000:])
    assert "this_is_not_cpp" in res.stderr and "error" in res.stderr  # the compiler's own message
    assert "[bootstrap] error: the build failed" in res.stderr
    assert (tmp_path / "build" / "build.log").is_file()


def test_an_unknown_argument_is_refused_before_any_work():
    res = subprocess.run(["bash", str(BOOTSTRAP), "--test"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert res.stderr.strip() == "[bootstrap] error: unknown argument '--test' (allowed: --tests)"


def test_yade_ext_imports_from_any_directory(tmp_path):
    """./test.sh ran the bootstrap: the module is found without a path set by the caller."""
    res = subprocess.run(
        ["/usr/bin/python3", "-c", "import yade_ext; print(yade_ext.__file__)"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={"PATH": "/usr/bin:/bin", "HOME": "/root"},
        timeout=60,
    )
    assert res.returncode == 0, res.stderr
    assert Path(res.stdout.strip()).resolve().is_relative_to(ROOT.resolve())


def test_yade_ext_imports_inside_yade(tmp_path):
    script = tmp_path / "probe.py"
    script.write_text("import yade_ext\nprint('FOUND', yade_ext.__file__)\n")
    res = subprocess.run(["yade", "-n", "-x", str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    line = next((x for x in res.stdout.splitlines() if x.startswith("FOUND ")), None)
    assert line is not None, (res.returncode, res.stdout[-2000:], res.stderr[-2000:])
    assert Path(line.split(" ", 1)[1]).resolve().is_relative_to(ROOT.resolve())


def test_a_second_build_of_one_build_directory_waits_for_the_first(tmp_path):
    """Two bootstraps of one build directory (two ./run.sh started together, or the tests'
    sandboxes, which share build/) do not compile into the same files at once: the second waits
    for the first's lock (held here) before it configures or builds anything."""
    import fcntl

    build = tmp_path / "build"
    build.mkdir()
    env = {"PATH": "/usr/bin:/bin", "YADE_EXT_BUILD_DIR": str(build), "HOME": str(tmp_path)}
    with open(build / ".bootstrap.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        p = subprocess.Popen(
            ["bash", str(BOOTSTRAP)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
        )
        try:
            line = ""
            while line is not None and "[bootstrap]" not in line:
                line = p.stdout.readline() or None  # the bootstrap's first line of its own
            assert line is not None and "waiting for another build" in line, line
            assert p.poll() is None  # still waiting
            assert not (build / "CMakeCache.txt").exists() and not (build / "build.log").exists()
        finally:
            p.kill()
            p.wait()
