#!/usr/bin/env python3
"""Rewrites the γ and P_min lines of a chapter-9 summary.txt made before the report gave them
honest intervals (issue 29, items 1 and 6), from what the file itself prints.

    scripts/science/rsa_summary_intervals.py [SUMMARY]   # default figures/rsa/summary.txt

The report now (commit b76f40d on) scales the standard error of γ by √(χ²/dof) where the
points scatter more than their errors (`PowerLaw::exponent_se_scaled`), takes the levels'
weighted mean with those errors and scales its error by the levels' own √(χ²/dof)
(`weighted_mean`), and gives the P_min fit the profile intervals of `p_min_profile`. A
summary written before that still prints the weights' bare errors and the P_min fit's naive
±. Rerunning the chapter-9 sweeps (`scripts/science/rsa_figures.sh`, hours) rewrites the
whole file; until then this script brings those lines to the report's form from the printed
values (γ, its error and χ²/dof per level: the scaling is exact up to the printed digits) and
from `scripts/science/rsa_p_min_profile.sh` (the profile of the printed P_min(θ)). The lines
it rewrites are marked "(rewritten from the printed values, …)".
"""

import math
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MARK = "(rewritten from the printed values, scripts/science/rsa_summary_intervals.py)"
LEVEL = re.compile(r"^γ, θ = ([0-9.]+) \((P_des [0-9.]+–[0-9.]+, \d+ values)\): ([0-9.]+) ± ([0-9.]+) "
                   r"\(χ²/dof ([0-9.]+)\)\s+\[thesis: ([0-9.]+) ± ([0-9.]+) \(z = [-+0-9.]+\)\]$")
MEAN = re.compile(r"^γ, weighted mean over (\d+) levels (.*?): [0-9.]+ ± [0-9.]+ \((levels range .*?), "
                  r"median ([0-9.]+)\)\s+\[thesis: ([0-9.]+) ± ([0-9.]+) \(z = [-+0-9.]+\)\]$")
PMIN = re.compile(r"^(P_1|P_2|λ) of P_min = P_1 \+ P_2·exp\(−λθ\), (.*?): [-0-9.]+ ± [0-9.]+\s+"
                  r"\[thesis: ([-0-9.e]+) \(z = [-+0-9.]+\)\]$")


def profile(path):
    """{name: (value, [lo68, hi68], [lo95, hi95])}, status, thesis Δχ² from the P_min profile."""
    out = subprocess.run([os.path.join(ROOT, "scripts", "science", "rsa_p_min_profile.sh"), path],
                         capture_output=True, text=True, check=True).stdout
    rows = {}
    for line in out.splitlines():
        m = re.match(r"^(P_1|P_2|lambda)\s+([-0-9.]+)\s+naive.*profile 68 % \[([-0-9.]+), ([-0-9.]+)\]"
                     r"\s+95 % \[([-0-9.]+), ([-0-9.]+)\]", line)
        if m:
            name = "λ" if m.group(1) == "lambda" else m.group(1)
            v = [float(x) for x in m.groups()[1:]]
            rows[name] = (v[0], v[1:3], v[3:5])
    status = "undetermined" if "status: undetermined" in out else "determined"
    dchi2 = float(re.search(r"Δχ² = ([0-9.]+)", out).group(1))
    return rows, status, dchi2


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "figures", "rsa", "summary.txt")
    lines = open(path).read().split("\n")
    rows, status, dchi2 = profile(path)
    levels = []  # (γ, scaled se) of the section being read
    out = []
    for line in lines:
        if line.startswith("## "):
            levels = []
        m = LEVEL.match(line)
        if m:
            th, window, g, se, chi2, tg, tge = m.groups()
            g, se, chi2, tg, tge = map(float, (g, se, chi2, tg, tge))
            scaled = se * math.sqrt(max(chi2, 1.0))
            levels.append((g, scaled))
            note = ": ± scaled by √(χ²/dof), the power law does not hold within the errors" if chi2 > 1 else ""
            z = (g - tg) / math.hypot(scaled, tge)
            out.append(f"γ, θ = {th} ({window}): {g} ± {scaled:.2g} (χ²/dof {chi2:.2f}{note})   "
                       f"[thesis: {tg:g} ± {tge:g} (z = {z:+.1f})] {MARK}")
            continue
        m = MEAN.match(line)
        if m and levels:
            n, over, rng, median, tg, tge = m.groups()
            w = sum(s ** -2 for _, s in levels)
            mean = sum(g * s ** -2 for g, s in levels) / w
            chi2 = sum(((g - mean) / s) ** 2 for g, s in levels) / (len(levels) - 1)
            se = w ** -0.5 * math.sqrt(max(chi2, 1.0))
            tg, tge = float(tg), float(tge)
            z = (mean - tg) / math.hypot(se, tge)
            dis = f"; the levels disagree, χ²/dof {chi2:.1f}: no single γ, ± scaled" if chi2 > 1 else ""
            out.append(f"γ, weighted mean over {n} levels {over}: {mean:.4f} ± {se:.2g} ({rng}, median "
                       f"{median}{dis})   [thesis: {tg:g} ± {tge:g} (z = {z:+.1f})] {MARK}")
            continue
        m = PMIN.match(line)
        if m and m.group(1) in rows:
            name, over, thesis = m.groups()
            v, i68, i95 = rows[name]
            word = ("determined" if status == "determined" else
                    "UNDETERMINED: λ's 95 % profile interval reaches the end of the scan 1e-2…1e4")
            out.append(f"{name} of P_min = P_1 + P_2·exp(−λθ), {over}: {v:.4f} [{i68[0]:.4f}, {i68[1]:.4f}] "
                       f"(68 %), [{i95[0]:.4f}, {i95[1]:.4f}] (95 %), profile; {word}   [thesis: {thesis}] {MARK}")
            if name == "λ":
                out.append(f"The thesis's (P_1, P_2, λ) on the same levels: Δχ² = {dchi2:.2f} against the best "
                           f"fit, in units of its residual variance (χ² of 3 degrees of freedom: 3.53 at 68 %, "
                           f"8.02 at 95 %), {'inside the 95 % region: consistent with this run' if dchi2 <= 8.02 else 'outside the 95 % region'}. {MARK}")
            continue
        out.append(line)
    open(path, "w").write("\n".join(out))


if __name__ == "__main__":
    main()
