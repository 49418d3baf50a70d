#!/usr/bin/env python3
"""Speed against accuracy of the RSA algorithms (issue 32, item 4), side by side in one run.

For each P_des of a sweep, `literal` and `fast` (stream versions 1 and 2) run lattices of
L sites from empty to T = max(100, 160/P_des) under const:P_des in the `text` convention, the
one with an exact equilibrium coverage (docs/rsa.md#exact-results): theta_eq = 1 - (1 +
2/P_des)^(-1/2). T is long enough for the late-time window (T/2, T] to be in equilibrium at
every P_des of the sweep (checked at 0.001: T = 4e4 is 18 standard errors short, 1.6e5 is not).
Each lattice's coverage is averaged over 100 samples evenly spaced in that window; the
deviation of the lattices' mean from theta_eq is given in standard errors (z). The cost is the
thread's on-CPU time: ns per attempt (the cost of a unit of the process: an attempt is 1/L of
a time unit) and, for `fast`, ns per event (per candidate step it draws).

The window, the sample count and T were fixed before the sweep's results were seen.

Usage: scripts/bench/rsa_speed_accuracy.py [OUTDIR]     (default figures/rsa)
Environment: L (10000), FAST_LATTICES (16), LITERAL_LATTICES (4), P_LIST (comma-separated;
default 0.5,0.2,0.1,0.05,0.02,0.01,0.005,0.002,0.001), BENCH (a built bench_rsa example;
default: a fresh release build).

Writes OUTDIR/speed_accuracy.csv (one row per algorithm and P_des), OUTDIR/speed_accuracy.md
(the table) and OUTDIR/speed_accuracy.{svg,png} (the chart; needs matplotlib).
"""
import csv
import io
import os
import subprocess
import sys
from pathlib import Path

root = Path(__file__).resolve().parents[2]
out = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "figures" / "rsa"
out.mkdir(parents=True, exist_ok=True)
L = int(os.environ.get("L", "10000"))
fast_n = int(os.environ.get("FAST_LATTICES", "16"))
literal_n = int(os.environ.get("LITERAL_LATTICES", "4"))
ps = [float(p) for p in os.environ.get("P_LIST", "0.5,0.2,0.1,0.05,0.02,0.01,0.005,0.002,0.001").split(",")]
bench = os.environ.get("BENCH")
if not bench:
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "granular-worker", "--example", "bench_rsa"],
                   cwd=root, check=True)
    bench = str(root / "target" / "release" / "examples" / "bench_rsa")

header = subprocess.run([bench, "accuracy-header"], capture_output=True, text=True, check=True).stdout
rows = []
for p in ps:
    t = max(100.0, 160.0 / p)
    for algorithm, n, extra in [("literal", literal_n, []), ("fast", fast_n, ["1"]), ("fast", fast_n, ["2"])]:
        line = subprocess.run([bench, "accuracy", algorithm, "text", repr(p), str(L), repr(t), str(n), *extra],
                              capture_output=True, text=True, check=True).stdout
        row = next(csv.DictReader(io.StringIO(header + line)))
        rows.append(row)
        print(line.strip(), flush=True)

with open(out / "speed_accuracy.csv", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=header.strip().split(","))
    w.writeheader()
    w.writerows(rows)

md = ["# RSA: speed against accuracy (text convention, const:P_des)", "",
      f"`scripts/bench/rsa_speed_accuracy.py`: L = {L}, from empty to T = max(100, 160/P_des); "
      "coverage averaged over (T/2, T] per lattice; z = (mean − θ_eq)/SE; CPU is on-CPU time of the "
      "thread, all rows of one run on this machine.", "",
      "| P_des | algorithm | lattices | T | CPU per lattice (s) | ns per attempt | ns per event | θ (late) | θ_eq | z |",
      "|---|---|---|---|---|---|---|---|---|---|"]
for r in rows:
    n = int(r["lattices"])
    per = float(r["cpu_s"]) / n
    ev = "" if r["algorithm"] == "literal" else r["ns_per_event"]
    md.append(f"| {r['p_des']} | {r['algorithm']} | {n} | {float(r['t']):g} | {per:.3g} | {float(r['ns_per_attempt']):.3g} | "
              f"{ev} | {float(r['theta']):.5f} ± {float(r['theta_se']):.5f} | {r['theta_eq']} | {r['z']} |")
(out / "speed_accuracy.md").write_text("\n".join(md) + "\n")

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib missing: no chart", file=sys.stderr)
    sys.exit(0)
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
styles = {"literal": ("C3", "s"), "fast (stream 1)": ("C0", "o"), "fast (stream 2)": ("C2", "^")}
for name, (color, marker) in styles.items():
    sel = [r for r in rows if r["algorithm"] == name]
    x = [float(r["p_des"]) for r in sel]
    ax1.plot(x, [float(r["ns_per_attempt"]) for r in sel], marker=marker, color=color, label=f"{name}: per attempt")
    if name != "literal":
        ax1.plot(x, [float(r["ns_per_event"]) for r in sel], marker=marker, color=color, ls="--", mfc="none",
                 label=f"{name}: per event")
    ax2.plot(x, [float(r["z"]) for r in sel], marker=marker, color=color, ls="none", label=name)
ax1.set_xscale("log"); ax1.set_yscale("log")
ax1.set_xlabel("P_des"); ax1.set_ylabel("CPU ns (per attempt; dashed: per event)")
ax1.set_title(f"cost, L = {L}, text convention")
ax1.legend(fontsize=7)
ax2.axhspan(-2, 2, color="0.9")
ax2.axhline(0, color="0.5", lw=0.8)
ax2.set_xscale("log")
ax2.set_xlabel("P_des"); ax2.set_ylabel("(θ − θ_eq) / SE")
ax2.set_title("deviation from the exact equilibrium")
ax2.legend(fontsize=7)
fig.tight_layout()
for ext in ("svg", "png"):
    fig.savefig(out / f"speed_accuracy.{ext}", dpi=110)
print(f"wrote {out}/speed_accuracy.{{csv,md,svg,png}}")
