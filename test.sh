#!/usr/bin/env bash
# ./test.sh — install what is missing, build, run every test (GoogleTest via ctest, then pytest).
# Exits non-zero on any failure. Extra arguments go to pytest (e.g. ./test.sh -k vtk).
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$ROOT"
"$ROOT/scripts/bootstrap.sh" --tests || exit 1
BUILD="${YADE_EXT_BUILD_DIR:-$ROOT/build}"
echo "== C++ tests (ctest) =="
( cd "$BUILD" && ctest --output-on-failure -j "$(nproc)" -E '^pytest$' ) ; cpp=$?
echo "== Python tests (pytest) =="
# -rs: every skipped test is listed with its reason. One worker per core (pytest-xdist), each test
# file on one worker (--dist loadfile: a file's module fixtures are made once); most tests wait on
# a single-threaded scenario process, so two workers nearly halve the time on 2 cores.
# Tests that fix --threads 2 (the 1- vs 2-thread bitwise checks) then share the cores with the other
# worker: OpenMP's passive wait keeps such a team from spinning against it (same bits,
# docs/PERFORMANCE.md, "Speed under shared load").
workers=()
if [ "$(nproc)" -gt 1 ]; then
  workers=(-n "$(nproc)" --dist loadfile)
  export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
fi
/usr/bin/python3 -m pytest -q -rs -p no:cacheprovider "${workers[@]}" tests/python "$@" ; py=$?
echo "== summary: C++ tests $([ $cpp = 0 ] && echo passed || echo FAILED), Python tests $([ $py = 0 ] && echo passed || echo FAILED) =="
[ $cpp = 0 ] && [ $py = 0 ]
