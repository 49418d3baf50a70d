#!/usr/bin/env python3
"""Tables of scripts/bench/bench_tapping.sh from its raw lines (bench_runs.txt).

    bench_tapping_table.py bench_runs.txt STEADY [OUTDIR] > bench.md

Program: per settle k the CPU at the appearance of block k; settle 0 is the pouring, settle 1 tap 1
(with the one-off overlap elimination), settles 2..STEADY+1 the steady taps. Engine, for each of
its rule presets (`rules=`; lines without it are the default `engine`): per run the median over
its repeats of (CPU of 1 + STEADY taps - CPU of 1 tap) / STEADY. Ratios are per run (the
program's mean steady tap over the engine's, same seed, measured side by side) and overall
(median over runs). Collisions by kind: the program's counting copy per settle, the engine's
--diagnostics per tap, both over the steady taps. With OUTDIR, also the cost against N from
OUTDIR/scaling_n*.txt (scripts/bench/bench_tapping_scaling.sh) and the coordinator overhead from
OUTDIR/overhead_runs.txt (scripts/bench/bench_coordinator_overhead.sh), when present.
"""
import glob
import os
import statistics as st
import sys
from collections import defaultdict

raw, steady = sys.argv[1], int(sys.argv[2])
outdir = sys.argv[3] if len(sys.argv) > 3 else None


def kv(words):
    d = {}
    for w in words:
        if "=" in w:
            k, v = w.split("=", 1)
            d[k] = v
    return d


header = []
prog = defaultdict(dict)  # (type, seed) -> {block: cpu}
kinds = defaultdict(dict)  # (type, seed) -> {settle: {kind: count}}
eng = defaultdict(list)  # (type, seed, rules) -> [steady cpu]
eng_kinds = defaultdict(dict)  # (type, seed, rules) -> {tap: {kind: count}}
for line in open(raw):
    if line.startswith("#"):
        header.append(line[1:].strip())
        continue
    w = line.split()
    if not w:
        continue
    d = kv(w[1:])
    key = (d.get("type"), int(d.get("seed", 0)))
    if w[0] == "program":
        prog[key][int(d["block"])] = float(d["cpu_s"])
    elif w[0] == "program_kinds":
        kinds[key][int(d["settle"])] = {
            k: float(v) for k, v in d.items() if k not in ("type", "seed", "settle")
        }
    elif w[0] == "engine":
        eng[key + (d.get("rules", "engine"),)].append(float(d["steady_cpu_s"]))
    elif w[0] == "engine_kinds":
        eng_kinds[key + (d["rules"],)][int(d["tap"])] = {
            k: float(v) for k, v in d.items() if k.startswith("collisions")
        }
    elif w[0] == "engine_collisions":  # files written before the kinds were counted
        for x in w:
            if x.startswith("tap="):
                tap, count = x[4:].split(":")
                eng_kinds[key + ("engine",)][int(tap)] = {"collisions": float(count)}

presets = sorted({k[2] for k in eng}, key=lambda r: (r != "engine", r))

steady_taps = range(2, steady + 2)
# (program's counter, engine's diagnostic observable, label)
KINDS = [
    ("collisions", "collisions", "all"),
    ("disk_moving_moving", "collisions_moving", "disk–disk, both moving"),
    ("disk_moving_stopped", "collisions_stopped", "disk–disk, one stopped"),
    ("floor", "collisions_floor", "floor"),
    ("wall", "collisions_wall", "side walls"),
    ("zero_time", "collisions_zero_time", "zero-time (< 1e-12 after the previous)"),
    ("lifted_disk", "collisions_lifted", "of a disk lifted earlier in the tap"),
    ("last_10pct", "collisions_late", "in the last 10 % of the tap's simulated time"),
]


def rng(xs, fmt):
    return f"{fmt % st.median(xs)} ({fmt % min(xs)}–{fmt % max(xs)})" if xs else "—"


print("# Tapping engine vs the thesis's program, per steady tap")
print()
for h in header:
    print(f"- {h}")
