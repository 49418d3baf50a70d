#!/usr/bin/env python3
"""The thesis's own procedure emulated on the table-4.2 rerun: fits of the mean curve of
8 replicas, drawn from each case's 16–64 replicas, and where the thesis's (τ_r, α) falls among
them (issue 29, item 4).

    scripts/science/table_4_2_subsets.py [DIR] [--refit]   # default figures/tapping/table-4.2

The subset fits are stored in DIR/subsets.csv.gz; a later call redraws the table and the figure
from it (the full-ensemble fits, one per case, are redone), `--refit` fits them again (about
40 min on one core).

Writes DIR/subsets.csv.gz (every subset fit), DIR/subsets.md (the table) and DIR/tau_alpha_xi.svg
and .png (τ_r(ξ), α(ξ) for A and B: our 95 % intervals, the spread of 8-replica fits and the
thesis's points). The fits are `worker/examples/replica_subsets.rs` (the project's
Levenberg–Marquardt fit of the Mittag-Leffler law, `worker::numerics::fit`), built by cargo.

Fixed before any subset was fitted:
- 300 subsets of 8 replicas per case, each drawn without replacement (ChaCha8, seed 1), the
  fit window taps 10 to the end, on `global_density`, weighted by the subset's standard
  error per tap (our estimator) — and, as the alternative estimator the thesis may have used
  (its program does not show its fit), the same subsets fitted unweighted.
- Subsets of a finite ensemble of N replicas vary less than independent 8-replica ensembles
  would (for a mean by the factor (N − 8)/(N − 1) in variance), so each fit's deviation from
  the subsets' median is scaled by √((N − 1)/(N − 8)) (1.37 at N = 16, 1.14 at 32, 1.06 at
  64) before the comparison.
- p-values: for τ_r (on ln τ_r) and α separately, two-sided, 2·min(F, 1 − F) of the thesis's
  value in the scaled distribution (F counted with (k + 1)/(n + 1)); jointly, the fraction of
  subset fits whose Mahalanobis distance (in ln τ_r, α, with the subsets' covariance) is at
  least the thesis's pair's. Fits that did not converge are left out and counted.
The thesis's values are read from docs/tapping.md, as in table_4_2_table.py.
"""

import csv
import gzip
import io
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from table_4_2_table import ORDER  # noqa: E402
from tapping_fit_window import thesis_table  # noqa: E402

SIZE, COUNT, SEED, FROM = 8, 300, 1, 10


def example():
    subprocess.run(
        ["cargo", "build", "--quiet", "--release", "-p", "granular-worker", "--example", "replica_subsets"],
        check=True,
        cwd=ROOT,
    )
    return os.path.join(ROOT, "target", "release", "examples", "replica_subsets")


def fits(exe, data, size, weights):
    out = subprocess.run(
        [exe, "--size", str(size), "--count", str(COUNT), "--seed", str(SEED), "--from", str(FROM), "--weights", weights],
        input=data,
        capture_output=True,
        check=True,
    ).stdout.decode()
    return list(csv.DictReader(io.StringIO(out)))


def quantile(xs, q):
    xs = sorted(xs)
    if not xs:
        return math.nan
    k = (len(xs) - 1) * q
    lo, hi = math.floor(k), math.ceil(k)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def p_two_sided(xs, x):
    n = len(xs)
    below = sum(1 for v in xs if v <= x)
    above = sum(1 for v in xs if v >= x)
    return min(1.0, 2 * min(below + 1, above + 1) / (n + 1))


def p_joint(pairs, ref):
    n = len(pairs)
    mx = sum(p[0] for p in pairs) / n
    my = sum(p[1] for p in pairs) / n
    sxx = sum((p[0] - mx) ** 2 for p in pairs) / (n - 1)
    syy = sum((p[1] - my) ** 2 for p in pairs) / (n - 1)
    sxy = sum((p[0] - mx) * (p[1] - my) for p in pairs) / (n - 1)
    det = sxx * syy - sxy * sxy
    if not det > 0:
        return math.nan

    def d2(p):
        dx, dy = p[0] - mx, p[1] - my
        return (syy * dx * dx - 2 * sxy * dx * dy + sxx * dy * dy) / det

    r = d2(ref)
    return (1 + sum(1 for p in pairs if d2(p) >= r)) / (n + 1)


