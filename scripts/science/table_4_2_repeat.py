#!/usr/bin/env python3
"""Independent repeats of table-4.2 cases (issue 29, item 4): is a disagreement with the thesis
an ensemble fluctuation or a real difference?

    scripts/science/table_4_2_repeat.py [CASE SEED REPLICAS TAPS]   # e.g. b-0.2 2 64 700

With arguments it runs the case once more as `scripts/science/table_4_2_rerun.sh` does
(`granular run tapping --type T --xi X --disks 1000 --taps TAPS --replicas REPLICAS --rules
program --diagnostics --workers 2`), but with master seed SEED, so the ensemble is independent
of the committed one (seed 1), and stores its per-replica series and fit in
figures/tapping/table-4.2/repeats/CASE-sSEED.{csv.gz,fit.json} (run file in
target/table-4.2-repeats). Then, with or without arguments, it writes
figures/tapping/table-4.2/repeats/README.md: for every stored repeat and the committed run of
the same case, the fit of all replicas (taps 10–end, its 68 % jackknife intervals) and the
thesis's (τ_r, α) against the fits of 300 8-replica subsets, exactly as
`table_4_2_subsets.py` computes them (its functions, `sem` weights).
GRANULAR_BIN: directory of the binaries (default target/release).
"""

import gzip
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import table_4_2_subsets as subsets  # noqa: E402
from tapping_fit_window import thesis_table  # noqa: E402

ROOT = subsets.ROOT
TABLE = os.path.join(ROOT, "figures", "tapping", "table-4.2")
REPEATS = os.path.join(TABLE, "repeats")


def run(case, seed, replicas, taps):
    bin_dir = os.environ.get("GRANULAR_BIN", os.path.join(ROOT, "target", "release"))
    work = os.path.join(ROOT, "target", "table-4.2-repeats")
    os.makedirs(work, exist_ok=True)
    os.makedirs(REPEATS, exist_ok=True)
    t, xi = case.split("-")
    mcap = os.path.join(work, f"{case}-s{seed}.mcap")
    subprocess.run([os.path.join(bin_dir, "granular"), "run", "tapping", "--type", t, "--xi", xi,
                    "--disks", "1000", "--taps", str(taps), "--replicas", str(replicas),
                    "--rules", "program", "--diagnostics", "--workers", "2", "--seed", str(seed),
                    "--quiet", "--force", "--out", mcap], check=True)
    store(case, seed, mcap)


def store(case, seed, mcap):
    bin_dir = os.environ.get("GRANULAR_BIN", os.path.join(ROOT, "target", "release"))
    os.makedirs(REPEATS, exist_ok=True)
    base = os.path.join(REPEATS, f"{case}-s{seed}")
    with open(base + ".fit.json", "w") as f:
        subprocess.run([os.path.join(bin_dir, "granular"), "fit", mcap, "--from", "10", "--json"],
                       stdout=f, check=True)
    py = os.path.join(ROOT, ".venv", "bin", "python3")
    subprocess.run([py, os.path.join(ROOT, "scripts", "science", "steps_csv.py"), mcap,
                    base + ".csv.gz"], check=True, stdout=subprocess.DEVNULL)


def fit_of(path):
    for c in json.load(open(path, encoding="utf-8")):
        if c["observable"] == "global_density":
            return {q["name"]: q for q in c["fits"][0]["intervals"]["params"]}
    return {}


def row(label, csv_path, fit_path, ref, exe):
    data = gzip.open(csv_path, "rb").read()
    n = subsets.replicas_of(data)
    taps = max(int(line.split(b",")[2]) for line in data.splitlines()[1:])
    fit = fit_of(fit_path)
    rows = subsets.fits(exe, data, subsets.SIZE, "sem")
    lt, al, failed = subsets.scaled(rows, n)
    p_tau = subsets.p_two_sided(lt, math.log(ref[0]))
    p_alpha = subsets.p_two_sided(al, ref[1])
    p_joint = subsets.p_joint(list(zip(lt, al)), (math.log(ref[0]), ref[1]))

    def cell(name, fmt):
        q = fit.get(name)
        if not q:
            return "—"
        lo, hi = q["interval_68"]
        return f"{fmt(q['value'])} [{fmt(lo)}, {fmt(hi)}] ({q['status']})"

    return (f"| {label} | {n} × {taps} | {cell('tau', lambda v: f'{v:.1f}')} | "
            f"{cell('alpha', lambda v: f'{v:.3f}')} | {ref[0]:g}, {ref[1]:g} | "
            f"{p_tau:.3f} | {p_alpha:.3f} | {p_joint:.3f} | {failed} |")


def main():
    if len(sys.argv) == 5:
        case, seed, replicas, taps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
        run(case, seed, replicas, taps)
    elif len(sys.argv) == 4 and sys.argv[1] == "--store":
        # store a run made by hand: --store CASE-sSEED RUN.mcap
        case, seed = sys.argv[2].rsplit("-s", 1)
        store(case, int(seed), sys.argv[3])
    exe = subsets.example()
    thesis = thesis_table()
    lines = [
        "# Table 4.2: independent repeats of the disputed cases (issue 29, item 4)",
        "",
        "From `scripts/science/table_4_2_repeat.py` (its docstring: the runs and the method). Each "
        "row is one independent ensemble: `seed 1` is the committed run of the table, the others "
        "new master seeds. Fits of all replicas over taps 10–end with their 68 % jackknife "
        "intervals; p-values: where the thesis's τ_r, α and the pair fall among 300 fits of "
        "8-replica subsets of that ensemble (scaled for the finite ensemble), as in "
        "`subsets.md`.",
        "",
        "| case, ensemble | replicas × taps | τ_r (68 %) | α (68 %) | thesis τ_r, α | p τ_r | p α | p pair | fits failed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    repeats = sorted(f[:-len(".csv.gz")] for f in os.listdir(REPEATS) if f.endswith(".csv.gz")) \
        if os.path.isdir(REPEATS) else []
    for case in sorted({r.rsplit("-s", 1)[0] for r in repeats}):
        t, x = case.split("-")
        ref = thesis.get((t.upper(), float(x)))
        label = f"{t.upper()} {x} %"
        lines.append(row(f"{label}, seed 1", os.path.join(TABLE, f"{case}.csv.gz"),
                         os.path.join(TABLE, f"{case}.fit.json"), ref, exe))
        for r in repeats:
            if r.rsplit("-s", 1)[0] == case:
                seed = r.rsplit("-s", 1)[1]
                lines.append(row(f"{label}, seed {seed}", os.path.join(REPEATS, r + ".csv.gz"),
                                 os.path.join(REPEATS, r + ".fit.json"), ref, exe))
    lines.append("")
    text = "\n".join(lines)
    with open(os.path.join(REPEATS, "README.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