print()
print(
    "Command: `scripts/bench/bench_tapping.sh` (RUNS, STEADY, ENGINE_REPEATS in its header). Program: CPU "
    "(user + system) from /proc/<pid>/stat as each tap's block of finals.txt appears. Engine: "
    "`granular run tapping --replicas 1 --workers 1 --rules R`, coordinator and worker CPU, "
    f"(CPU of {steady + 1} taps − CPU of 1 tap) / {steady}. Both at nice 10, side by side "
    "(the engine runs during the program's steady taps)."
)
print()
for t in ("a", "b"):
    keys = sorted(k for k in prog if k[0] == t)
    if not keys:
        continue
    print(f"## Type {t.upper()}")
    print()
    print(
        "| seed | program: pouring CPU s | tap 1 CPU s | steady taps CPU s | program steady mean | "
        + " | ".join(f"engine `--rules {r}` steady CPU s (repeats) | ratio" for r in presets)
        + " |"
    )
    print("|---|---|---|---|---|" + "---|---|" * len(presets))
    all_p = []
    all_e = defaultdict(list)
    ratios = defaultdict(list)
    for k in keys:
        b = prog[k]
        taps = [b[i] - b[i - 1] for i in steady_taps if i in b and i - 1 in b]
        pour = b.get(0)
        tap1 = b[1] - b[0] if 1 in b and 0 in b else None
        pm = st.mean(taps) if taps else None
        all_p += taps
        cells = []
        for r in presets:
            reps = eng[k + (r,)]
            e = st.median(reps) if reps else None
            if e:
                all_e[r].append(e)
            ratio = pm / e if pm and e else None
            if ratio:
                ratios[r].append(ratio)
            cells.append(
                f"{'%.3f' % e if e else '—'} ({', '.join('%.3f' % x for x in reps)}) | "
                f"{'%.0f×' % ratio if ratio else '—'}"
            )
        print(
            f"| {k[1]} | {pour if pour is not None else '—'} | "
            f"{'%.1f' % tap1 if tap1 is not None else '—'} | "
            f"{', '.join('%.1f' % x for x in taps)} | {'%.2f' % pm if pm else '—'} | "
            + " | ".join(cells)
            + " |"
        )
    print()
    print(f"- Program, steady tap: median {rng(all_p, '%.2f')} CPU s over {len(all_p)} taps.")
    for r in presets:
        print(
            f"- Engine `--rules {r}`, steady tap: median {rng(all_e[r], '%.3f')} CPU s over "
            f"{len(all_e[r])} runs."
        )
        if ratios[r]:
            print(
                f"  **Ratio per steady tap: median {st.median(ratios[r]):.0f}× "
                f"(runs: {', '.join('%.0f×' % x for x in ratios[r])})**; "
                f"ratio of the medians {st.median(all_p) / st.median(all_e[r]):.0f}×."
            )
    print()
    # Collisions per steady tap (item 2).
    kinds_rows = [kinds[k][i] for k in keys for i in steady_taps if i in kinds[k]]
    eng_rows = {
        r: [
            eng_kinds[k][i]
            for k in sorted(eng_kinds)
            if k[0] == t and k[2] == r
            for i in steady_taps
            if i in eng_kinds[k]
        ]
        for r in presets
    }
    if kinds_rows or any(eng_rows.values()):
        print("Collisions per steady tap (mean over the steady taps of all runs; min–max):")
        print()
        print("| kind | program | " + " | ".join(f"engine `--rules {r}`" for r in presets) + " |")
        print("|---|---|" + "---|" * len(presets))
        for pkey, ekey, label in KINDS:
            xs = [x[pkey] for x in kinds_rows if pkey in x]
            cells = [f"{st.mean(xs):.0f} ({min(xs):.0f}–{max(xs):.0f})" if xs else "—"]
            for r in presets:
                ys = [x[ekey] for x in eng_rows[r] if ekey in x]
                cells.append(f"{st.mean(ys):.0f} ({min(ys):.0f}–{max(ys):.0f})" if ys else "not counted")
            print(f"| {label} | " + " | ".join(cells) + " |")
        sim = [x["sim_time"] for x in kinds_rows if "sim_time" in x]
        if sim:
            print(f"| simulated time of the tap | {st.mean(sim):.3f} |" + " |" * len(presets))
        print()
        allp = [x["collisions"] for x in kinds_rows]
        for r in presets:
            ys = [x["collisions"] for x in eng_rows[r]]
            if allp and ys:
                print(
                    f"- Engine `--rules {r}`/program collisions per steady tap: "
                    f"{st.mean(ys) / st.mean(allp):.2f}; lifted-disk collisions "
                    + (
                        f"{st.mean(x.get('collisions_lifted', 0) for x in eng_rows[r]) / st.mean(x['lifted_disk'] for x in kinds_rows):.2f}."
                        if all("collisions_lifted" in x for x in eng_rows[r])
                        else "not counted."
                    )
                )
        print()

