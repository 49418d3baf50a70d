#!/usr/bin/env python3
"""The steady state of each table-4.2 run beside the thesis's steady densities.

    python3 scripts/science/tapping_plateaus.py RUN.mcap ...

For each run file (one point each, as the `table-4.2` stage of `scripts/science/reproduce-thesis.sh`
writes them) it reads `granular inspect --json` (GRANULAR_BIN: the directory of `granular`,
default target/release) and prints one Markdown row: the plateau over the second half of the
taps of the global density (the thesis's definition, disk area over W·h) and of the bulk
(Voronoi) density, ⟨N_c⟩, the lift-stopped fraction, collisions per tap, and, where
docs/tapping.md#numbers-the-thesis-reports gives the thesis's steady density for
that type and ξ, that value and the difference. Errors: the mean of the per-tap standard errors
over the plateau (an upper bound, the taps being correlated). Standard library only.
"""
import json
import math
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tapping_rules import fmt, window  # noqa: E402


def spec_text():
    """The tapping model's page, docs/tapping.md, whose section "Numbers the thesis reports"
    holds table 4.2, the steady-state densities and the memory runs in fixed forms."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    return open(os.path.join(root, "docs", "tapping.md"), encoding="utf-8").read()


def inspect(path):
    """`granular inspect --json PATH` (GRANULAR_BIN: the directory of `granular`)."""
    bin_dir = os.environ.get("GRANULAR_BIN", "target/release")
    out = subprocess.run(
        [os.path.join(bin_dir, "granular"), "inspect", "--json", path],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out)


def thesis_steady():
    """{(type, xi percent): density} from docs/tapping.md's "Steady-state densities" sentence."""
    text = spec_text()
    m = re.search(
        r"Steady-state densities, type (\w): ξ = ([\d., ]+) % → ([\d., ]+?)\.\s", text
    )
    if not m:
        return {}
    xis = [float(x) for x in m.group(2).split(",")]
    rhos = [float(x) for x in m.group(3).split(",")]
    return {(m.group(1).upper(), x): r for x, r in zip(xis, rhos)}


def main():
    steady = thesis_steady()
    print(
        "| type, ξ | replicas × taps | plateau from tap | ρ global | ρ bulk | ⟨N_c⟩ | "
        "lift-stopped % | collisions/tap (k) | thesis steady ρ | global − thesis |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path in sys.argv[1:]:
        run = inspect(path)
        model = run["config"]["plan"]["points"][0]["model"]["tapping"]
        disks = model["disks"]["disks"]
        series = {p["observable"]: p for p in run["points"] if p["point"] == 0}
        taps = int(series["global_density"]["axis"][-1])
        start = taps // 2
        replicas = series["global_density"]["n"][-1]
        kind = "A" if "type=A" in run["points"][0]["label"] else "B"
        xi = 100 * model["xi"]
        glob = window(series["global_density"], start)
        bulk = window(series["density"], start)
        nc = window(series["coordination"], start)
        lift = window(series["stopped_by_lift"], 1)
        coll = window(series["collisions"], 1)
        ref = steady.get((kind, round(xi, 6)))
        diff = "—" if ref is None else f"{glob[0] - ref:+.4f} ({(glob[0] - ref) / glob[1]:+.1f} σ)"
        print(
            f"| {kind} {xi:g} % | {replicas} × {taps} | {start} | {fmt(*glob, 4)} | "
            f"{fmt(*bulk, 4)} | {fmt(*nc, 3)} | {fmt(100 * lift[0] / disks, 100 * lift[1] / disks, 2)} | "
            f"{fmt(coll[0] / 1e3, coll[1] / 1e3, 1)} | {'—' if ref is None else ref} | {diff} |"
        )
    if not any(math.isfinite(v) for v in steady.values()):
        print("\n(no steady densities found in docs/tapping.md)")


if __name__ == "__main__":
    main()
