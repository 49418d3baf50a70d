#!/usr/bin/env python3
"""The table of scripts/science/tapping_rules.sh, from each case's `granular inspect --json`,
`granular fit --json` and /usr/bin/time output. Standard library only.

    python3 scripts/science/tapping_rules.py DISKS TAPS PLATEAU_FROM TYPE|XI|NAME|PREFIX ...

PREFIX.inspect.json, PREFIX.fit.json and PREFIX.time ("user sys wall" seconds) per case.
Per-tap quantities are averaged over taps >= 1 (fractions of the N disks); plateaus over taps
>= PLATEAU_FROM. The error of a tap average is the mean of the per-tap standard errors over
the taps averaged (the bound for fully correlated taps: an over-estimate). tau_r and alpha
are the ML fit of each density from the fit's first tap, with the batch standard error when
the fit had batches, else the fit's own standard error (marked *).
"""
import json
import math
import sys


def window(series, start):
    rows = [
        (m, s)
        for t, m, s in zip(series["axis"], series["mean"], series["sem"])
        if t >= start and m is not None
    ]
    if not rows:
        return math.nan, math.nan
    mean = sum(m for m, _ in rows) / len(rows)
    err = sum((s if s is not None else math.nan) for _, s in rows) / len(rows)
    return mean, err


def fmt(v, e, digits):
    if math.isnan(v):
        return "—"
    return f"{v:.{digits}f} ± {e:.{digits}f}"


def ml(fits, observable):
    for f in fits:
        if f["observable"] != observable:
            continue
        law = next((x for x in f["fits"] if x["law"] == "ml"), None)
        if law is None or law.get("result") is None:
            return None
        par = {p["name"]: p for p in law["result"]["params"]}
        batch = law.get("batch_stderr") or {}
        out = {}
        for name in ("tau", "alpha"):
            v = par[name]["value"]
            if name in batch and batch[name] is not None:
                out[name] = (v, batch[name], "")
            else:
                out[name] = (v, par[name]["stderr"], "*")
        return out
    return None


def fit_cell(fit, name, digits):
    if fit is None:
        return "—"
    v, e, mark = fit[name]
    if v is None:
        return "—"
    if e is None or not math.isfinite(e):
        return f"{v:.{digits}f} (no error){mark}"
    return f"{v:.{digits}f} ± {e:.{digits}f}{mark}"


def main():
    disks = float(sys.argv[1])
    taps = int(sys.argv[2])
    plateau_from = float(sys.argv[3])
    header = (
        "| type | ξ | case | lift-stopped % | rate-stopped % | stopped moving % | "
        "unsupported % | stops refused/tap | collisions/tap (k) | lifted/tap | CPU s/tap | ρ bulk plateau | "
        "ρ global plateau | ⟨N_c⟩ plateau | τ_r bulk | α bulk | τ_r global | α global |"
    )
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for arg in sys.argv[4:]:
        typ, xi, name, prefix = arg.split("|")
        inspect = json.load(open(prefix + ".inspect.json"))
        fits = json.load(open(prefix + ".fit.json"))
        series = {p["observable"]: p for p in inspect["points"] if p["point"] == 0}
        replicas = series["density"]["n"][-1]
        user, sys_, _wall = (float(x) for x in open(prefix + ".time").read().split()[:3])
        # CPU per tap: all taps of all replicas, the initial packings included
        cpu = (user + sys_) / (replicas * (taps + 1))

        def frac(obs):
            m, e = window(series[obs], 1)
            return fmt(100 * m / disks, 100 * e / disks, 2)

        # files written before the rule existed have no stops_refused: none were refused
        refused = (
            fmt(*window(series["stops_refused"], 1), 0) if "stops_refused" in series else "0"
        )
        coll, coll_e = window(series["collisions"], 1)
        lifted, lifted_e = window(series["lifted"], 1)
        bulk = window(series["density"], plateau_from)
        glob = window(series["global_density"], plateau_from)
        nc = window(series["coordination"], plateau_from)
        fb = ml(fits, "density")
        fg = ml(fits, "global_density")
        print(
            f"| {typ} | {xi} % | {name} | {frac('stopped_by_lift')} | {frac('stopped_by_rate')} | "
            f"{frac('stopped_moving')} | {frac('unsupported')} | {refused} | "
            f"{fmt(coll / 1e3, coll_e / 1e3, 1)} | {fmt(lifted, lifted_e, 0)} | {cpu:.3f} | "
            f"{fmt(*bulk, 4)} | {fmt(*glob, 4)} | {fmt(*nc, 3)} | "
            f"{fit_cell(fb, 'tau', 1)} | {fit_cell(fb, 'alpha', 3)} | "
            f"{fit_cell(fg, 'tau', 1)} | {fit_cell(fg, 'alpha', 3)} |"
        )
    print()
    print(
        "Fractions are of the N disks per tap, averaged over taps ≥ 1; plateaus over taps ≥ "
        f"{plateau_from:g}. Errors of averages over taps are the mean per-tap standard error "
        "(an upper bound, the taps being correlated). CPU s/tap: user + system CPU of the "
        "coordinator and its workers over all taps of all replicas, initial packings included "
        "(on a shared machine). τ_r, α: ML fit (`granular fit --law ml`) of each density "
        "from the fit's first tap; error: batch standard error, or the fit's own (*) where the "
        "replicas were too few for batches."
    )


if __name__ == "__main__":
    main()
