#!/usr/bin/env python3
"""How far a pure-speed change of the tapping engine can go: its profile, by part, against the
speed-up the speed goals of issue 17 ask for.

    python3 scripts/bench/tapping_speed_bound.py [OUTDIR]        (default: figures/tapping)

A pure-speed change keeps every trajectory bit for bit, so it keeps the number of collisions and
can only make each one cheaper. This script samples the engine with `perf record` while
`bench_tapping` (the engine alone, no runtime) runs each case of CASES, groups the sampled
symbols into the parts of an event (prediction, event queue, collision and stopping rules, the
event loop, the rest), and writes OUTDIR/speed_bound.md:

- each part's share of the CPU time, with the collisions per tap and the CPU per collision;
- the Amdahl bound: the speed-up if prediction and queue took no time at all,
  1 / (1 - p - q), and if prediction alone did, 1 / (1 - p);
- the factor F a goal needs (item 3: GOAL_RATIO_A, default 200, over the measured type-A ratio
  per steady tap read from OUTDIR/bench.md; item 4: the N = 16000 CPU per tap of
  OUTDIR/scaling_n.txt over GOAL_SECONDS_16000, default 3) and how many times cheaper prediction
  and queue must become to give it with the rest unchanged: (p + q) / (1/F - (1 - p - q)),
  "impossible" when 1/F <= 1 - p - q.

The perf figures are shares of one process's samples, so they do not depend on the speed of the
machine; the factors F come from the committed benchmarks of the same files.

Environment:
  CASES      "type:N:taps ..." (default "a:1000:10 b:1000:10 a:16000:1"); seed 4, xi = 3 %
  BENCH_BIN  the bench_tapping example (default: a fresh release build of it)
  GOAL_RATIO_A, GOAL_SECONDS_16000  the goals (defaults 200 and 3, from issue 17)

Needs perf. Standard library only otherwise.
"""
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# Symbol (after the last `::` path of the engine's modules) -> part. Inlined helpers are counted
# in their caller, which is in the same part for every helper of prediction (contact::*, at,
# advance) and of the collision law (the fifth root of the restitution law).
PARTS = [
    ("prediction", re.compile(r"tapping::(contact::|engine::Engine::(earliest|predict|for_neighbours))")),
    ("event queue", re.compile(r"tapping::queue::")),
    (
        "collision and stopping rules",
        re.compile(
            r"tapping::(collision::|rules::|engine::Engine::(collide_pair|collide_fixed|after_collision"
            r"|record|count_collision|set_body|body|stop|may_stop|may_lift_off|same_partner|lift|lift_program"
            r"|lift_horizon|slow_down|clearance|shove|raise|moved))|numerics::elementary|pow"
        ),
    ),
    ("event loop and cells", re.compile(r"tapping::(engine::(Engine::(step|cross|relink|advance|settle)|CollisionTimes)|Replica)")),
]
OTHER = "other (packing, kernel, libc)"


def part_of(symbol):
    for name, pattern in PARTS:
        if pattern.search(symbol):
            return name
    return OTHER


def bench_bin():
    given = os.environ.get("BENCH_BIN")
    if given:
        return given
    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "granular-worker", "--example", "bench_tapping"],
        cwd=ROOT,
        check=True,
    )
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    return os.path.join(target, "release", "examples", "bench_tapping")