def scaled(rows, n_replicas):
    """(ln τ, α) of the converged fits, deviations from the median scaled for the finite ensemble."""
    ok = [r for r in rows if r["converged"] == "true" and r["tau"] not in ("nan", "inf")]
    lt = [math.log(float(r["tau"])) for r in ok if float(r["tau"]) > 0]
    al = [float(r["alpha"]) for r in ok if float(r["tau"]) > 0]
    c = math.sqrt((n_replicas - 1) / (n_replicas - SIZE)) if n_replicas > SIZE else math.nan
    mt, ma = quantile(lt, 0.5), quantile(al, 0.5)
    # the scaled deviations stay inside α's range (0, 1]: the estimator cannot leave it
    return [mt + c * (x - mt) for x in lt], [min(1.0, ma + c * (a - ma)) for a in al], len(rows) - len(ok)


def replicas_of(data):
    return len({line.split(b",", 2)[1] for line in data.splitlines()[1:]})


def stored(d):
    """{(case, weights): rows} of a previous call's subsets.csv, or None."""
    path = os.path.join(d, "subsets.csv.gz")
    if not os.path.exists(path):
        return None
    out = {}
    for r in csv.DictReader(gzip.open(path, "rt", encoding="utf-8")):
        out.setdefault((r.pop("case"), r.pop("weights")), []).append(r)
    return out


def full_fit(d, case):
    """{name: parameter} of the committed fit of all replicas (`granular fit --json`, the ML
    law on `global_density`), or {} when the case has none."""
    import json

    path = os.path.join(d, f"{case}.fit.json")
    if not os.path.exists(path):
        return {}
    for c in json.load(open(path, encoding="utf-8")):
        if c["observable"] == "global_density":
            return {q["name"]: q for q in c["fits"][0]["intervals"]["params"]}
    return {}


def undetermined_cases(d):
    """Cases whose committed fit of all replicas leaves τ_r undetermined in the window."""
    return {c for c in ORDER if full_fit(d, c).get("tau", {}).get("status") == "undetermined"}


def fisher(ps):
    """Fisher's combination of independent p-values: P(χ²(2k) ≥ −2 Σ ln p)."""
    x = -2 * sum(math.log(p) for p in ps)
    k = len(ps)
    return math.exp(-x / 2) * sum((x / 2) ** i / math.factorial(i) for i in range(k))


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    d = args[0] if args else os.path.join(ROOT, "figures", "tapping", "table-4.2")
    exe = example()
    thesis = thesis_table()
    old = None if "--refit" in sys.argv else stored(d)
    undetermined = undetermined_cases(d)
    rows_out, table = [], []
    for case in ORDER:
        path = os.path.join(d, f"{case}.csv.gz")
        if not os.path.exists(path):
            continue
        data = gzip.open(path, "rb").read()
        n = replicas_of(data)
        t, x = case.split("-")
        ref = thesis.get((t.upper(), float(x)))
        res = {}
        for weights in ("sem", "equal"):
            rows = old[(case, weights)] if old and (case, weights) in old else fits(exe, data, SIZE, weights)
            for r in rows:
                rows_out.append({"case": case, "weights": weights, **r})
            lt, al, failed = scaled(rows, n)
            bound = sum(1 for r in rows if r["alpha_at_bound"] == "true")
            full = fits(exe, data, 0, weights)[0]
            res[weights] = dict(lt=lt, al=al, failed=failed, bound=bound, n=len(rows), full=full)
            res[weights]["undetermined"] = case in undetermined
            if ref and len(lt) > 10 and case not in undetermined:
                res[weights]["p_tau"] = p_two_sided(lt, math.log(ref[0]))
                res[weights]["p_alpha"] = p_two_sided(al, ref[1])
                res[weights]["p_joint"] = p_joint(list(zip(lt, al)), (math.log(ref[0]), ref[1]))
        table.append((case, n, ref, res))
        print(f"{case}: done", file=sys.stderr)
    with gzip.open(os.path.join(d, "subsets.csv.gz"), "wt", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows_out[0].keys()))
        w.writeheader()
        w.writerows(rows_out)
    write_table(d, table)
    write_figure(d, table)


def band(xs, f):
    return f"{f(quantile(xs, 0.5))} [{f(quantile(xs, 0.16))}, {f(quantile(xs, 0.84))}]"


