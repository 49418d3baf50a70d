#!/usr/bin/env python3
"""The README's thesis-comparison table of the tapping model, from `granular inspect --json` and
`granular fit --from 5 --json` of a run (one run file per disk type).

    python3 scripts/tapping_table.py INSPECT.json FIT.json [PLATEAU_FROM]

Prints one Markdown row per point: the ML fit's rho_inf, tau_r and alpha with their batch
standard errors (the spread of the per-batch fits), the plateau means of the bulk density and
of the global density N*a/(W*h) = 0.25/h over taps >= PLATEAU_FROM (default 100; 0.25 is the
disks' total area, rho_0 * 0.5), and the fraction of disks stopped by the lifting fallback over
the same taps. Standard library only.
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
    series = {(p["point"], p["observable"]): p for p in inspect["points"]}
    disks = inspect["config"]["plan"]["points"][0]["model"]["tapping"]["disks"]["disks"]
    for f in fits:
        if f["observable"] != "density":
            continue
        k = f["point"]
        ml = next(x for x in f["fits"] if x["law"] == "ml")
        par = {p["name"]: p for p in ml["result"]["params"]}
        be = ml.get("batch_stderr") or {}
        runs = series[(k, "density")]["n"][-1]
        taps = int(series[(k, "density")]["axis"][-1])
        bulk = plateau(series[(k, "density")], start)
        h = plateau(series[(k, "height")], start)
        lift = plateau(series[(k, "stopped_by_lift")], start) / disks
        note = "; ".join(ml["result"].get("notes") or [])

        def pm(name, fmt):
            v = par[name]["value"]
            e = be.get(name, float("nan"))
            return f"{v:{fmt}} ± {e:{fmt}}"

        print(
            f"| {f['label']} | {runs} × {taps} | {pm('rho_inf', '.3f')} | {bulk:.3f} | "
            f"{0.25 / h:.3f} | {pm('tau', '.1f')} | {pm('alpha', '.3f')} | {100 * lift:.1f} % | {note} |"
        )


if __name__ == "__main__":
    main()
