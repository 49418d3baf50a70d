#!/usr/bin/env python3
"""Why γ of t_θ ∝ P_des^(−γ) depends on the level θ here and not in the thesis (issue 29,
item 6; docs/rsa.md#analyses).

    scripts/science/rsa_gamma_windows.py [WORK] [--reuse]

The chapter-9 report fits γ per level over P_des = 0.001 … half the level's P_min (the
constant sweeps of `coordinator/examples/rsa_figures.rs`, figures/rsa/summary.txt) and finds
it rising from 0.55 at θ = 0.880 to 0.89 at θ = 0.915–0.94. The thesis (§9.2, eq. 9.2.1)
reads γ = 0.892 ± 0.005 "for sufficiently small P_des", the same for every θ. The question is
whether our θ-dependence is the window: P_des ≥ 0.001 may not be "sufficiently small" for the
levels near jamming. This script extends the sweep down to P_des = 10⁻⁴, where the fast
algorithm is cheap, and measures the local exponent.

Fixed before the runs: `thesis` convention, L = 2·10⁴ sites (assumed, to keep the sweep cheap,
to differ little from 10⁵; the check below measures it), 20 lattices per P_des, seed 3; P_des = 1, 1.5, 2, 3, 5, 7 ·10⁻⁴, 1, 1.5, 2, 3, 5, 7 ·10⁻³ to t = 10⁶ and 0.01,
0.015, 0.02 to t = 10⁵; the levels θ = 0.880 … 0.975 of the report. Per level, γ is the
weighted least-squares slope of ln t_θ on ln P_des (the report's `power_law`, weights
σ(ln t) = sem/t) over windows of three consecutive P_des (the local exponent at their middle
one), and over the report's own window (0.001 … half the grid P_min) for comparison. A level
enters a window only if every lattice reached it at every P_des of the window. (Added after
the first look, as a check and not an estimate: the same fit over each level's window of
figures/rsa/summary.txt, beside the value printed there; and P_des = 0.001 … 0.01 rerun at
L = 10⁵, 20 lattices, to separate the lattice size from the grid.)

Writes figures/rsa/gamma_windows.md (the tables) and gamma_windows.svg/.png (local γ against
P_des, a line per level), and the run files to WORK (default target/rsa_gamma). `--reuse`
skips the runs if the files are there.
"""

import math
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "python"))
import granular  # noqa: E402

SMALL = [1e-4, 1.5e-4, 2e-4, 3e-4, 5e-4, 7e-4, 1e-3, 1.5e-3, 2e-3, 3e-3, 5e-3, 7e-3]
LARGE = [0.01, 0.015, 0.02]
LEVELS = [round(0.880 + 0.005 * k, 3) for k in range(20)]
OUT = os.path.join(ROOT, "figures", "rsa")


def fmt_p(p):
    return f"{p:g}"


def run(binary, work, name, ps, t_max, reuse, lattice=20000):
    path = os.path.join(work, name + ".mcap")
    if reuse and os.path.exists(path):
        return path
    args = [binary, "run", "rsa", "--convention", "thesis", "--lattice", str(lattice),
            "--lattices", "20", "--t-min", "0.1", "--t-max", f"{t_max:g}", "--bins", "60",
            "--theta-start", "0.87", "--seed", "3", "--workers", "2", "--quiet", "--force",
            "--out", path]
    for p in ps:
        args += ["--protocol", f"const:{fmt_p(p)}"]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    return path


def t_theta(paths):
    """{P_des: {θ: (mean t_θ, sem, n)}} over the files."""
    out = {}
    for path in paths:
        r = granular.open(path)
        df = r.ensemble("t_theta")
        for (label, theta), g in df.groupby(["label", "time"]):
            p = float(label.split("const:")[1])
            row = g.iloc[0]
            out.setdefault(p, {})[round(float(theta), 3)] = (float(row["mean"]), float(row["sem"]),
                                                             int(row["n"]))
    return out


