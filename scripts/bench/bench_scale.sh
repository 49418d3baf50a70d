#!/usr/bin/env bash
# The runtime against the worker count W = 1 … 256 on this machine (oversubscribed beyond its
# cores: what counts there is the coordinator's memory, start-up, shutdown and the cost of the
# extra processes, not speed).
#
# Each W runs issue 7's workload — `granular run fractional --realizations 2000` (4 points ×
# 2000 realizations, 500 bins; units of 1 realization from W = 32 on) — in a private iceoryx2
# directory, and records the run's timing metadata (wall, start-up, shutdown, the coordinator's
# peak RSS) and, from /usr/bin/time, the process tree's CPU time and the wall of the whole
# command. Writes OUT_DIR/scale.csv and the charts OUT_DIR/scale_{memory,time,cost}.{svg,png}
# (coordinator/examples/scale_chart.rs).
#
# Usage: scripts/bench/bench_scale.sh [OUT_DIR [W…]]   (default: figures/scale, 1 2 4 … 256)
# Timings on a shared machine are noisy (other processes compete for the cores); memory is not.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-figures/scale}
shift || true
workers=("$@")
((${#workers[@]})) || workers=(1 2 4 8 16 32 64 128 256)
[ -x /usr/bin/time ] || { echo "error: needs /usr/bin/time (apt-get install time)" >&2; exit 1; }

cargo build --release -p granular -p granular-worker --bins
cargo build --release -p granular --example scale_chart
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export GRANULAR_IPC_ROOT="$tmp/ipc"
cores=$(nproc)
csv="$out/scale.csv"
echo "workers,cores,wall_s,process_wall_s,startup_s,shutdown_s,peak_rss_mb,cpu_s,kernel_s,run_overhead_fraction,latency_p99_ms,units" >"$csv"
for w in "${workers[@]}"; do
  /usr/bin/time -o "$tmp/time" -f "%e %U %S" \
    target/release/granular run fractional --realizations 2000 --workers "$w" \
    --out "$tmp/run.mcap" --force --quiet >/dev/null
  read -r pwall user sys <"$tmp/time"
  target/release/granular inspect "$tmp/run.mcap" --json >"$tmp/inspect.json"
  python3 - "$tmp/inspect.json" "$w" "$cores" "$pwall" "$user" "$sys" >>"$csv" <<'PY'
import json, sys
path, w, cores, pwall, user, sys_s = sys.argv[1:]
t = json.load(open(path))["metadata"]["timing"]
print(",".join(str(x) for x in [
    w, cores, t["wall_s"], pwall, t["startup_s"], t["shutdown_s"],
    f'{int(t["coordinator_peak_rss_kb"]) / 1024:.1f}', f"{float(user) + float(sys_s):.2f}",
    t["kernel_s"], t["overhead_fraction"], f'{int(t["latency_us_p99"]) / 1000:.1f}', t["units"],
]))
PY
  tail -1 "$csv"
done
target/release/examples/scale_chart "$out"
echo "wrote $csv and:"
ls -1 "$out"/scale_*.svg "$out"/scale_*.png
