#!/usr/bin/env bash
# ./test.sh — install what is missing, build, run every test (GoogleTest via ctest, then pytest).
# Exits non-zero on any failure. Extra arguments go to pytest (e.g. ./test.sh -k vtk).
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$ROOT"
"$ROOT/scripts/bootstrap.sh" || exit 1
BUILD="${YADE_EXT_BUILD_DIR:-$ROOT/build}"
echo "== C++ tests (ctest) =="
( cd "$BUILD" && ctest --output-on-failure -j "$(nproc)" -E '^pytest$' ) ; cpp=$?
echo "== Python tests (pytest) =="
# -rs: every skipped test is listed with its reason
/usr/bin/python3 -m pytest -q -rs -p no:cacheprovider tests/python "$@" ; py=$?
echo "== summary: C++ tests $([ $cpp = 0 ] && echo passed || echo FAILED), Python tests $([ $py = 0 ] && echo passed || echo FAILED) =="
[ $cpp = 0 ] && [ $py = 0 ]