def power_law(points):
    """The report's weighted least squares of ln t on ln p: (γ, se, χ²/dof)."""
    s = sx = sy = sxx = sxy = 0.0
    for p, t, e in points:
        w = 1.0 / max(e / t, 1e-9) ** 2
        x, y = math.log(p), math.log(t)
        s += w
        sx += w * x
        sy += w * y
        sxx += w * x * x
        sxy += w * x * y
    det = s * sxx - sx * sx
    b = (s * sxy - sx * sy) / det
    a = (sy - b * sx) / s
    chi2 = sum(((math.log(t) - a - b * math.log(p)) / max(e / t, 1e-9)) ** 2 for p, t, e in points)
    dof = len(points) - 2
    return -b, math.sqrt(s / det), (chi2 / dof if dof else float("nan"))


def main():
    work = os.path.join(ROOT, "target", "rsa_gamma")
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if args:
        work = args[0]
    reuse = "--reuse" in sys.argv
    os.makedirs(work, exist_ok=True)
    binary = os.environ.get("GRANULAR", os.path.join(ROOT, "target", "release", "granular"))
    paths = [run(binary, work, "small", SMALL, 1e6, reuse),
             run(binary, work, "large", LARGE, 1e5, reuse)]
    data = t_theta(paths)
    ps = sorted(data)
    lattices = 20
    # added after the first look (the L = 2·10⁴ fits came out above summary.txt's on the same
    # windows): the P_des of 0.001 … 0.01 again at L = 10⁵ (20 lattices, t = 10⁵), to tell
    # the lattice size from the grid
    check_ps = [p for p in SMALL + LARGE if 1e-3 <= p <= 0.01]
    check = t_theta([run(binary, work, "check_l1e5", check_ps, 1e5, reuse, lattice=100000)])

    def reached(p, th):
        v = data[p].get(th)
        return v is not None and v[2] == lattices and v[0] > 0 and math.isfinite(v[1])

    local = {}  # θ → [(P_middle, γ, se)]
    for th in LEVELS:
        for i in range(1, len(ps) - 1):
            win = ps[i - 1:i + 2]
            if all(reached(p, th) for p in win):
                g, se, _ = power_law([(p, data[p][th][0], data[p][th][1]) for p in win])
                local.setdefault(th, []).append((ps[i], g, se))
    # the report's window: 0.001 … half the grid P_min, ≥ 3 points
    report = {}
    for th in LEVELS:
        pts = [p for p in ps if reached(p, th)]
        if not pts:
            continue
        p_min = min(pts, key=lambda p: data[p][th][0])
        win = [p for p in pts if 1e-3 <= p <= p_min / 2]
        if len(win) >= 3:
            report[th] = power_law([(p, data[p][th][0], data[p][th][1]) for p in win]) + (win[-1],)

    # added after the first look, as a consistency check (not an estimate): this sweep's γ
    # over each level's window of figures/rsa/summary.txt (L = 10⁵, 100 lattices, P_des grid
    # 0.001, 0.0015, …, 0.0095, 0.01, 0.015, 0.02), beside the value printed there
    summary = {}
    pat = re.compile(r"γ, θ = ([0-9.]+) \(P_des ([0-9.]+)–([0-9.]+), \d+ values\): ([0-9.]+) ± ([0-9.]+)")
    with open(os.path.join(OUT, "summary.txt")) as f:
        for line in f:
            if line.startswith("## ") and "text convention" in line:
                break  # the thesis convention's sections come first
            m = pat.search(line)
            if m:
                th, lo, hi, g, e = m.groups()
                summary[round(float(th), 3)] = (float(lo), float(hi), float(g), float(e))
    same_window = {}
    for th, (lo, hi, _, _) in summary.items():
        win = [p for p in ps if lo - 1e-12 <= p <= hi + 1e-12 and reached(p, th)]
        if len(win) >= 3:
            same_window[th] = power_law([(p, data[p][th][0], data[p][th][1]) for p in win])

    def fixed_window(d, th):
        pts = [(p, d[p][th][0], d[p][th][1]) for p in check_ps
               if th in d.get(p, {}) and d[p][th][2] == lattices and d[p][th][0] > 0]
        return power_law(pts) if len(pts) == len(check_ps) else None

    lines = [
        "# γ of t_θ ∝ P_des^(−γ) against the window of P_des (issue 29, item 6)",
        "",
        "From `scripts/science/rsa_gamma_windows.py` (its docstring fixes the design): `thesis` "
        "convention, L = 2·10⁴, 20 lattices per P_des (the last two columns were added after the "
        "first look, as checks), P_des = 10⁻⁴ … 0.02. Local γ: the slope "
        "over three consecutive P_des, at the middle one; report window: P_des = 0.001 … half the "
        "level's grid P_min, as in figures/rsa/summary.txt.",
        "",
        "| θ | γ, report window (P_des range, χ²/dof) | local γ at the smallest P_des | local γ at P_des = 0.001 | local γ at 0.003 | γ over summary.txt's window: here / there | γ over P_des = 0.001–0.01: L = 2·10⁴ / 10⁵ |",
        "|---|---|---|---|---|---|---|",
    ]

    def at(th, p):
        for pm, g, se in local.get(th, []):
            if abs(pm - p) < 1e-12:
                return f"{g:.3f} ± {se:.3f}"
        return "—"

    for th in LEVELS:
        rep = report.get(th)
        rep_s = (f"{rep[0]:.3f} ± {rep[1]:.3f} (0.001–{rep[3]:g}, {rep[2]:.1f})" if rep else "—")
        first = local.get(th, [None])[0]
        first_s = f"{first[1]:.3f} ± {first[2]:.3f} (P_des = {first[0]:g})" if first else "—"
        sw, sm = same_window.get(th), summary.get(th)
        sw_s = (f"{sw[0]:.3f} ± {sw[1]:.3f} / {sm[2]:.3f} ± {sm[3]:.3f} ({sm[0]:g}–{sm[1]:g})"
                if sw and sm else "—")
        a2, a5 = fixed_window(data, th), fixed_window(check, th)
        l_s = (f"{a2[0]:.3f} ± {a2[1]:.3f} / {a5[0]:.3f} ± {a5[1]:.3f}" if a2 and a5 else "—")
        lines.append(f"| {th:.3f} | {rep_s} | {first_s} | {at(th, 1e-3)} | {at(th, 3e-3)} | {sw_s} | {l_s} |")
    smallest = [local[th][0] for th in LEVELS if th in local and local[th][0][0] <= 2e-4]
    if smallest:
        gs = [g for _, g, _ in smallest]
        lines += [
            "",
            f"At the smallest P_des (middle point ≤ 2·10⁻⁴), over the {len(gs)} levels reached "
            f"there: local γ from {min(gs):.3f} to {max(gs):.3f}, mean {sum(gs) / len(gs):.3f}.",
        ]
    lines.append("")
    text = "\n".join(lines)
    with open(os.path.join(OUT, "gamma_windows.md"), "w") as f:
        f.write(text)
    print(text)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    cmap = plt.get_cmap("viridis")
    for k, th in enumerate(LEVELS):
        pts = local.get(th)
        if pts:
            ax.errorbar([p for p, _, _ in pts], [g for _, g, _ in pts],
                        yerr=[se for _, _, se in pts], fmt="o-", ms=3, lw=1, capsize=2,
                        color=cmap(k / len(LEVELS)), label=f"θ = {th:.3f}" if k % 3 == 0 else None)
    ax.axvspan(1e-3, 0.02, color="0.9", zorder=0, label="P_des of the chapter-9 sweep")
    ax.set_xscale("log")
    ax.set_xlabel("P_des (middle of three)")
    ax.set_ylabel("local γ = −d ln t_θ / d ln P_des")
    ax.set_title("local exponent of t_θ(P_des), thesis convention, L = 2·10⁴", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "gamma_windows.svg"))
    fig.savefig(os.path.join(OUT, "gamma_windows.png"), dpi=110)


if __name__ == "__main__":
    main()
