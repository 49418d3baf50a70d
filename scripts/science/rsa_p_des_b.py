#!/usr/bin/env python3
"""How the thesis's P_des^B ≈ 0.10 can be read (issue 29, item 6).

    scripts/science/rsa_p_des_b.py [figures/rsa/summary.txt] > figures/rsa/p_des_b.txt

P_des^B is the desorption probability whose equilibrium coverage equals the jamming coverage.
Measured beyond P_des = 0.05 (`granular report`, `summary.txt`) it is 0.132; the thesis gives
≈ 0.10 (ch. 10) without saying how it got it, and its table 9.2.1 stops at P_des = 0.05. This
script extrapolates θ_∞(P_des) by a straight line from the upper part of that range — from
this project's coverages and from table 9.2.1's (both as `summary.txt` prints them, the first
section, the `thesis` convention) — to the exact jamming coverage of the same file, and prints
where each line reaches it. θ_∞ is convex in P_des, so a line from P_des ≤ 0.05 reaches θ_jam
early. The windows were chosen before the extrapolation was computed: 0.01–0.05 (the table's
upper nine values), 0.03–0.05 and 0.04–0.05.
"""

import re
import sys

path = sys.argv[1] if len(sys.argv) > 1 else "figures/rsa/summary.txt"
ours, table, jam = {}, {}, None
for line in open(path, encoding="utf-8"):
    m = re.search(r"\[exact ([0-9.]+);", line)
    if jam is None and line.startswith("jamming coverage") and m:
        jam = float(m.group(1))
    m = re.match(r"θ_∞, P_des = ([0-9.]+): ([0-9.]+) ±", line)
    if m:
        p = float(m.group(1))
        if p in ours:  # a later section (the text convention) repeats the P_des values
            continue
        ours[p] = float(m.group(2))
        t = re.search(r"\[table 9\.2\.1: ([0-9.]+)", line)
        if t:
            table[p] = float(t.group(1))
measured = re.search(r"P_des\^B: θ_eq\(P_des\) = θ_jam: ([0-9.]+ ± [0-9.]+)", open(path, encoding="utf-8").read())


def line_fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    return slope, my - slope * mx


print(f"# P_des^B by straight-line extrapolation of θ_∞(P_des) to θ_jam = {jam} ({path})")
print(f"# measured there (interpolated between settled points beyond 0.05): {measured.group(1) if measured else '—'}")
for lo, hi in [(0.01, 0.05), (0.03, 0.05), (0.04, 0.05)]:
    for name, d in [("table 9.2.1", table), ("this project", ours)]:
        ps = sorted(p for p in d if lo <= p <= hi)
        slope, icpt = line_fit(ps, [d[p] for p in ps])
        print(f"line through P_des = {lo}–{hi} ({len(ps)} values) of {name}: P_des^B = {(jam - icpt) / slope:.4f}")
