#!/usr/bin/env python3
"""The README's thesis-comparison table of the tapping model, from `granular inspect --json` and
`granular fit --from 5 --json` of a run (one run file per disk type).

    python3 scripts/science/tapping_table.py INSPECT.json FIT.json [PLATEAU_FROM [OBSERVABLE]]

Prints one Markdown row per point: replicas x taps, the ML fit of OBSERVABLE (default
`global_density`, the thesis's definition: disk area over W*h) -- rho_inf, tau_r and alpha with
their batch standard errors (the spread of the per-batch fits) --, the plateau means of the
global and the bulk density (`density`) over taps >= PLATEAU_FROM (default 100), and the
fraction of disks stopped by the lifting fallback over the same taps. Standard library only.
"""
import json
import sys


def plateau(series, start):
    vals = [m for t, m in zip(series["axis"], series["mean"]) if t >= start and m is not None]
    return sum(vals) / len(vals) if vals else float("nan")


def main():
    inspect = json.load(open(sys.argv[1]))
    fits = json.load(open(sys.argv[2]))
    start = float(sys.argv[3]) if len(sys.argv) > 3 else 100.0
    observable = sys.argv[4] if len(sys.argv) > 4 else "global_density"
    series = {(p["point"], p["observable"]): p for p in inspect["points"]}
    disks = inspect["config"]["plan"]["points"][0]["model"]["tapping"]["disks"]["disks"]
    for f in fits:
        if f["observable"] != observable:
            continue
        k = f["point"]
        ml = next(x for x in f["fits"] if x["law"] == "ml")
        par = {p["name"]: p for p in ml["result"]["params"]}
        be = ml.get("batch_stderr") or {}
        runs = series[(k, observable)]["n"][-1]
        taps = int(series[(k, observable)]["axis"][-1])
        bulk = plateau(series[(k, "density")], start)
        glob = plateau(series[(k, "global_density")], start)
        lift = plateau(series[(k, "stopped_by_lift")], start) / disks
        note = "; ".join(ml["result"].get("notes") or [])

        def pm(name, fmt):
            v = par[name]["value"]
            e = be.get(name, float("nan"))
            return f"{v:{fmt}} ± {e:{fmt}}"

        print(
            f"| {f['label']} | {runs} × {taps} | {pm('rho_inf', '.3f')} | {glob:.3f} | "
            f"{bulk:.3f} | {pm('tau', '.1f')} | {pm('alpha', '.3f')} | {100 * lift:.2f} % | {note} |"
        )


if __name__ == "__main__":
    main()
