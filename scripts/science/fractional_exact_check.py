#!/usr/bin/env python3
"""The ensemble means of a fractional run against the exact law, at every bin.

Usage: scripts/science/fractional_exact_check.py RUN.mcap [GRANULAR]
  (GRANULAR: the binary, default target/release/granular; it reads the run with
  `granular inspect --json` and evaluates E_alpha(-x) with `granular ml --json`).

For each point of the point estimator without a switch: z = (mean - exact)/sem at each of its
bins, and their mean, root mean square and largest |z|, and z at five fixed bins. The bins of a
point share their realizations, so their z move together: a correct run gives a root mean
square near 1 and a mean z that wanders by about one unit from seed to seed; a bias gives a
mean z that grows with the number of realizations.
"""
import json
import math
import subprocess
import sys


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    run_file = sys.argv[1]
    granular = sys.argv[2] if len(sys.argv) == 3 else "target/release/granular"
    run = json.loads(subprocess.check_output([granular, "inspect", "--json", run_file]))
    specs = run["config"]["plan"]["points"]
    for spec, p in zip(specs, run["points"]):
        m = spec["model"].get("fractional")
        if m is None or m["switch"] is not None or m["estimator"] != "point":
            print(f"{p['label']}: not a point-estimator point without a switch, skipped")
            continue
        gamma, omega, ratio = m["gamma"], m["omega"], m["ratio"]
        alpha = gamma / (1 + gamma)
        tau_r = omega ** (-1 / alpha)
        xs = [(t / tau_r) ** alpha for t in p["axis"]]
        out = json.loads(subprocess.check_output(
            [granular, "ml", "--json", "--alpha", repr(alpha), "--x", ",".join(map(repr, xs))]))
        ml = [v["value"] for v in out["values"]]
        rho_inf = (1 + ratio * gamma) / (1 + gamma)
        z = [(mean - (rho_inf - (rho_inf - ratio) * e)) / s
             for mean, s, e in zip(p["mean"], p["sem"], ml) if s > 0]
        n = len(z)
        picks = [z[k * n // 10] for k in (1, 3, 5, 7, 9)]
        print(f"{p['label']} (stream {m.get('stream', 1)}, {p['n'][-1]} realizations): "
              f"{n} bins, mean z {sum(z) / n:+.3f}, rms z {math.sqrt(sum(x * x for x in z) / n):.3f}, "
              f"max |z| {max(map(abs, z)):.2f}; z at bins n/10, 3n/10 … 9n/10: "
              + " ".join(f"{x:+.2f}" for x in picks))


if __name__ == "__main__":
    main()
