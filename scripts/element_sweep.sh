#!/usr/bin/env bash
# The element-test runs behind docs/RESULTS.md "The element test": periodic simple shear of the
# split-bottom material (scenarios/simple_shear.py, docs/PHYSICS.md §11), N = 1000 unless named,
# strain 1.5 with the steady window from 0.5 on. Each run is skipped when its summary.json exists,
# so a stopped sweep continues where it stopped. Then the report (python3 -m analysis.element).
#   scripts/element_sweep.sh [OUT [PUBLISH]]   (default OUT = results/et; with PUBLISH, e.g.
#   docs/results/element_test, the finished runs are copied there without packing.npz and
#   checkpoint/, and the report is written to PUBLISH/report)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
OUT="${1:-results/et}"
PUBLISH="${2:-}"
SS=(/usr/bin/python3 scenarios/simple_shear.py --preset standard --strain 1.5 --quiet)
N1=(--n-particles 1000)
run() {  # run NAME FLAGS...
  local name=$1; shift
  [ -f "$OUT/$name/summary.json" ] && return 0
  echo "[element_sweep] $name"
  "${SS[@]}" "$@" --out "$OUT/$name"
}
# Preparations (frictionless, kc = 0) at p0 = 100, 300, 400 Pa; each is also the mu_p = 0, I = 0.01 run.
run mu0_I1e-2 "${N1[@]}" --friction 0 --inertial-number 0.01
run mu0_p300_I1e-2 "${N1[@]}" --pressure 300 --friction 0 --inertial-number 0.01
run mu0_p400_I1e-2 "${N1[@]}" --pressure 400 --friction 0 --inertial-number 0.01
P1="$OUT/mu0_I1e-2/packing.npz" P3="$OUT/mu0_p300_I1e-2/packing.npz" P4="$OUT/mu0_p400_I1e-2/packing.npz"
# mu(I) at p0 = 100 Pa: mu_p = 0 and the paper's 0.01
for I in 1e-3 3e-3 1e-2 3e-2; do
  [ "$I" = 1e-2 ] || run "mu0_I$I" "${N1[@]}" --packing "$P1" --friction 0 --inertial-number "$I"
  run "mu001_I$I" "${N1[@]}" --packing "$P1" --friction 0.01 --inertial-number "$I"
done
# mu(I) at p0 = 300 Pa, mu_p = 0.01; the adhesive materials at p0 = 400 Pa, I = 3e-3
for I in 1e-3 3e-3 1e-2 3e-2; do
  run "mu001_p300_I$I" "${N1[@]}" --pressure 300 --packing "$P3" --friction 0.01 --inertial-number "$I"
done
run mu001_p400_I3e-3 "${N1[@]}" --pressure 400 --packing "$P4" --friction 0.01 --inertial-number 3e-3
for kc in 0.1 0.2 0.4; do
  run "kc${kc/./}_p400_I3e-3" "${N1[@]}" --pressure 400 --packing "$P4" --friction 0.01 --inertial-number 3e-3 --kc-ratio "$kc"
done
# The split-bottom condition checked: half the time step; four times the strain
run dt2_mu001_p400_I3e-3 "${N1[@]}" --pressure 400 --packing "$P4" --friction 0.01 --inertial-number 3e-3 --dt 2e-6
run long_mu001_p400_I3e-3 "${N1[@]}" --pressure 400 --packing "$P4" --friction 0.01 --inertial-number 3e-3 --strain 4
# From the paper's material towards the literature's (mu_p = 0, I = 0.01): plasticity off, stiffer, damped
W=("${N1[@]}" --packing "$P1" --friction 0)
run walk_elastic_I1e-2 "${W[@]}" --inertial-number 1e-2 --k1 100 --kp 100
run walk_stiff10_I1e-2 "${W[@]}" --inertial-number 1e-2 --k1 1000 --kp 5000 --kt 200 --dt 1.25e-6
run walk_damped_I1e-2 "${W[@]}" --inertial-number 1e-2 --gamma-n 0.02 --gamma-t 0.005
run walk_damped6_I1e-2 "${W[@]}" --inertial-number 1e-2 --gamma-n 0.06 --gamma-t 0.015
for I in 1e-2 3e-3; do
  run "walk_all_I$I" "${W[@]}" --inertial-number "$I" --k1 5000 --kp 5000 --kt 200 --dt 1.25e-6 --gamma-n 0.2 --gamma-t 0.05
done
# With sigma_yy held at every stiffness (the servo's gain r_s/p0; the walk_all runs above were
# published with the earlier gain 1/(K tau), see docs/results/servo/): stiffness x 100, a narrow
# radius distribution, and the frictionless rate series towards I -> 0
run walk_stiff100_I3e-3 "${W[@]}" --inertial-number 3e-3 --k1 10000 --kp 10000 --kt 400 --dt 9e-7 --gamma-n 0.02 --gamma-t 0.005
run poly02_mu0_I3e-3 "${N1[@]}" --polydispersity 0.2 --friction 0 --inertial-number 3e-3
run mu0_I3e-4 "${N1[@]}" --packing "$P1" --friction 0 --inertial-number 3e-4
# mu_p = 0.5, the literature's frictional reference
for I in 1e-3 3e-3 1e-2 3e-2; do
  run "mu05_I$I" "${N1[@]}" --packing "$P1" --friction 0.5 --inertial-number "$I"
done
REPORT="$OUT/../$(basename "$OUT")_report"
if [ -n "$PUBLISH" ]; then
  for d in "$OUT"/*/; do
    [ -f "$d/summary.json" ] || continue
    mkdir -p "$PUBLISH/$(basename "$d")"
    cp "$d"/{config.json,preparation.json,summary.json,timeseries.csv,log.txt} "$PUBLISH/$(basename "$d")/"
  done
  OUT="$PUBLISH" REPORT="$PUBLISH/report"
fi
runs=()
for d in "$OUT"/*_I*/; do [ -f "$d/summary.json" ] && [ -f "$d/config.json" ] && runs+=("$d"); done
/usr/bin/python3 -m analysis.element "${runs[@]}" --out "$REPORT" --split-bottom docs/results/reduced/kc_0 \
  docs/results/reduced/kc_0.1 docs/results/reduced/kc_0.2 docs/results/reduced/kc_0.4