# Every settle of the program by kind, and the engine's collisions per tap, per seed.
if kinds:
    cols = [
        "collisions",
        "disk_moving_moving",
        "disk_moving_stopped",
        "floor",
        "wall",
        "zero_time",
        "lifted_disk",
        "last_10pct",
    ]
    print("## Every settle (program: pouring = settle 0; engine: tap 0 is its initial packing)")
    print()
    print("| type | seed | settle | program CPU s | " + " | ".join(cols) + " | engine collisions |")
    print("|---|---|---|---|" + "---|" * len(cols) + "---|")
    for k in sorted(kinds):
        b = prog.get(k, {})
        for i in sorted(kinds[k]):
            cpu = b[i] - b[i - 1] if i in b and i - 1 in b else b.get(i) if i == 0 else None
            e = eng_kinds.get(k + ("engine",), {}).get(i, {}).get("collisions")
            print(
                f"| {k[0].upper()} | {k[1]} | {i} | {'%.1f' % cpu if cpu is not None else '—'} | "
                + " | ".join("%.0f" % kinds[k][i].get(c, float("nan")) for c in cols)
                + f" | {'%.0f' % e if e is not None else '—'} |"
            )
    print()

# Cost against N (item 4).
scaling = sorted(glob.glob(os.path.join(outdir, "scaling_n*.txt"))) if outdir else []
if scaling:
    print("## Cost of a tap against N (type A, ξ = 3 %, engine alone)")
    print()
    for path in scaling:
        rows, fits, head, capped = [], [], [], set()
        for line in open(path):
            if line.startswith("summary"):
                rows.append(kv(line.split()[1:]))
            elif line.startswith("capped"):
                capped.add(int(line.split()[1].split("=")[1].rstrip(":")))
                fits.append(line.strip())
            elif line.startswith("fit"):
                fits.append(line.strip())
            elif line.startswith("#"):
                head.append(line[1:].strip())
        if not rows:
            continue
        print(f"`{os.path.basename(path)}` — " + "; ".join(head))
        print()
        print("| N | CPU s per tap | collisions per tap | collisions per disk per tap | taps timed |")
        print("|---|---|---|---|---|")
        for r in rows:
            n, c = int(r["N"]), float(r["collisions_per_tap"])
            cap = " (cap hit)" if n in capped else ""
            print(f"| {n} | {float(r['cpu_seconds_per_tap']):.3f} | {c:.0f}{cap} | {c / n:.0f} | {r['taps']} |")
        print()
        for f in fits:
            print(f"- {f}")
        print()

# Coordinator overhead (item 5).
overhead = os.path.join(outdir, "overhead_runs.txt") if outdir else None
if overhead and os.path.exists(overhead):
    print("## Coordinator overhead (one replica, `scripts/bench/bench_coordinator_overhead.sh`)")
    print()
    for line in open(overhead):
        if line.startswith("median"):
            print(f"- {line.strip()}")
    print()
