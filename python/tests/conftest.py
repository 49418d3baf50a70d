"""Fixtures: small run files written by the real `granular` binary, and what
`granular inspect --json` makes of them.

The binary's directory is `GRANULAR_BIN` (default: `<repo>/target/release`); build it first
with `cargo build --release`.
"""

import json
import os
import struct
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# Each run as the command line's model and flags (small: the whole suite runs in seconds).
RUNS = {
    # two points of their own t_max: a parameter that varies, bins that differ
    "fractional": ["fractional", "--gamma", "1,3/2", "--realizations", "40", "--bins", "20"],
    # two axes (coverage vs t, t_theta vs theta), NaN means and sems (n < 2)
    "rsa": ["rsa", "--lattice", "200", "--lattices", "4", "--bins", "10", "--t-max", "100",
            "--protocol", "const:0.01", "--protocol", "density"],
    "tapping": ["tapping", "--disks", "60", "--taps", "4", "--replicas", "2",
                "--snapshot-every", "2"],
    # checkpoints kept in the file, no snapshots
    "tapping_checkpoints": ["tapping", "--disks", "60", "--taps", "6", "--replicas", "2",
                            "--checkpoint-every", "2", "--xi", "2,3"],
    # a `/target` record per point
    "target": ["fractional", "--gamma", "1,3/2", "--realizations", "400", "--bins", "10",
               "--target-sem", "0.01"],
}


def bin_dir():
    """Where the `granular` and `granular-worker` binaries are."""
    return Path(os.environ.get("GRANULAR_BIN") or ROOT / "target" / "release")


def granular(*args, check=True, **kw):
    """Runs the `granular` binary; returns the CompletedProcess."""
    exe = bin_dir() / "granular"
    if not exe.exists():
        pytest.fail(f"no granular binary at {exe}: build it (cargo build --release) or set "
                    "GRANULAR_BIN to its directory")
    return subprocess.run([str(exe), *map(str, args)], check=check, capture_output=True,
                          text=True, timeout=120, **kw)


def run_model(out, args, seed=1):
    """Writes one run file with the binary."""
    granular("run", *args, "--workers", "1", "--quiet", "--seed", seed, "--out", out)
    return out


def inspect_json(path):
    """`granular inspect --json PATH` as a dict, or None if it refuses the file."""
    p = granular("inspect", "--json", path, check=False)
    return json.loads(p.stdout) if p.returncode == 0 else None


def same(a, b, where="$"):
    """Deep equality; floats must have identical bits (so -0.0 != 0.0)."""
    if isinstance(a, float) or isinstance(b, float):
        assert isinstance(a, float) and isinstance(b, float), f"{where}: {a!r} vs {b!r}"
        assert struct.pack("<d", a) == struct.pack("<d", b), f"{where}: {a!r} vs {b!r}"
    elif isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), \
            f"{where}: keys differ: {sorted(a)} vs {sorted(b)}"
        for k in a:
            same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    else:
        assert type(a) is type(b) and a == b, f"{where}: {a!r} vs {b!r}"


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    """{name: path} of the RUNS, written once per session."""
    d = tmp_path_factory.mktemp("runs")
    return {name: run_model(d / f"{name}.mcap", args) for name, args in RUNS.items()}


@pytest.fixture(scope="session")
def inspected(runs):
    """{name: the inspect --json document} of the RUNS."""
    return {name: inspect_json(path) for name, path in runs.items()}
