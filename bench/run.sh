#!/usr/bin/env bash
# bench/run.sh — all benchmarks in one command. Writes bench/results/benchmarks.json and
# bench/results/benchmarks.md (date, machine, commit, the tables). Takes ~15–30 min on 2 cores
# (the first call also settles the packings: add ~10 min). Options: SIZES="2k 10k" SECONDS_PER_POINT=10
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
"$ROOT/scripts/bootstrap.sh"
OUT="$ROOT/bench/results"
mkdir -p "$OUT" "$ROOT/bench/cache"
SIZES="${SIZES:-2k 10k 40k 150k}"
SECS="${SECONDS_PER_POINT:-15}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "[bench] microbenchmarks (Google Benchmark)"
"$ROOT/build/bench/bench_engine" --benchmark_filter='Law|Neighbour' --benchmark_format=json >"$tmp/micro_engine.json" 2>/dev/null || echo '{}' >"$tmp/micro_engine.json"
if [ -x "$ROOT/build/bench/bench_averaging" ]; then
  "$ROOT/build/bench/bench_averaging" --benchmark_format=json >"$tmp/micro_averaging.json" 2>/dev/null || echo '{}' >"$tmp/micro_averaging.json"
else echo '{}' >"$tmp/micro_averaging.json"; fi
: >"$tmp/whole.jsonl"
for size in $SIZES; do
  for threads in 1 2; do
    echo "[bench] whole run: $size particles, $threads thread(s)"
    /usr/bin/python3 bench/whole_run.py --size "$size" --threads "$threads" --seconds "$SECS" | tail -n 1 >>"$tmp/whole.jsonl"
  done
done
/usr/bin/python3 - "$tmp" "$OUT" <<'PY'
import json, os, subprocess, sys, datetime, platform
tmp, out = sys.argv[1], sys.argv[2]
rows = [json.loads(l) for l in open(os.path.join(tmp, "whole.jsonl")) if l.strip()]
micro = {k: json.load(open(os.path.join(tmp, f"micro_{k}.json"))) for k in ("engine", "averaging")}
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
meta = dict(date=datetime.datetime.now().isoformat(timespec="seconds"), nproc=os.cpu_count(), cpu=cpu,
            commit=commit, load_average=os.getloadavg())
json.dump(dict(meta=meta, whole_run=rows, micro=micro), open(os.path.join(out, "benchmarks.json"), "w"), indent=2)
lines = [f"# Benchmarks ({meta['date']}, commit {commit})", "",
         f"Machine: {meta['nproc']} cores, {cpu}; load average at the end {meta['load_average'][0]:.2f}.", "",
         "## Whole run (settled split-bottom packings, shear phase with the averaging engine)", "",
         "| packing | particles | threads | particle-steps/s | per core | ns per particle-step (x threads) | speed-up | contacts/particle | averaging share | bytes/particle |",
         "|---|---|---|---|---|---|---|---|---|---|"]
base = {}
for r in rows:
    if r["threads"] == 1:
        base[r["size"]] = r["particle_steps_per_s"]
for r in rows:
    sp = r["particle_steps_per_s"] / base.get(r["size"], r["particle_steps_per_s"])
    lines.append(f"| {r['size']} | {r['particles']} | {r['threads']} | {r['particle_steps_per_s']:.3g} | "
                 f"{r['particle_steps_per_s_per_core']:.3g} | {r['ns_per_particle_step']:.0f} | {sp:.2f} | "
                 f"{r['contacts_per_particle']:.2f} | {100 * r['averager_share_at_default_interval']:.3f} % | "
                 f"{r['bytes_per_particle']:.0f} |")
lines += ["", "## Time split by engine (1 thread)", "", "| packing | " + " | ".join(sorted(rows[0]["engine_fraction"])) + " |",
          "|---|" + "---|" * len(rows[0]["engine_fraction"])]
for r in rows:
    if r["threads"] == 1:
        lines.append(f"| {r['size']} | " + " | ".join(f"{100 * r['engine_fraction'][k]:.1f} %" for k in sorted(r["engine_fraction"])) + " |")
lines += ["", "## Microbenchmarks (Google Benchmark)", "", "| benchmark | time | unit |", "|---|---|---|"]
for k in ("engine", "averaging"):
    for b in micro[k].get("benchmarks", []):
        lines.append(f"| {b['name']} | {b['real_time']:.4g} | {b['time_unit']} |")
open(os.path.join(out, "benchmarks.md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