def write_table(d, table):
    out = io.StringIO()
    p = lambda v: "—" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3f}"  # noqa: E731
    out.write("# Table 4.2: fits of 8-replica subsets (the thesis's procedure emulated)\n\n")
    out.write(
        f"`scripts/science/table_4_2_subsets.py`: {COUNT} subsets of {SIZE} replicas per case, drawn "
        f"without replacement (seed {SEED}) from the case's replicas; the Mittag-Leffler law fitted to "
        f"each subset's mean `global_density`, taps {FROM}–end, weighted by the subset's standard error "
        "per tap (\"sem\", our estimator) or unweighted (\"equal\"). Median and 16–84 % range of the "
        "subset fits after scaling their deviations for the finite ensemble (√((N − 1)/(N − 8))); "
        "p: two-sided, of the thesis's τ_r and α separately and of the pair (Mahalanobis in ln τ_r, α). "
        "All choices were fixed in the script before any subset was fitted.\n\n"
    )
    out.write(
        "| case | N | weights | full ensemble τ_r, α | 8-replica τ_r | 8-replica α | α at bound | failed "
        "| thesis τ_r, α | p(τ_r) | p(α) | p(pair) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    for case, n, ref, res in table:
        t, x = case.split("-")
        for weights, r in res.items():
            full = r["full"]
            if r["undetermined"]:
                out.write(
                    f"| {t.upper()} {x} % | {n} | {weights} | undetermined in taps {FROM}–end (fit {float(full['tau']):.2g}, "
                    f"{float(full['alpha']):.3f}) | — | — | {r['bound']} of {r['n']} | {r['failed']} "
                    f"| {ref[0] if ref else '—'}, {ref[1] if ref else '—'} | — | — | — |\n"
                )
                continue
            out.write(
                f"| {t.upper()} {x} % | {n} | {weights} | {float(full['tau']):.1f}, {float(full['alpha']):.3f} "
                f"| {band([math.exp(v) for v in r['lt']], lambda v: f'{v:.1f}')} "
                f"| {band(r['al'], lambda v: f'{v:.3f}')} | {r['bound']} of {r['n']} | {r['failed']} "
                f"| {ref[0] if ref else '—'}, {ref[1] if ref else '—'} "
                f"| {p(r.get('p_tau'))} | {p(r.get('p_alpha'))} | {p(r.get('p_joint'))} |\n"
            )
    pairs = [r["sem"]["p_joint"] for _, _, _, r in table if "p_joint" in r["sem"]]
    low = [p for p in pairs if p < 0.01]
    out.write(
        f"\nFisher's combination of the {len(pairs)} pair p-values (sem): p = {fisher(pairs):.3g}; "
        f"without the {len(low)} below 0.01: p = {fisher([p for p in pairs if p >= 0.01]):.3g}. "
        f"Cases with τ_r undetermined in taps {FROM}–end (the relaxation over before the window) get no test.\n"
    )
    open(os.path.join(d, "subsets.md"), "w", encoding="utf-8").write(out.getvalue())


def ours(d, case, par):
    """(value, 95 % low, high) of our fit of all replicas, if determined."""
    q = full_fit(d, case).get(par)
    if q is None or q["status"] == "undetermined":
        return None
    return (q["value"], *q["interval_95"])


def write_figure(d, table):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for col, kind in enumerate("ab"):
        for row, par in enumerate(("tau", "alpha")):
            ax = axes[row][col]
            xs, med, lo, hi = [], [], [], []
            for case, n, ref, res in table:
                t, x = case.split("-")
                if t != kind:
                    continue
                r = res["sem"]
                vals = [math.exp(v) for v in r["lt"]] if par == "tau" else r["al"]
                if not vals or r["undetermined"]:
                    continue
                xs.append(float(x))
                med.append(quantile(vals, 0.5))
                lo.append(quantile(vals, 0.16))
                hi.append(quantile(vals, 0.84))
            ax.errorbar(
                xs,
                med,
                yerr=[[m - a for m, a in zip(med, lo)], [b - m for m, b in zip(med, hi)]],
                fmt="o",
                capsize=3,
                label="8-replica fits (median, 16–84 %)",
            )
            ox, ov, olo, ohi = [], [], [], []
            for case, n, ref, res in table:
                t, x = case.split("-")
                if t != kind:
                    continue
                q = ours(d, case, par)
                if q:
                    ox.append(float(x) * 1.08)
                    ov.append(q[0])
                    olo.append(q[0] - q[1])
                    ohi.append(q[2] - q[0])
            ax.errorbar(ox, ov, yerr=[olo, ohi], fmt="D", ms=4, capsize=3, color="C2", label="all replicas, 95 % (jackknife)")
            tx = [float(case.split("-")[1]) for case, _, ref, _ in table if case[0] == kind and ref]
            tv = [ref[0] if par == "tau" else ref[1] for case, _, ref, _ in table if case[0] == kind and ref]
            ax.plot(tx, tv, "s", mfc="none", color="C3", label="thesis (table 4.2)")
            ax.set_xscale("log")
            if par == "tau":
                ax.set_yscale("log")
            ax.set_ylabel("τ_r (taps)" if par == "tau" else "α")
            ax.set_title(f"type {kind.upper()}")
            ax.grid(alpha=0.3)
            if row == 1:
                ax.set_xlabel("ξ (%)")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    for ext in ("svg", "png"):
        fig.savefig(os.path.join(d, f"tau_alpha_xi.{ext}"), dpi=110)


if __name__ == "__main__":
    main()
