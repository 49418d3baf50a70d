#!/usr/bin/env python3
"""Run a small fractional ensemble with the `granular` binary, read it with
`granular.open`, and plot the density's mean ± sem against time on log axes.

    pip install ./python matplotlib
    python examples/python/ensemble_plot.py density.png            # writes density.png
    GRANULAR_BIN=target/release python examples/python/ensemble_plot.py out.png

The binary is `$GRANULAR_BIN/granular` (default: target/release/granular of this checkout).
Headless: matplotlib's Agg backend, no display needed.
"""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)

import granular

ROOT = Path(__file__).resolve().parents[2]


def main():
    if len(sys.argv) != 2:
        sys.exit(f"usage: {sys.argv[0]} OUT.png")
    out_png = sys.argv[1]
    exe = Path(os.environ.get("GRANULAR_BIN") or ROOT / "target" / "release") / "granular"
    with tempfile.TemporaryDirectory() as d:
        run_file = Path(d) / "fractional.mcap"
        subprocess.run([str(exe), "run", "fractional", "--gamma", "2/3,1,3/2",
                        "--realizations", "200", "--bins", "40", "--workers", "1",
                        "--quiet", "--out", str(run_file)],
                       check=True, stdout=subprocess.DEVNULL)
        run = granular.open(run_file)
        df = run.ensemble("density")

    fig, ax = plt.subplots(figsize=(6, 4))
    for (gamma, label), g in df.groupby(["gamma", "label"]):
        ax.errorbar(g["time"], g["mean"], yerr=g["sem"], fmt=".-", ms=3, capsize=2,
                    label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(df.attrs["axis_name"])
    ax.set_ylabel("density  (mean ± sem)")
    ax.set_title(f"fractional model, {run.points['realizations'].iloc[0]} realizations")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    print(f"wrote {out_png}")


if __name__ == "__main__":
    main()
