#!/usr/bin/env bash
# Runtime benchmark of issue 2, measured side by side in one run:
#  - the fractional kernel alone (MC steps per second per core);
#  - the default run (10^4 realizations x 4 gamma) with --workers 1 and --workers 2:
#    wall times, parallel efficiency T1 / (2 T2);
#  - runtime overhead (fraction of worker time not in the kernel) and the coordinator's ingest
#    rate (bin values per second), from the timing the run stores in its MCAP file.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --workspace --bins --examples -q
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "== kernel alone"
target/release/examples/fractional_kernel 2000 1e6
wall() { # prints wall seconds of a command
  local s e; s=$(date +%s.%N); "$@" >/dev/null; e=$(date +%s.%N); echo "$e - $s" | bc -l; }
echo "== default run (granular run fractional), workers 1 and 2"
w1=$(wall target/release/granular run fractional --workers 1 --out "$out/w1.mcap" --quiet)
w2=$(wall target/release/granular run fractional --workers 2 --out "$out/w2.mcap" --quiet)
python3 - "$w1" "$w2" "$out" <<'PY'
import json, subprocess, sys
w1, w2, out = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
print(f"wall time  workers 1: {w1:.2f} s   workers 2: {w2:.2f} s   speed-up {w1 / w2:.2f}   parallel efficiency {w1 / (2 * w2) * 100:.1f} %")
for w in ("w1", "w2"):
    v = json.loads(subprocess.check_output(["target/release/granular", "inspect", f"{out}/{w}.mcap", "--json"]))
    t = v["metadata"]["timing"]
    print(f"{w}: loop wall {float(t['wall_s']):.2f} s, kernel {float(t['kernel_s']):.2f} s, overhead {float(t['overhead_fraction']) * 100:.2f} %, "
          f"ingest {float(t['ingest_values_per_s']):.3e} values/s ({t['values_ingested']} values), "
          f"latency p50 {t['latency_us_p50']} us p99 {t['latency_us_p99']} us, unit p50 {t['unit_us_p50']} us")
same = subprocess.check_output(["target/release/granular", "inspect", f"{out}/w1.mcap", "--json"])
other = subprocess.check_output(["target/release/granular", "inspect", f"{out}/w2.mcap", "--json"])
print("ensembles bit-identical across worker counts:", json.loads(same)["points"] == json.loads(other)["points"])
PY