def profile(binary, kind, n, taps, work):
    """Runs one case under perf; returns ({part: percent}, {symbol: percent}, summary dict)."""
    data = os.path.join(work, f"perf-{kind}-{n}.data")
    run = subprocess.run(
        ["perf", "record", "-q", "-F", "999", "-o", data, binary, kind, str(n), "3", str(taps), "4"],
        check=True,
        capture_output=True,
        text=True,
    )
    summary = {}
    for line in run.stdout.splitlines():
        if line.startswith("summary "):
            summary = dict(kv.split("=", 1) for kv in line.split()[1:])
    report = subprocess.run(
        ["perf", "report", "-q", "-i", data, "--no-children", "--sort", "symbol", "--stdio"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    parts, symbols = {}, {}
    for line in report.splitlines():
        m = re.match(r"\s*([0-9.]+)%\s+\[[.k]\]\s+(.*\S)", line)
        if not m:
            continue
        pct, sym = float(m.group(1)), re.sub(r"(\s+-)+$", "", m.group(2))
        symbols[sym] = symbols.get(sym, 0.0) + pct
        part = part_of(sym)
        parts[part] = parts.get(part, 0.0) + pct
    return parts, symbols, summary


def measured_ratio_a(out):
    """The type-A engine/program ratio per steady tap of OUTDIR/bench.md (its median)."""
    text = open(os.path.join(out, "bench.md"), encoding="utf-8").read()
    a = text.split("## Type A", 1)[1].split("## Type B", 1)[0]
    m = re.search(r"Engine `--rules engine`.*?Ratio per steady tap: median ([0-9.]+)×", a, re.S)
    return float(m.group(1))


def cpu_16000(out):
    """CPU s per tap at N = 16000, type A, rules engine, of OUTDIR/scaling_n.txt."""
    for line in open(os.path.join(out, "scaling_n.txt"), encoding="utf-8"):
        if line.startswith("summary ") and " N=16000 " in line and "rules=engine" in line:
            f = dict(kv.split("=", 1) for kv in line.split()[1:])
            return float(f["cpu_seconds_per_tap"])
    raise SystemExit("scaling_n.txt has no N=16000 line")


def cheaper(p, q, factor):
    """How many times cheaper prediction + queue must become for `factor`, the rest unchanged."""
    rest = 1.0 - p - q
    room = 1.0 / factor - rest
    return None if room <= 0 else (p + q) / room


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "figures", "tapping")
    cases = os.environ.get("CASES", "a:1000:10 b:1000:10 a:16000:1").split()
    goal_ratio = float(os.environ.get("GOAL_RATIO_A", "200"))
    goal_seconds = float(os.environ.get("GOAL_SECONDS_16000", "3"))
    binary = bench_bin()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for case in cases:
            kind, n, taps = case.split(":")
            parts, symbols, summary = profile(binary, kind, int(n), int(taps), work)
            rows.append((kind, int(n), int(taps), parts, symbols, summary))
            print(f"profiled {case}", file=sys.stderr)
    ratio = measured_ratio_a(out)
    cpu16 = cpu_16000(out)
    goals = {
        ("a", 1000): (goal_ratio / ratio, f"item 3: {goal_ratio:g}× the program, now {ratio:g}× (bench.md)"),
        ("a", 16000): (cpu16 / goal_seconds, f"item 4: < {goal_seconds:g} s per tap, now {cpu16:g} s (scaling_n.txt)"),
    }
    names = [p for p, _ in PARTS] + [OTHER]
    lines = [
        "# How far a pure-speed change can go: the engine's profile against the speed goals",
        "",
        "`scripts/bench/tapping_speed_bound.py`: `perf record -F 999` of `bench_tapping TYPE N 3 TAPS 4`"
        " (the engine alone; the initial packing included), symbols grouped by part of an event."
        " A pure-speed change keeps the trajectories, hence the collisions, so only the cost per"
        " collision can fall. The bound \"p + q free\" is the speed-up if prediction and queue took"
        " no time at all.",
        "",
        "| case | collisions per tap | CPU µs per collision (this run) | "
        + " | ".join(names)
        + " | bound, prediction free | bound, prediction + queue free |",
        "|---|---|---|" + "---|" * len(names) + "---|---|",
    ]
    for kind, n, taps, parts, _, summary in rows:
        p = parts.get("prediction", 0.0) / 100
        q = parts.get("event queue", 0.0) / 100
        rate = float(summary.get("cpu_collisions_per_second", "nan"))
        lines.append(
            f"| {kind.upper()}, N = {n}, {taps} taps | {float(summary.get('collisions_per_tap', 'nan')):.0f} | "
            f"{1e6 / rate:.2f} | "
            + " | ".join(f"{parts.get(name, 0.0):.1f} %" for name in names)
            + f" | {1 / (1 - p):.2f}× | {1 / (1 - p - q):.2f}× |"
        )
    lines += ["", "What the goals need, with everything but prediction and queue unchanged:", ""]
    for kind, n, taps, parts, _, _ in rows:
        if (kind, n) not in goals:
            continue
        factor, what = goals[(kind, n)]
        p = parts.get("prediction", 0.0) / 100
        q = parts.get("event queue", 0.0) / 100
        k = cheaper(p, q, factor)
        need = "impossible: the rest alone is slower than the goal" if k is None else f"{k:.1f}× cheaper"
        lines.append(
            f"- {what}: a speed-up of {factor:.2f}×; prediction + queue ({100 * (p + q):.1f} % of the"
            f" time) would have to become **{need}**."
        )
    lines += ["", "Top symbols per case (percent of samples):", ""]
    for kind, n, taps, _, symbols, _ in rows:
        top = sorted(symbols.items(), key=lambda kv: -kv[1])[:8]
        lines.append(
            f"- {kind.upper()}, N = {n}: "
            + "; ".join(f"`{s.split('::')[-1]}` {v:.1f} %" for s, v in top)
        )
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out, "speed_bound.md"), "w", encoding="utf-8") as f:
        f.write(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
