#!/usr/bin/env python3
"""How far the thesis's bin estimator is from the exact law (issue 2, item a).

Runs the fractional model twice with the same seed, once with the point estimator (the density
at each bin's geometric centre, whose ensemble mean is exactly the Mittag-Leffler law) and once
with the thesis estimator (the mean of the densities recorded at the event times inside each
bin, an empty bin repeating the previous value), and prints per γ the deviation of each from
the exact mean: largest |mean − exact| (density units), where it occurs, and the largest and
root-mean-square z = (mean − exact)/sem. All exact values come from `granular ml`.

    python3 scripts/science/thesis_estimator_bias.py [--realizations N] [--seed S] [--granular PATH]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--realizations", default="4000")
    ap.add_argument("--seed", default="3")
    ap.add_argument("--gamma", default="3/7,2/3,1,3/2")
    ap.add_argument("--granular", default=os.path.join(os.path.dirname(__file__), "..", "..", "target", "release", "granular"))
    a = ap.parse_args()
    g = a.granular

    def ml(alpha, xs):
        out = subprocess.check_output([g, "ml", "--alpha", repr(alpha), "--x", ",".join(repr(x) for x in xs), "--json"])
        return [v["value"] for v in json.loads(out)["values"]]

    with tempfile.TemporaryDirectory() as d:
        runs = {}
        for est in ("point", "thesis"):
            f = os.path.join(d, est + ".mcap")
            subprocess.run([g, "run", "fractional", "--gamma", a.gamma, "--realizations", a.realizations,
                            "--seed", a.seed, "--estimator", est, "--out", f, "--quiet"],
                           check=True, stdout=subprocess.DEVNULL)
            runs[est] = json.loads(subprocess.check_output([g, "inspect", f, "--json"]))
    print(f"{a.realizations} realizations per gamma, seed {a.seed}, default bins (500 from t = 1 to each gamma's 99 % time)")
    print(f"{'gamma':>6} {'estimator':>9} {'max |mean-exact|':>17} {'at t':>11} {'max |z|':>8} {'rms z':>7}")
    plan = runs["point"]["config"]["plan"]
    for i, spec in enumerate(plan["points"]):
        p = spec["model"]["fractional"]
        gamma, ratio, omega = p["gamma"], p["ratio"], p["omega"]
        alpha = gamma / (1 + gamma)
        tau_r = omega ** (-1 / alpha)
        rho_inf = (1 + ratio * gamma) / (1 + gamma)
        for est in ("point", "thesis"):
            s = runs[est]["points"][i]
            exact = [rho_inf - (rho_inf - ratio) * e for e in ml(alpha, [(t / tau_r) ** alpha for t in s["axis"]])]
            dev = [m - e for m, e in zip(s["mean"], exact)]
            z = [dv / se for dv, se in zip(dev, s["sem"]) if se and se > 0]
            k = max(range(len(dev)), key=lambda j: abs(dev[j]))
            print(f"{spec['label'][6:]:>6} {est:>9} {abs(dev[k]):>17.3e} {s['axis'][k]:>11.3e} "
                  f"{max(abs(x) for x in z):>8.1f} {math.sqrt(sum(x * x for x in z) / len(z)):>7.2f}")


if __name__ == "__main__":
    sys.exit(main())
