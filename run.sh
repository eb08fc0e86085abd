#!/usr/bin/env bash
# ./run.sh [flags] — install what is missing, build, run the split-bottom scenario (default: the
# quick preset, kc/kp = 0, into results/quick_kc0), then analyse it (report.md, figures).
# All flags go to scenarios/split_bottom.py; ./run.sh --help lists them with units and defaults.
# ./run.sh --resume DIR [--threads N] continues a stopped run or sweep (whatever phase it was in)
# and then analyses it. The exit status is the scenario's, else the analysis's (0 when both worked).
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$ROOT"
for a in "$@"; do
  if [ "$a" = "-h" ] || [ "$a" = "--help" ]; then exec /usr/bin/python3 scenarios/split_bottom.py --help; fi
done
"$ROOT/scripts/bootstrap.sh" || exit $?
args=("$@")
# The value after flag $1 (also --flag=value), or "" when the flag is absent.
value_of() {
  local i
  for ((i = 0; i < ${#args[@]}; i++)); do
    case "${args[$i]}" in
      "$1") echo "${args[$((i + 1))]:-}"; return 0 ;;
      "$1"=*) echo "${args[$i]#*=}"; return 0 ;;
    esac
  done
}
has() { local f; for f in "${args[@]}"; do [ "$f" = "$1" ] || [ "${f%%=*}" = "$1" ] && return 0; done; return 1; }

resume="$(value_of --resume)"
sweep=0
if has --resume; then
  # A resumed run takes its parameters from its own directory: nothing is added here, and
  # split_bottom.py refuses any flag but --threads and --quiet.
  out="$resume"
  [ -f "$out/sweep.json" ] && [ ! -f "$out/config.json" ] && sweep=1  # a whole sweep
else
  has --preset || args+=(--preset quick)
  preset="$(value_of --preset)"
  out="$(value_of --out)"
  has --kc-ratios && sweep=1
  if [ -z "$out" ]; then
    kc="$(value_of --kc-ratio)"
    if [ $sweep = 1 ]; then out="results/${preset}_sweep"; else out="results/${preset}_kc${kc:-0}"; fi
    args+=(--out "$out")
  fi
fi
/usr/bin/python3 scenarios/split_bottom.py "${args[@]}"
status=$?
if [ $status != 0 ]; then
  echo "run.sh: the scenario stopped with status $status; nothing analysed" >&2
  exit $status
fi
runs=("$out"/kc_*)
if [ $sweep = 1 ] && [ ${#runs[@]} -gt 1 ]; then
  /usr/bin/python3 -m analysis "${runs[@]}" --out "$out/comparison"
  status=$?
  [ $status = 0 ] && echo "reports: $out/kc_*/report.md, comparison in $out/comparison/"
else
  [ $sweep = 1 ] && out="${runs[0]}"  # a sweep of one kc/kp value: its run is analysed alone
  /usr/bin/python3 -m analysis "$out"
  status=$?
  [ $status = 0 ] && echo "report: $out/report.md"
fi
[ $status = 0 ] || echo "run.sh: the analysis stopped with status $status" >&2
exit $status
