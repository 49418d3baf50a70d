#!/usr/bin/env python3
"""The table 4.2 rerun as a table: per case the fitted τ_r and α with their intervals and
statuses (jackknife over the run's 16 batches, `granular fit --json`), beside the thesis's pair.

    python3 scripts/science/table_4_2_table.py [DIR]   > DIR/README.md

DIR/findings.md (what the cases say, written by hand) is appended when it exists.

DIR (default figures/tapping/table-4.2) holds, per case T-X (written by
scripts/science/table_4_2_rerun.sh): T-X.fit.json (`granular fit RUN --from 10 --json`, the
fit window fixed before the runs), T-X.csv.gz (the per-replica series) and times.txt. The
thesis's (τ_r, α) are read from docs/tapping.md ("Numbers the thesis reports"), not typed
here. A case is "consistent" when the thesis's value lies inside our 95 % interval, for τ_r and
for α separately; the run-length check says whether the run lasted 8 of our own τ_r.
Standard library only.
"""
import gzip
import json
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from tapping_fit_window import thesis_table  # noqa: E402

ORDER = [f"{t}-{x}" for t in "ab" for x in ["0.1", "0.2", "0.3", "0.5", "0.7", "1", "2", "3", "5"]]


def sizes(csv):
    """(replicas, taps) of a per-replica series file."""
    reps, taps = set(), 0
    with gzip.open(csv, "rt") as f:
        next(f)
        for line in f:
            _, r, t, *_ = line.split(",", 3)
            reps.add(r)
            taps = max(taps, int(t))
    return len(reps), taps


def fmt(p):
    if p is None:
        return "—"
    lo, hi = p["interval_95"]
    lo68, hi68 = p["interval_68"]
    v = p["value"]
    digits = 1 if p["name"] == "tau" else 3
    f = lambda x: f"{x:.{digits}f}"  # noqa: E731
    if p["status"] == "determined":
        return f"{f(v)} [{f(lo68)}, {f(hi68)}] [{f(lo)}, {f(hi)}]"
    if p["status"] == "at_bound":
        side = "≥" if abs(hi - v) <= abs(v - lo) else "≤"
        edge = lo if side == "≥" else hi
        return f"{side} {f(edge)} (at bound {f(v)}; 95 %)"
    return f"undetermined ({p.get('reason') or ''}; fit {v:.4g})"


def inside(p, ref):
    if p is None:
        return "—"
    if p["status"] == "undetermined":
        return "— (undetermined)"
    lo, hi = p["interval_95"]
    return "yes" if lo <= ref <= hi else "no"


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "figures", "tapping", "table-4.2")
    thesis = thesis_table()
    times = {}
    tp = os.path.join(d, "times.txt")
    if os.path.exists(tp):
        for line in open(tp, encoding="utf-8"):
            m = re.match(r"(\S+): \d+ x \d+, ([\d.]+) s wall, ([\d.]+) s CPU", line)
            if m:
                times[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    print("# Table 4.2 rerun (issue 29, item 4)\n")
    print(
        "Made by `scripts/science/table_4_2_rerun.sh` (runs) and "
        "`scripts/science/table_4_2_table.py` (this page). Each case is one `granular run "
        "tapping --type T --xi X --disks 1000 --rules program --diagnostics` of the replicas × "
        "taps shown (master seed 1); the fit is the Mittag-Leffler law on `global_density` "
        "(the thesis's definition), taps 10 to the end (the window fixed before the runs). "
        "Intervals: 68 % then 95 %, by the jackknife over the run's 16 batches of replicas "
        "(docs/analyses.md#fit-uncertainties-and-statuses). \"Thesis inside\" asks whether the "
        "thesis's value lies in our 95 % interval.\n"
    )
    print(
        "| case | replicas × taps | τ_r (68 %) (95 %) | α (68 %) (95 %) | thesis τ_r, α "
        "| thesis τ_r inside | thesis α inside | 8 τ_r ≤ taps | wall / CPU (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for case in ORDER:
        fj = os.path.join(d, f"{case}.fit.json")
        csv = os.path.join(d, f"{case}.csv.gz")
        if not (os.path.exists(fj) and os.path.exists(csv)):
            continue
        t, x = case.split("-")
        ref = thesis.get((t.upper(), float(x)))
        doc = json.load(open(fj, encoding="utf-8"))
        c = next(c for c in doc if c["observable"] == "global_density")
        fit = c["fits"][0]
        iv = fit.get("intervals")
        par = {p["name"]: p for p in iv["params"]} if iv else {}
        reps, taps = sizes(csv)
        tau = par.get("tau")
        if tau is None or tau["status"] == "undetermined":
            long_enough = "—"
        else:
            long_enough = "yes" if 8 * tau["value"] <= taps else f"no ({8 * tau['value']:.0f})"
        w = times.get(case)
        print(
            f"| {t.upper()} {x} % | {reps} × {taps} | {fmt(tau)} | {fmt(par.get('alpha'))} | "
            f"{ref[0]:g}, {ref[1]:g} | {inside(tau, ref[0])} | {inside(par.get('alpha'), ref[1])} | "
            f"{long_enough} | {'—' if w is None else f'{w[0]:.0f} / {w[1]:.0f}'} |"
        )
    if not any(os.path.exists(os.path.join(d, f"{c}.fit.json")) for c in ORDER):
        print("\n(no finished case yet)")
    # the thesis's procedure emulated (table_4_2_subsets.py), when it has been run
    subsets = os.path.join(d, "subsets.md")
    if os.path.exists(subsets):
        body = open(subsets, encoding="utf-8").read().split("\n", 1)[1].strip()
        print("\n## Fits of 8-replica subsets (the thesis's procedure)\n")
        print(body)
        if os.path.exists(os.path.join(d, "tau_alpha_xi.svg")):
            print(
                "\n![τ_r(ξ) and α(ξ): 8-replica fits, our 95 % intervals, the thesis's points]"
                "(tau_alpha_xi.svg)"
            )
    # the findings, written by hand as the cases come in
    findings = os.path.join(d, "findings.md")
    if os.path.exists(findings):
        print()
        print(open(findings, encoding="utf-8").read().rstrip())


if __name__ == "__main__":
    main()
