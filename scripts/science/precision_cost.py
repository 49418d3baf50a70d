#!/usr/bin/env python3
"""What a precision of the relaxation-law fit costs, for one tapping case (issue 29, item 3).

    scripts/science/precision_cost.py [CASE]   # default a-0.5 (type A disks, ξ = 0.5 %)

Reads the case's committed per-replica series (figures/tapping/table-4.2/CASE.csv.gz, 64
replicas of 500 taps for a-0.5) and fits, for each number K of replicas and run length T, the
first K replicas over taps 10…T — the prefix a `granular run tapping … --target-fit` run
accepts, in realization order — with the intervals that run uses (the jackknife over batches r
mod 16; `worker/examples/replica_subsets.rs --prefixes`). The cost is K·T replica-taps and
the CPU they take at the case's measured CPU per replica-tap (its row of
figures/tapping/table-4.2/README.md: CPU seconds / (replicas × taps), coordinator and workers).

Fixed before looking at the result: K = 4, 6, 8, 12, 16, 24, 32, 48, 64; T = 100, 150, 200,
300, 400, 500; the window starts at tap 10 (the table's); the width quoted is the half-width
of the 68 % interval, relative for τ_r, absolute for α (what `--target-fit tau=…%,alpha=…`
compares).

Writes figures/tapping/precision_cost.csv (every fit), precision_cost.md (the table) and
precision_cost.svg, .png (half-widths against replica-taps, a line per run length).
"""

import csv
import gzip
import io
import math
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TABLE = os.path.join(ROOT, "figures", "tapping", "table-4.2")
OUT = os.path.join(ROOT, "figures", "tapping")
PREFIXES = [4, 6, 8, 12, 16, 24, 32, 48, 64]
TAPS = [100, 150, 200, 300, 400, 500]
FROM = 10


def cpu_per_replica_tap(case):
    """CPU seconds per replica-tap of the case's run, from its row of the table's README."""
    label = case[0].upper() + " " + case[2:] + " %"
    with open(os.path.join(TABLE, "README.md")) as f:
        for line in f:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cells and cells[0] == label:
                size = re.match(r"(\d+) × (\d+)", cells[1])
                cpu = float(cells[-1].split("/")[1])
                return cpu / (int(size.group(1)) * int(size.group(2)))
    sys.exit(f"precision_cost: no row {label!r} in {TABLE}/README.md")


def fits(case):
    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "granular-worker", "--example", "replica_subsets"],
        cwd=ROOT,
        check=True,
    )
    exe = os.path.join(ROOT, "target", "release", "examples", "replica_subsets")
    with gzip.open(os.path.join(TABLE, f"{case}.csv.gz"), "rb") as f:
        data = f.read()
    out = subprocess.run(
        [exe, "--prefixes", ",".join(map(str, PREFIXES)), "--taps", ",".join(map(str, TAPS)),
         "--from", str(FROM)],
        input=data,
        capture_output=True,
        check=True,
    )
    rows = list(csv.DictReader(io.StringIO(out.stdout.decode())))
    return out.stdout.decode(), rows


def widths(rows):
    """(K, T) → {name: (value, half-width or None, status)}: τ relative, α absolute."""
    table = {}
    for r in rows:
        key = (int(r["replicas"]), int(r["taps"]))
        v, lo, hi = float(r["value"]), float(r["lo68"]), float(r["hi68"])
        half = (hi - lo) / 2
        if r["name"] == "tau":
            half = half / v if v > 0 else float("nan")
        # a one-sided interval (at bound) is no two-sided precision: `--target-fit` does
        # not count it as met, and neither does this table
        settled = r["status"] == "determined" and math.isfinite(half)
        table.setdefault(key, {})[r["name"]] = (v, half if settled else None, r["status"])
    return table


