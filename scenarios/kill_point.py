"""Kill points: deterministic SIGKILL at a named place of a run, for the resume tests.

A run started with ``YADE_EXT_KILL_AT=NAME`` (or ``NAME:K``) kills itself with SIGKILL the first
(or K-th) time it passes ``kill_point(NAME)``: on disk the same as a user's ``kill -9`` or a power
cut at that moment, but at a reproducible place. Unset (always, outside the tests), a
kill point costs one dictionary lookup.

Names used by scenarios/split_bottom.py: insertion, settling, wall_cut, write:<file name> (inside
an atomic write, after the temporary file is complete and before it replaces the old one),
shear (after a shear chunk, before its checkpoint), fields_write, finish.
"""
from __future__ import annotations

import os
import signal

ENV = "YADE_EXT_KILL_AT"
_passes: dict[str, int] = {}


def kill_point(name: str) -> None:
    spec = os.environ.get(ENV)
    if not spec:
        return
    target, _, count = spec.rpartition(":")
    if not count.isdigit():  # NAME alone (names may hold ':' themselves, as write:state.npz)
        target, count = spec, "1"
    if target != name:
        return
    _passes[name] = _passes.get(name, 0) + 1
    if _passes[name] >= int(count):
        os.kill(os.getpid(), signal.SIGKILL)
