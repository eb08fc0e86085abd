"""The shell commands that the documentation shows, and their signatures.

A documented command is a line of a fenced code block (no language, or sh/bash/console/shell) in a
Markdown file of the repository (generated reports under docs/results/ and bench/results/ are
not documentation) whose first word is one of our entry points: ./run.sh, ./test.sh,
/usr/bin/python3 (or python3), yade, bench/run.sh, mpirun. Backslash continuations are joined;
a trailing "# comment" is dropped.

Its signature is the program (the script, or ``python3 -m MODULE``) and the sorted set of its
flags, values left out: ``./run.sh --kc-ratio --out --preset``. tests/python/test_documented_commands.py
runs every signature through the same entry point on a tiny cell, and fails for a documented
signature that it does not run.
"""
from __future__ import annotations

import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ENTRY_POINTS = ("./run.sh", "./test.sh", "/usr/bin/python3", "python3", "yade", "bench/run.sh", "mpirun")
SHELL_LANGUAGES = ("", "sh", "bash", "console", "shell")
NOT_DOCUMENTATION = ("docs/results/", "bench/results/", "build/", ".git/")


def documentation_files() -> list[Path]:
    return sorted(
        p for p in ROOT.rglob("*.md") if not any(str(p.relative_to(ROOT)).startswith(d) for d in NOT_DOCUMENTATION)
    )


def commands_in(text: str) -> list[str]:
    out = []
    for m in re.finditer(r"^```([\w-]*)[^\n]*\n(.*?)^```", text, re.S | re.M):
        if m.group(1).lower() not in SHELL_LANGUAGES:
            continue
        joined = re.sub(r"\s*\\\n\s*", " ", m.group(2))
        for line in joined.splitlines():
            line = re.sub(r"\s+#.*$", "", line.strip()).strip()
            if line.startswith("$ "):
                line = line[2:]
            if line and line.split()[0] in ENTRY_POINTS:
                out.append(line)
    return out


def documented_commands() -> list[tuple[str, str]]:
    """(file relative to the repository, command) for every documented command."""
    found = []
    for path in documentation_files():
        for cmd in commands_in(path.read_text()):
            found.append((str(path.relative_to(ROOT)), cmd))
    return found


def signature(command: str) -> str:
    words = shlex.split(command.replace("[", " ").replace("]", " "))
    if words[0] in ("/usr/bin/python3", "python3"):
        program = "python3 " + (f"-m {words[2]}" if words[1] == "-m" else words[1])
        rest = words[3:] if words[1] == "-m" else words[2:]
    elif words[0] == "yade":
        scripts = [w for w in words[1:] if w.endswith(".py")]
        program = "yade " + (scripts[0] if scripts else "")
        rest = words[words.index(scripts[0]) + 1 :] if scripts else words[1:]
    else:
        program, rest = words[0], words[1:]
    flags = sorted({w.split("=", 1)[0] for w in rest if w.startswith("--")})
    # A script's subcommand (carry_runs.py save, staged_sweep.py start) is part of the program.
    if rest and re.fullmatch(r"[a-z_]+", rest[0]) and program.endswith(".py"):
        program += " " + rest[0]
    return " ".join([program] + flags)
