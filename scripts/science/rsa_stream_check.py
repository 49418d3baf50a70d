#!/usr/bin/env python3
"""θ_∞ of a constant-P_des rsa run against figures/rsa/summary.txt (issue 32, item 3).

Reads a run file of `granular run rsa` (constant protocols, the thesis convention, bins with a
centre at t = 8.91e4, as chapter 9's const_small sweep) through `granular inspect --json`,
takes each point's coverage at the last bin centre with its standard error, and compares it
with the θ_∞ line of the same P_des in summary.txt (chapter 9 at the thesis's size, made with
stream version 1 and the loop before c8aee17): the difference in combined standard errors per
P_des, and χ² over all of them with its p-value. The two runs have independent seeds (the
stream version is part of the seed key), so agreement within the errors is what an unchanged
process predicts.

Usage: scripts/science/rsa_stream_check.py RUN.mcap [SUMMARY] > OUT.md
  (SUMMARY default figures/rsa/summary.txt; GRANULAR_BIN the binary, default target/release/granular)
"""
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

root = Path(__file__).resolve().parents[2]
run = sys.argv[1]
summary = Path(sys.argv[2]) if len(sys.argv) > 2 else root / "figures" / "rsa" / "summary.txt"
granular = os.environ.get("GRANULAR_BIN", str(root / "target" / "release" / "granular"))

doc = json.loads(subprocess.run([granular, "inspect", run, "--json"], capture_output=True, text=True,
                                check=True).stdout)
ours = {}
for p in doc["points"]:
    if p["observable"] != "coverage":
        continue
    m = re.search(r"const:([0-9.eE+-]+)", p["label"])
    if not m:
        continue
    ours[float(m.group(1))] = (p["axis"][-1], p["mean"][-1], p["sem"][-1], p["n"][-1])

# the θ_∞ lines of the section "## Coverage θ(t) and θ_∞ …, thesis convention"
theirs = {}
pattern = re.compile(r"^θ_∞, P_des = ([0-9.]+): ([0-9.]+) ± ([0-9.]+) at t = ([0-9.e+]+)")
section = None
for line in summary.read_text().splitlines():
    if line.startswith("## "):
        section = line
        continue
    m = pattern.match(line)
    if m and section and section.startswith("## Coverage") and section.endswith("thesis convention"):
        theirs[float(m.group(1))] = (float(m.group(2)), float(m.group(3)), float(m.group(4)))

rows, chi2 = [], 0.0
for p in sorted(ours):
    if p not in theirs:
        continue
    t, mean, sem, n = ours[p]
    old, old_se, old_t = theirs[p]
    if abs(t - old_t) > 0.01 * old_t:
        continue
    z = (mean - old) / math.hypot(sem, old_se)
    chi2 += z * z
    rows.append((p, n, mean, sem, old, old_se, z))

k = len(rows)


def chi2_sf(x, dof):
    """P(χ²_dof ≥ x) by the regularized upper incomplete gamma function (series / continued fraction)."""
    a, x2 = dof / 2.0, x / 2.0
    if x2 <= 0:
        return 1.0
    if x2 < a + 1:
        term = total = 1.0 / a
        for i in range(1, 500):
            term *= x2 / (a + i)
            total += term
        return 1.0 - total * math.exp(-x2 + a * math.log(x2) - math.lgamma(a))
    b, c, d = x2 + 1.0 - a, 1e300, 1.0 / (x2 + 1.0 - a)
    h = d
    for i in range(1, 500):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = 1.0 / d if d != 0 else 1e300
        c = b + an / c
        h *= d * c
    return math.exp(-x2 + a * math.log(x2) - math.lgamma(a)) * h


print(f"# θ_∞ of `{Path(run).name}` against summary.txt")
print()
print(f"`scripts/science/rsa_stream_check.py {Path(run).name}`: coverage at t = {ours[rows[0][0]][0]:.4g} "
      "(the last bin centre) per P_des, this run against summary.txt's θ_∞ (independent seeds); "
      "z = difference / combined standard error.")
print()
print("| P_des | lattices | θ (this run) | θ (summary.txt) | z |")
print("|---|---|---|---|---|")
for p, n, mean, sem, old, old_se, z in rows:
    print(f"| {p:g} | {n} | {mean:.6f} ± {sem:.6f} | {old:.6f} ± {old_se:.6f} | {z:+.2f} |")
print()
print(f"χ² = {chi2:.2f} over {k} values, p = {chi2_sf(chi2, k):.3f}; largest |z| = {max(abs(r[6]) for r in rows):.2f}")
