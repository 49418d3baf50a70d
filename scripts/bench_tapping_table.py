#!/usr/bin/env python3
"""Tables of scripts/bench_tapping.sh from its raw lines (bench_runs.txt).

    bench_tapping_table.py bench_runs.txt STEADY > bench.md

Program: per settle k the CPU at the appearance of block k; settle 0 is the pouring, settle 1 tap 1
(with the one-off overlap elimination), settles 2..STEADY+1 the steady taps. Engine: per run the
median over its repeats of (CPU of 1 + STEADY taps - CPU of 1 tap) / STEADY. Ratios are per run
(the program's mean steady tap over the engine's, same seed, measured side by side) and overall
(median over runs).
"""
import statistics as st
import sys
from collections import defaultdict

raw, steady = sys.argv[1], int(sys.argv[2])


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
eng = defaultdict(list)  # (type, seed) -> [steady cpu]
eng_coll = {}  # (type, seed) -> {tap: collisions}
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
        eng[key].append(float(d["steady_cpu_s"]))
    elif w[0] == "engine_collisions":
        eng_coll[key] = {
            int(x.split("=")[1].split(":")[0]): float(x.split(":")[1]) for x in w if x.startswith("tap=")
        }

steady_taps = range(2, steady + 2)


def rng(xs, fmt):
    return f"{fmt % st.median(xs)} ({fmt % min(xs)}–{fmt % max(xs)})" if xs else "—"


print("# Tapping engine vs the thesis's program, per steady tap")
print()
for h in header:
    print(f"- {h}")
print()
print(
    "Command: `scripts/bench_tapping.sh` (RUNS, STEADY, ENGINE_REPEATS in its header). Program: CPU "
    "(user + system) from /proc/<pid>/stat as each tap's block of finals.txt appears. Engine: "
    "`granular run tapping --replicas 1 --workers 1`, coordinator and worker CPU, "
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
        "| seed | program: pouring CPU s | tap 1 CPU s | steady taps CPU s | program steady mean "
        "| engine steady CPU s (median of repeats) | ratio |"
    )
    print("|---|---|---|---|---|---|---|")
    all_p, all_e, ratios = [], [], []
    for k in keys:
        b = prog[k]
        taps = [b[i] - b[i - 1] for i in steady_taps if i in b and i - 1 in b]
        pour = b.get(0)
        tap1 = b[1] - b[0] if 1 in b and 0 in b else None
        e = st.median(eng[k]) if eng[k] else None
        pm = st.mean(taps) if taps else None
        all_p += taps
        if e:
            all_e.append(e)
        r = pm / e if pm and e else None
        if r:
            ratios.append(r)
        print(
            f"| {k[1]} | {pour if pour is not None else '—'} | "
            f"{'%.1f' % tap1 if tap1 is not None else '—'} | "
            f"{', '.join('%.1f' % x for x in taps)} | {'%.2f' % pm if pm else '—'} | "
            f"{'%.3f' % e if e else '—'} ({', '.join('%.3f' % x for x in eng[k])}) | "
            f"{'%.0f×' % r if r else '—'} |"
        )
    print()
    print(f"- Program, steady tap: median {rng(all_p, '%.2f')} CPU s over {len(all_p)} taps.")
    print(f"- Engine, steady tap: median {rng(all_e, '%.3f')} CPU s over {len(all_e)} runs.")
    if ratios:
        print(
            f"- **Ratio per steady tap: median {st.median(ratios):.0f}× "
            f"(runs: {', '.join('%.0f×' % r for r in ratios)})**; "
            f"ratio of the medians {st.median(all_p) / st.median(all_e):.0f}×."
        )
    print()
    # Collisions per steady tap (item 2).
    kinds_rows = [kinds[k][i] for k in keys for i in steady_taps if i in kinds[k]]
    eng_rows = [eng_coll[k][i] for k in keys if k in eng_coll for i in steady_taps if i in eng_coll[k]]
    if kinds_rows or eng_rows:
        print("Collisions per steady tap (mean over the steady taps of all runs; min–max):")
        print()
        print("| kind | program | engine |")
        print("|---|---|---|")
        names = [
            ("collisions", "all"),
            ("disk_moving_moving", "disk–disk, both moving"),
            ("disk_moving_stopped", "disk–disk, one stopped"),
            ("floor", "floor"),
            ("wall", "side walls"),
            ("zero_time", "zero-time (< 1e-12 after the previous)"),
            ("lifted_disk", "of a disk lifted earlier in the tap"),
            ("last_10pct", "in the last 10 % of the tap's simulated time"),
        ]
        for key, label in names:
            xs = [r[key] for r in kinds_rows if key in r]
            p = f"{st.mean(xs):.0f} ({min(xs):.0f}–{max(xs):.0f})" if xs else "—"
            e = (
                f"{st.mean(eng_rows):.0f} ({min(eng_rows):.0f}–{max(eng_rows):.0f})"
                if key == "collisions" and eng_rows
                else "not counted"
            )
            print(f"| {label} | {p} | {e} |")
        sim = [r["sim_time"] for r in kinds_rows if "sim_time" in r]
        if sim:
            print(f"| simulated time of the tap | {st.mean(sim):.3f} | |")
        print()
        if kinds_rows and eng_rows:
            print(
                f"Engine/program collisions per steady tap: "
                f"{st.mean(eng_rows) / st.mean([r['collisions'] for r in kinds_rows]):.2f}."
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
            e = eng_coll.get(k, {}).get(i)
            print(
                f"| {k[0].upper()} | {k[1]} | {i} | {'%.1f' % cpu if cpu is not None else '—'} | "
                + " | ".join("%.0f" % kinds[k][i].get(c, float("nan")) for c in cols)
                + f" | {'%.0f' % e if e is not None else '—'} |"
            )
    print()