def markdown(case, table, cpu):
    lines = [
        f"# What a precision costs: {case} (issue 29, item 3)",
        "",
        "From `scripts/science/precision_cost.py " + case + "`: the first K replicas of the "
        "committed run over taps 10…T, fitted with the intervals `--target-fit` uses (jackknife "
        f"over batches r mod 16). CPU at {cpu:.4f} s per replica-tap (the run's own, "
        "table-4.2/README.md). Half-widths of the 68 % intervals: τ_r relative, α absolute; "
        "“—” where the parameter is not settled (undetermined).",
        "",
        "| replicas K | taps T | replica-taps | CPU (s) | τ_r | ± τ_r (68 %) | α | ± α (68 %) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (k, t), p in sorted(table.items()):
        tau, alpha = p.get("tau"), p.get("alpha")

        def cell(x, fmt):
            return "—" if x is None or x[1] is None else fmt(x[1])

        lines.append(
            f"| {k} | {t} | {k * t} | {k * t * cpu:.0f} | {tau[0]:.1f} ({tau[2]}) | "
            f"{cell(tau, lambda h: f'{100 * h:.1f} %')} | {alpha[0]:.3f} ({alpha[2]}) | "
            f"{cell(alpha, lambda h: f'{h:.3f}')} |"
        )
    def w(k, t, name):
        x = table.get((k, t), {}).get(name)
        return None if x is None else x[1]

    def fmt(x, name):
        if x is None:
            return "—"
        return f"{100 * x:.1f} %" if name == "tau" else f"{x:.3f}"

    t_max, k_max = TAPS[-1], PREFIXES[-1]
    ks = [k for k in (8, 16, 32, k_max) if k in PREFIXES]
    by_k = {name: ", ".join(f"K = {k}: {fmt(w(k, t_max, name), name)}" for k in ks)
            for name in ("tau", "alpha")}
    by_t = {name: ", ".join(f"T = {t}: {fmt(w(k_max, t, name), name)}" for t in TAPS)
            for name in ("tau", "alpha")}
    lines += [
        "",
        f"At T = {t_max} taps, by replicas (1/√K would scale K = 8's value by 1/2 at 32): "
        f"± τ_r {by_k['tau']}; ± α {by_k['alpha']}.",
        "",
        f"At K = {k_max} replicas, by run length: ± τ_r {by_t['tau']}; ± α {by_t['alpha']}.",
        "",
        "A `--target-fit` run of this case stops at the first K whose intervals meet the "
        "target (each parameter determined, no wider than asked), so the table reads as the "
        "cost of a target: pick the row whose widths you need.",
        "",
    ]
    return "\n".join(lines)


def figure(case, table, cpu, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, name, label in (
        (axes[0], "tau", "± τ_r / τ_r (68 %)"),
        (axes[1], "alpha", "± α (68 %)"),
    ):
        for t in TAPS:
            pts = [
                (k * t, table[(k, t)][name][1])
                for k in PREFIXES
                if (k, t) in table and table[(k, t)][name][1] is not None
            ]
            if pts:
                ax.plot(*zip(*pts), "o-", ms=3.5, label=f"T = {t} taps")
        # 1/√cost through the longest run's first point
        ref = [(k * TAPS[-1], table[(k, TAPS[-1])][name][1]) for k in PREFIXES
               if table.get((k, TAPS[-1]), {}).get(name, (0, None))[1] is not None]
        if ref:
            c0, w0 = ref[0]
            xs = [c0, PREFIXES[-1] * TAPS[-1]]
            ax.plot(xs, [w0 * math.sqrt(c0 / x) for x in xs], "k--", lw=0.8,
                    label="∝ 1/√(replica-taps)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("replica-taps K·T")
        ax.set_ylabel(label)
        sec = ax.secondary_xaxis("top", functions=(lambda x: x * cpu / 3600, lambda h: h * 3600 / cpu))
        sec.set_xlabel("CPU hours")
        sec.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"tapping {case}: interval half-width against cost (first K replicas, taps 10…T)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path + ".svg")
    fig.savefig(path + ".png", dpi=110)


def main():
    case = sys.argv[1] if len(sys.argv) > 1 else "a-0.5"
    cpu = cpu_per_replica_tap(case)
    text, rows = fits(case)
    table = widths(rows)
    base = os.path.join(OUT, "precision_cost")
    with open(base + ".csv", "w") as f:
        f.write(text)
    with open(base + ".md", "w") as f:
        f.write(markdown(case, table, cpu))
    figure(case, table, cpu, base)
    print(markdown(case, table, cpu))


if __name__ == "__main__":
    main()
