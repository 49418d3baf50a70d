#!/usr/bin/env python3
"""How the tapping model's Mittag-Leffler fit depends on its window, and whether the thesis's
(tau_r, alpha) of table 4.2 are consistent with a run, correlations included.

    python3 scripts/science/tapping_fit_window.py RUN.mcap [RUN.mcap ...] [--from 1,5,10] [--to 100,200,500]
        [--obs NAME]

For every run file (one per disk type, as `scripts/science/tapping_science.sh thesis` writes them) and
every fit window FROM <= t <= TO (TO 0: to the last tap), it calls `granular fit RUN --from
FROM --to TO --json` on OBSERVABLE (default `global_density`, the thesis's definition), and once
more with alpha fixed at the thesis's value (`--fix alpha=...`). It prints one Markdown row per
point and window:

- tau_r and alpha of the free fit, each +- its batch standard error (the spread of the
  per-replica fits);
- the thesis's tau_r and alpha, read from table 4.2 in docs/tapping.md (section "Numbers the
  thesis reports"), not typed here;
- Hotelling's T^2 of the thesis's pair against the fit, T^2 = d^T C^-1 d with d = (tau, alpha)
  - thesis and C the 2x2 batch covariance, and its p-value: for n batch fits,
  F = (n - 2) / (2 (n - 1)) T^2 is F(2, n - 2) distributed, whose survival function is
  (1 + 2F/(n - 2))^(-(n - 2)/2). A small p says the thesis's pair is not a draw of this
  ensemble's fit; a large one that the fit cannot tell them apart;
- tau_r with alpha fixed at the thesis's value, +- its batch standard error.

The binary is `target/release/granular` (or GRANULAR_BIN/granular). Standard library only.
"""
import json
import math
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tapping_plateaus import spec_text  # noqa: E402


def thesis_table():
    """{(type, xi_percent): (tau_r, alpha)} from table 4.2 in docs/tapping.md."""
    text = spec_text()
    section = text[text.index("Table 4.2") :]
    table = {}
    for line in section.splitlines()[1:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 5 or not re.fullmatch(r"[0-9.]+", cells[0]):
            if table:
                break
            continue
        xi, tau_a, tau_b, alpha_a, alpha_b = map(float, cells)
        table[("A", xi)] = (tau_a, alpha_a)
        table[("B", xi)] = (tau_b, alpha_b)
    return table


def fit(binary, run, window, observable, fix=None):
    cmd = [binary, "fit", run, "--from", str(window[0]), "--json"]
    if window[1] > 0:
        cmd += ["--to", str(window[1])]
    if fix:
        cmd += ["--fix", fix]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return [c for c in json.loads(out) if c["observable"] == observable]


def quote(f, name, digits):
    """A parameter as the tables print it: value and 68 % interval with its status, from the
    fit's `intervals` (the jackknife over the run's batches); the word where it is not
    determined; never a ± or a NaN."""
    iv = f.get("intervals")
    if not iv:
        return "— (no intervals: the file has no batch means)"
    q = next(x for x in iv["params"] if x["name"] == name)
    lo, hi = q["interval_68"]
    v = q["value"]
    if q["status"] == "determined":
        return f"{v:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"
    if q["status"] == "at_bound":
        if abs(hi - v) <= abs(v - lo):
            return f"≥ {lo:.{digits}f} (at bound {v:.{digits}f})"
        return f"≤ {hi:.{digits}f} (at bound {v:.{digits}f})"
    return f"undetermined ({q.get('reason') or 'not settled'})"


def label_key(label):
    """("A", 3.0) from a point label such as `type=A xi=3%` or `type=A rules=program xi=3%`."""
    m = re.search(r"type=(\w+) (?:\S+ )?xi=([0-9.]+)%", label)
    return (m.group(1), float(m.group(2))) if m else None


def hotelling(f, ref):
    """T^2 and p of the reference (tau, alpha) against the fit f, from its batch covariance."""
    params = {p["name"]: p["value"] for p in f["result"]["params"]}
    cov = f.get("batch_covariance")
    n = f.get("batches_fitted") or 0
    if cov is None or n < 4:
        return float("nan"), float("nan")
    d = (params["tau"] - ref[0], params["alpha"] - ref[1])
    a, b, c = cov[2][2], cov[2][3], cov[3][3]
    det = a * c - b * b
    if not det > 0:
        return float("nan"), float("nan")
    t2 = (c * d[0] * d[0] - 2 * b * d[0] * d[1] + a * d[1] * d[1]) / det
    nu = n - 2
    fstat = nu / (2 * (n - 1)) * t2
    return t2, (1 + 2 * fstat / nu) ** (-nu / 2)


def main():
    args = sys.argv[1:]
    starts, ends, observable, runs = [1, 5, 10], [0], "global_density", []
    while args:
        a = args.pop(0)
        if a == "--from":
            starts = [float(x) for x in args.pop(0).split(",")]
        elif a == "--to":
            ends = [float(x) for x in args.pop(0).split(",")]
        elif a == "--obs":
            observable = args.pop(0)
        else:
            runs.append(a)
    if not runs:
        sys.exit(__doc__)
    binary = os.path.join(os.environ.get("GRANULAR_BIN", os.path.join(ROOT, "target", "release")), "granular")
    table = thesis_table()
    print("# Tapping: the ML fit's window, and the thesis's (τ_r, α) tested jointly\n")
    print(
        f"`scripts/science/tapping_fit_window.py` on {', '.join(os.path.basename(r) for r in runs)}; "
        f"observable `{observable}`; each parameter with its 68 % interval and status (the "
        "jackknife over the run's batches, docs/analyses.md#fit-uncertainties-and-statuses). "
        "T² is Hotelling's statistic of the thesis's pair against the fit "
        "with the batch covariance of (τ_r, α), p its F(2, n − 2) tail for n batch fits; "
        "undetermined fits get no test. The last column refits with α held at the thesis's "
        "value (`granular fit --fix alpha=…`).\n"
    )
    print(
        "| type, ξ | taps fitted | τ_r | α | thesis τ_r, α | T² (p) of the thesis's pair "
        "| τ_r with α fixed at the thesis's |"
    )
    print("|---|---|---|---|---|---|---|")
    windows = [(a, b) for b in ends for a in starts]
    for run in runs:
        for window in windows:
            start = f"{window[0]:g}–{window[1]:g}" if window[1] > 0 else f"{window[0]:g}–end"
            free = fit(binary, run, window, observable)
            for c in free:
                key = label_key(c["label"])
                if key not in table:
                    continue
                ref = table[key]
                f = c["fits"][0]
                t2, p = hotelling(f, ref)
                test = f"{t2:.1f} ({p:.2g})" if f["result"]["determined"] else "—"
                fixed = fit(binary, run, window, observable, f"alpha={ref[1]}")
                g = next(x for x in fixed if x["point"] == c["point"])["fits"][0]
                test = test if not math.isnan(t2) else "—"
                print(
                    f"| {key[0]} {key[1]:g} % | {start} | "
                    f"{quote(f, 'tau', 1)} | {quote(f, 'alpha', 3)} | "
                    f"{ref[0]:g}, {ref[1]:g} | {test} | {quote(g, 'tau', 1)} |"
                )


if __name__ == "__main__":
    main()
