#!/usr/bin/env python3
"""Chapter 6 (memory) of a tapping run: the densities of every point at chosen taps, beside the
thesis's "ρ = … at taps … and …" of its memory runs.

    python3 scripts/science/tapping_memory.py RUN.mcap [TAP ...]

RUN.mcap: the `chapter-6` stage of `scripts/science/reproduce-thesis.sh` (type A, ξ 3 % → 0.5 % and
0.5 % → 3 % at one tap, beside both constant intensities). TAPs default to the two taps of the
thesis's sentence in docs/tapping.md#numbers-the-thesis-reports and the
run's last tap. For each point and tap: the global density (the thesis's definition) and the
bulk (Voronoi) density, each ± its standard error over the replicas at that tap, and the
global density's difference from the thesis's value in standard errors. GRANULAR_BIN: the
directory of `granular` (default target/release). Standard library only.
"""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tapping_plateaus import inspect, spec_text  # noqa: E402


def thesis_memory():
    """(ρ, [taps]) from docs/tapping.md's "Memory runs: ρ = R at taps T1 and T2" sentence, or None."""
    m = re.search(r"Memory runs: ρ = ([\d.]+) at taps (\d+) and (\d+)", spec_text())
    if not m:
        return None
    return float(m.group(1)), [int(m.group(2)), int(m.group(3))]


def at(series, tap):
    for t, m, s in zip(series["axis"], series["mean"], series["sem"]):
        if int(round(t)) == tap and m is not None:
            return m, s
    return None


def main():
    run = inspect(sys.argv[1])
    thesis = thesis_memory()
    points = sorted({p["point"] for p in run["points"]})
    series = {(p["point"], p["observable"]): p for p in run["points"]}
    last = int(series[(points[0], "global_density")]["axis"][-1])
    taps = [int(t) for t in sys.argv[2:]] or ((thesis[1] if thesis else []) + [last])
    ref = f"thesis ρ = {thesis[0]} at taps {thesis[1][0]} and {thesis[1][1]}" if thesis else ""
    print(f"| point | tap | ρ global | ρ bulk | global − thesis ({ref}) |")
    print("|---|---|---|---|---|")
    for k in points:
        label = series[(k, "global_density")].get("label", str(k))
        for tap in taps:
            g = at(series[(k, "global_density")], tap)
            b = at(series[(k, "density")], tap)
            if g is None:
                continue
            diff = "—"
            if thesis and tap in thesis[1]:
                diff = f"{g[0] - thesis[0]:+.4f} ({(g[0] - thesis[0]) / g[1]:+.1f} σ)"
            bulk = "—" if b is None else f"{b[0]:.4f} ± {b[1]:.4f}"
            print(f"| {label} | {tap} | {g[0]:.4f} ± {g[1]:.4f} | {bulk} | {diff} |")


if __name__ == "__main__":
    main()
