"""The code's format and lint, kept over the whole tree: black and flake8 for Python (settings in
pyproject.toml and .flake8), clang-format for C++ (.clang-format). The bootstrap installs the three
tools for the tests; a missing one fails here. To fix a failure: `black .`, then the remaining
flake8 messages by hand, and `clang-format -i FILE` for the C++ files named."""
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CPP_SUFFIXES = (".cpp", ".hpp", ".h", ".cu", ".cuh")


def tracked(*suffixes):
    """The files of the checkout with these suffixes (tracked or new, not ignored)."""
    out = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    return [f for f in out if f.endswith(suffixes) and (ROOT / f).is_file()]


def tool(name):
    path = shutil.which(name)
    assert path, f"{name} is missing: ./test.sh installs it (scripts/bootstrap.sh --tests)"
    return path


def test_python_is_black_formatted():
    files = tracked(".py")
    assert len(files) > 50
    res = subprocess.run([tool("black"), "--check", "--quiet", *files], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, "not black-formatted (run `black .`):\n" + res.stderr[-3000:]


def test_python_passes_flake8():
    res = subprocess.run([tool("flake8"), *tracked(".py")], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, "flake8:\n" + res.stdout[-3000:] + res.stderr[-1000:]


def test_cpp_is_clang_formatted():
    files = tracked(*CPP_SUFFIXES)
    assert len(files) > 50
    res = subprocess.run(
        [tool("clang-format"), "--dry-run", "--Werror", *files], cwd=ROOT, capture_output=True, text=True
    )
    bad = sorted({line.split(":")[0] for line in res.stderr.splitlines() if ": error:" in line})
    assert res.returncode == 0, f"{len(bad)} file(s) not clang-formatted (clang-format -i FILE): " + ", ".join(bad[:20])


def test_the_checks_catch_a_badly_formatted_file(tmp_path):
    """The three tools find what they are to find (each check above can fail)."""
    bad_py = tmp_path / "bad.py"
    bad_py.write_text("import os\nx = [1,2 ,3]\n")
    assert subprocess.run([tool("black"), "--check", "--quiet", str(bad_py)], cwd=ROOT).returncode != 0
    assert subprocess.run([tool("flake8"), str(bad_py)], cwd=ROOT, capture_output=True).returncode != 0
    bad_cpp = tmp_path / "bad.cpp"
    bad_cpp.write_text("int  f( int a ){return a;}\n")
    res = subprocess.run(
        [tool("clang-format"), "--dry-run", "--Werror", f"--style=file:{ROOT / '.clang-format'}", str(bad_cpp)],
        cwd=ROOT,
        capture_output=True,
    )
    assert res.returncode != 0
