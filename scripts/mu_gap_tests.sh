#!/bin/bash
# The tests of the mu_macro gap in docs/RESULTS.md: the quick preset at kc = 0 with one parameter
# changed at a time, two runs at a time on one thread each (about 10 min per run here), each
# analysed with `python3 -m analysis`. Usage: scripts/mu_gap_tests.sh OUT_DIR
set -u
[ $# -eq 1 ] || { echo "usage: $0 OUT_DIR" >&2; exit 2; }
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=$(mkdir -p "$1" && cd "$1" && pwd)
cd "$ROOT"
run() {
  local name=$1; shift
  /usr/bin/python3 scenarios/split_bottom.py --preset quick --kc-ratio 0 --threads 1 --quiet \
      --out "$OUT/$name" "$@" > "$OUT/$name.log" 2>&1 &&
    /usr/bin/python3 -m analysis "$OUT/$name" >> "$OUT/$name.log" 2>&1
  echo "$name rc=$?" >> "$OUT/done.txt"
}
run base & run phif0.02 --phi-f 0.02 & wait
run phif0.1 --phi-f 0.1 & run elastic --k1 500 & wait
run poly0.33 --polydispersity 0.33 & run mu0 --friction 0 & wait
cat "$OUT/done.txt"
