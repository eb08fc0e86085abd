#!/usr/bin/env bash
# Shared set-up of ./run.sh and ./test.sh: install whatever is missing from Debian, configure and
# build (Release), and make `import yade_ext` work from any directory (a .pth file in the system
# Python's site directory naming this checkout). Idempotent: a second call installs nothing and
# rebuilds only what changed.
#   scripts/bootstrap.sh          what a run needs (./run.sh)
#   scripts/bootstrap.sh --tests  also the test tools, the microbenchmarks and the independent
#                                 engines (YADE, LIGGGHTS + Open MPI) (./test.sh)
# A failed build prints the compiler's messages (the end of BUILD/build.log) and exits 1.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tests=0
for a in "$@"; do
  case "$a" in
    --tests) tests=1 ;;
    *) echo "[bootstrap] error: unknown argument '$a' (allowed: --tests)" >&2; exit 2 ;;
  esac
done
PACKAGES=(
  g++ cmake make ninja-build pkg-config  # compiler and build system (Ninja: a no-op build in 0.1 s)
  libeigen3-dev                      # small vectors/tensors
  libvtk9-dev                        # VTK files (ParaView output)
  pybind11-dev python3-dev           # the Python module
  python3-numpy python3-scipy python3-matplotlib  # analysis, fits, plots
)
TEST_PACKAGES=(
  python3-pytest python3-pytest-xdist  # Python tests (xdist: one worker per core in ./test.sh)
  python3-vtk9                       # reads our VTK files back in the tests
  libgtest-dev libgmock-dev          # C++ tests
  libbenchmark-dev                   # microbenchmarks
  yade                               # the independent reference (law cross-check, YADE host)
  liggghts openmpi-bin               # LIGGGHTS 3.8.0 and mpirun: the second independent engine and host
  black flake8 clang-format          # the code's format and lint (tests/python/test_style.py)
)
((tests)) && PACKAGES+=("${TEST_PACKAGES[@]}")
missing=()
# One dpkg-query for all packages (./run.sh calls this every time: it must cost nothing).
installed="$(dpkg-query -W -f='${Package} ${Status}\n' "${PACKAGES[@]}" 2>/dev/null | awk '/install ok installed/ {print $1}')"
for p in "${PACKAGES[@]}"; do
  grep -qx -- "$p" <<<"$installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "[bootstrap] installing from Debian: ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null || { echo "[bootstrap] error: need root or sudo to install ${missing[*]}" >&2; exit 1; }
    SUDO=sudo
  fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
BUILD="${YADE_EXT_BUILD_DIR:-$ROOT/build}"
mkdir -p "$BUILD"
# GoogleTest and Google Benchmark targets only where their packages are installed (--tests); a
# build directory configured with them keeps them.
want=OFF
((tests)) && want=ON
# One build of a build directory at a time: two ./run.sh started together (or the tests' sandboxes,
# which share the checkout's build/) would otherwise compile into the same files at once.
mkdir -p "$BUILD"
exec 9>"$BUILD/.bootstrap.lock"
if ! flock -n 9; then
  echo "[bootstrap] waiting for another build of $BUILD to finish"
  flock 9
fi
have="$(sed -n 's/^YADE_EXT_TESTS:BOOL=//p' "$BUILD/CMakeCache.txt" 2>/dev/null || true)"
if [ ! -f "$BUILD/CMakeCache.txt" ] || { [ "$want" = ON ] && [ "$have" != ON ]; }; then
  generator=()
  [ -f "$BUILD/CMakeCache.txt" ] || { command -v ninja >/dev/null && generator=(-G Ninja); }
  if ! cmake -S "$ROOT" -B "$BUILD" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
      -DPython3_EXECUTABLE=/usr/bin/python3 -DYADE_EXT_TESTS="$want" -DYADE_EXT_BENCH="$want" \
      >"$BUILD/configure.log" 2>&1; then
    tail -n 40 "$BUILD/configure.log" >&2
    echo "[bootstrap] error: cmake configuration failed (full log: $BUILD/configure.log)" >&2
    exit 1
  fi
fi
echo "[bootstrap] building in $BUILD"
if ! cmake --build "$BUILD" -j "$(nproc)" >"$BUILD/build.log" 2>&1; then
  grep -E -A3 "error|Error" "$BUILD/build.log" | head -n 60 >&2 || true
  tail -n 20 "$BUILD/build.log" >&2
  echo "[bootstrap] error: the build failed (full log: $BUILD/build.log)" >&2
  exit 1
fi
grep -E "warning:" "$BUILD/build.log" || true  # -Wall -Wextra: a warning is shown, not hidden
# `import yade_ext` from anywhere (also inside YADE, which runs the same /usr/bin/python3): a .pth
# file naming this checkout in the first site directory that is writable.
site="$(/usr/bin/python3 - <<'EOF'
import os, site
dirs = site.getsitepackages() + [site.getusersitepackages()]
for d in dirs:
    try:
        os.makedirs(d, exist_ok=True)
    except OSError:
        continue
    if os.access(d, os.W_OK):
        print(d)
        break
EOF
)"
if [ -n "$site" ]; then
  [ "$(cat "$site/yade_ext.pth" 2>/dev/null || true)" = "$ROOT" ] || echo "$ROOT" >"$site/yade_ext.pth"
else
  echo "[bootstrap] note: no writable Python site directory; import yade_ext from $ROOT only" >&2
fi
