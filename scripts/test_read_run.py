#!/usr/bin/env python3
"""Tests scripts/read_run.py against a run file written by the Rust writer.

Needs `pip install mcap` (numpy optional) and cargo. Run with pytest or directly:
    python3 scripts/test_read_run.py
The sample comes from `cargo run -p granular --example write_sample_run`, which also writes
what the Rust reader makes of it (the `inspect --json` document); the script's --json output
must equal it number for number, bit for bit.
"""

import atexit
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

import read_run  # noqa: E402

_sample = {}


def sample():
    """(run.mcap, expected JSON document), made once per session."""
    if not _sample:
        d = tempfile.mkdtemp(prefix="granular-read-run-")
        atexit.register(shutil.rmtree, d, True)
        run, expect = os.path.join(d, "run.mcap"), os.path.join(d, "expect.json")
        subprocess.run(
            ["cargo", "run", "-q", "--profile", "test", "-p", "granular", "--example", "write_sample_run", "--",
             run, "--expect", expect],
            cwd=ROOT, check=True)
        with open(expect) as f:
            _sample.update(run=run, expect=json.load(f))
    return _sample["run"], _sample["expect"]


def same(a, b, where="$"):
    """Deep equality; floats must have identical bits (so -0.0 != 0.0)."""
    if isinstance(a, float) or isinstance(b, float):
        assert isinstance(a, float) and isinstance(b, float), f"{where}: {a!r} vs {b!r}"
        assert struct.pack("<d", a) == struct.pack("<d", b), f"{where}: {a!r} vs {b!r}"
    elif isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), f"{where}: keys differ"
        for k in a:
            same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    else:
        assert type(a) is type(b) and a == b, f"{where}: {a!r} vs {b!r}"


def test_json_matches_rust_reader_exactly():
    run, expect = sample()
    out = subprocess.run([sys.executable, os.path.join(HERE, "read_run.py"), run, "--json"],
                         check=True, capture_output=True, text=True).stdout
    doc = json.loads(out)
    same(doc, expect)
    assert [(p["point"], p["observable"]) for p in doc["points"]] == [
        (0, "angle"), (0, "density"), (1, "angle"), (1, "density")]
    assert doc["points"][1]["sem"][0] is None  # NaN is null
    assert doc["points"][1]["axis_name"] == "t" and doc["points"][0]["axis_name"] == "theta"


def test_load_run_values():
    run, expect = sample()
    r = read_run.load_run(run)
    assert r["complete"]
    assert r["meta"]["master_seed"] == str(0xDEADBEEF01234567)
    assert r["metadata"]["timing"] == {"wall_s": "0.25"}
    s = r["series"][1]
    assert math.isnan(float(s["sem"][0]))
    for got, want in zip(list(s["mean"]), expect["points"][1]["mean"]):
        assert struct.pack("<d", float(got)) == struct.pack("<d", want)


def test_table_output():
    run, _ = sample()
    out = subprocess.run([sys.executable, os.path.join(HERE, "read_run.py"), run],
                         check=True, capture_output=True, text=True).stdout
    assert "config:" in out and "point 1 (high)  density  vs t" in out


def test_truncated_file_is_read_up_to_the_cut():
    run, expect = sample()
    data = open(run, "rb").read()
    d = tempfile.mkdtemp(prefix="granular-read-run-cut-")
    atexit.register(shutil.rmtree, d, True)
    for frac in (0.3, 0.6, 0.9, 0.99):
        cut = os.path.join(d, f"cut{frac}.mcap")
        with open(cut, "wb") as f:
            f.write(data[: int(len(data) * frac)])
        r = read_run.load_run(cut)
        assert not r["complete"]
        same(r["config"], expect["config"])
        # Whatever series survived are prefixes of the full ones.
        full = {(p["point"], p["observable"]): p for p in expect["points"]}
        for s in read_run.to_json_doc(r)["points"]:
            p = full[(s["point"], s["observable"])]
            same(s["mean"], p["mean"][: len(s["mean"])])


if __name__ == "__main__":
    tests = [v for k, v in sorted(globals().items()) if k.startswith("test_")]
    failed = 0
    for t in tests:
        try:
            t()
            print(f"ok   {t.__name__}")
        except Exception as e:  # report and go on
            failed += 1
            print(f"FAIL {t.__name__}: {type(e).__name__}: {e}")
    print(f"{len(tests) - failed} passed, {failed} failed")
    sys.exit(1 if failed else 0)
