#!/usr/bin/env bash
# ./run.sh [flags] — install what is missing, build, run the split-bottom scenario (default: the
# quick preset, kc/kp = 0, into results/quick_kc0), then analyse it (report.md, figures).
# All flags go to scenarios/split_bottom.py; ./run.sh --help lists them with units and defaults.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$ROOT"
for a in "$@"; do
  if [ "$a" = "-h" ] || [ "$a" = "--help" ]; then exec /usr/bin/python3 scenarios/split_bottom.py --help; fi
done
"$ROOT/scripts/bootstrap.sh"
args=("$@")
has() { local f; for f in "${args[@]}"; do [ "$f" = "$1" ] && return 0; done; return 1; }
has --preset || args+=(--preset quick)
preset=quick; out=""; sweep=0; resume=""
for ((i = 0; i < ${#args[@]}; i++)); do
  case "${args[$i]}" in
    --preset) preset="${args[$((i + 1))]}" ;;
    --out) out="${args[$((i + 1))]}" ;;
    --kc-ratios) sweep=1 ;;
    --resume) resume="${args[$((i + 1))]}" ;;
  esac
done
if [ -z "$out" ] && [ -z "$resume" ]; then
  kc=0
  for ((i = 0; i < ${#args[@]}; i++)); do [ "${args[$i]}" = "--kc-ratio" ] && kc="${args[$((i + 1))]}"; done
  if [ $sweep = 1 ]; then out="results/${preset}_sweep"; else out="results/${preset}_kc${kc}"; fi
  args+=(--out "$out")
fi
if [ -n "$resume" ]; then
  out="$resume"
  [ -f "$out/sweep.json" ] && [ ! -f "$out/config.json" ] && sweep=1  # a whole sweep
fi
/usr/bin/python3 scenarios/split_bottom.py "${args[@]}"
if [ $sweep = 1 ]; then
  runs=("$out"/kc_*)
  /usr/bin/python3 -m analysis "${runs[@]}" --out "$out/comparison"
  echo "reports: $out/kc_*/report.md, comparison in $out/comparison/"
else
  /usr/bin/python3 -m analysis "$out"
  echo "report: $out/report.md"
fi
