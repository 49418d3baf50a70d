#!/usr/bin/env python3
"""Load a granular run file (MCAP) in Python, with the official `mcap` package only.

    pip install mcap            # reading; zstd chunks need its `zstandard` dependency
    pip install numpy           # optional: series become numpy arrays

    python3 scripts/read_run.py RUN.mcap           # the config, then a table per series
    python3 scripts/read_run.py RUN.mcap --json    # one JSON document on stdout

The file's layout (see coordinator/src/runfile/): a metadata record `run` whose field
`config` is the validated config as JSON (plus master_seed, program_version, ...); channels
`/ensemble/p<point>/<observable>` with one JSON message per bin,
{"<axis_name>": x, "mean": m, "sem": s, "n": n}, and channel metadata point, label,
observable, axis_name; `/units` and `/trace/p<point>` too (not shown here). Messages are
plain JSON: this script decodes them with json.loads(message.data), no mcap decoder
plugins needed. A JSON null (a non-finite value) is read as NaN.

The --json document has exactly this shape (shared with `granular inspect --json`):

    {"config": <the run's config>,
     "points": [{"point": <int>, "label": <str>, "observable": <str>, "axis_name": "t"|"theta",
                 "axis": [<float>...], "mean": [<float>...], "sem": [<float>...],
                 "n": [<int>...]}, ...]}

with "points" sorted by (point, observable), bins in written order, and non-finite floats
printed as null (so it is strict JSON). Floats are printed with Python's repr, the shortest
string that reads back to the same double, so the numbers survive exactly.

A run file cut short (the run was killed) has no summary: the file is read linearly from the
start, and reading stops quietly at the truncation, keeping every whole chunk before it.
"""

import argparse
import json
import math
import struct
import sys

from mcap.exceptions import McapError
from mcap.records import Channel, DataEnd, Message, Metadata
from mcap.stream_reader import StreamReader

try:
    import numpy as np
except ImportError:  # numpy is optional
    np = None


def _num(x):
    return math.nan if x is None else float(x)


def load_run(path):
    """Read a run file into a dict:

    {"meta": {field: str} of the `run` metadata, "config": the parsed config,
     "metadata": {name: {field: str}}, "complete": bool (False if cut short),
     "series": [{"point", "label", "observable", "axis_name", "axis", "mean", "sem", "n"}]}

    Series values are numpy arrays (float64, n as int64) when numpy is installed, else lists.
    """
    channels = {}  # channel id -> series dict (ensemble channels only)
    rows = {}  # channel id -> [(sequence, row dict)]
    metadata = {}
    complete = False
    data_end = False
    with open(path, "rb") as f:
        # validate_crcs: a damaged chunk raises instead of yielding garbage.
        records = StreamReader(f, validate_crcs=True).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                complete = data_end
                break
            except (McapError, EOFError, struct.error, ValueError, OSError) as e:
                # A file cut short ends inside a record: keep the whole records before it.
                # (Damage inside the file also lands here; say so on stderr.)
                print(f"read_run.py: {path}: stopped at {type(e).__name__}: {e} "
                      "(file cut short?)", file=sys.stderr)
                break
            if data_end:
                continue  # the summary repeats channels; nothing new there
            if isinstance(record, DataEnd):
                data_end = True
            elif isinstance(record, Metadata):
                metadata[record.name] = dict(record.metadata)
            elif isinstance(record, Channel) and record.topic.startswith("/ensemble/"):
                md = record.metadata
                channels[record.id] = {
                    "point": int(md["point"]),
                    "label": md["label"],
                    "observable": md["observable"],
                    "axis_name": md["axis_name"],
                }
                rows.setdefault(record.id, [])
            elif isinstance(record, Message) and record.channel_id in channels:
                rows[record.channel_id].append((record.sequence, json.loads(record.data)))
    if "run" not in metadata:
        raise SystemExit(f"{path}: no `run` metadata record: not a granular run file")
    run = metadata["run"]
    series = []
    for cid, s in channels.items():
        ax = s["axis_name"]
        bins = [r for _, r in sorted(rows[cid], key=lambda sr: sr[0])]
        out = dict(s)
        out["axis"] = [_num(b[ax]) for b in bins]
        out["mean"] = [_num(b["mean"]) for b in bins]
        out["sem"] = [_num(b["sem"]) for b in bins]
        out["n"] = [int(b["n"]) for b in bins]
        series.append(out)
    series.sort(key=lambda s: (s["point"], s["observable"]))
    if np is not None:
        for s in series:
            for k in ("axis", "mean", "sem"):
                s[k] = np.asarray(s[k], dtype=np.float64)
            s["n"] = np.asarray(s["n"], dtype=np.int64)
    return {
        "meta": run,
        "config": json.loads(run["config"]),
        "metadata": metadata,
        "complete": complete,
        "series": series,
    }


def _plain(xs, kind=float):
    """A list of Python numbers; non-finite floats become None (JSON null)."""
    out = []
    for x in xs:
        x = kind(x)
        out.append(None if kind is float and not math.isfinite(x) else x)
    return out


def to_json_doc(run):
    """The --json document (shape in the module docstring)."""
    return {
        "config": run["config"],
        "points": [
            {
                "point": s["point"],
                "label": s["label"],
                "observable": s["observable"],
                "axis_name": s["axis_name"],
                "axis": _plain(s["axis"]),
                "mean": _plain(s["mean"]),
                "sem": _plain(s["sem"]),
                "n": _plain(s["n"], int),
            }
            for s in run["series"]
        ],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="the run's .mcap file")
    ap.add_argument("--json", action="store_true", help="print one JSON document (see the top)")
    args = ap.parse_args()
    run = load_run(args.run)
    if args.json:
        json.dump(to_json_doc(run), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
        return
    meta = run["meta"]
    print(f"run {meta.get('run_id', '?')}  program {meta.get('program_version', '?')}  "
          f"protocol {meta.get('protocol_version', '?')}  master_seed {meta.get('master_seed', '?')}")
    print(f"started {meta.get('started', '?')}  command: {meta.get('command_line', '?')}")
    if not run["complete"]:
        print("(file cut short: showing what was committed)")
    print("config:")
    print(json.dumps(run["config"], indent=2, sort_keys=True))
    for s in run["series"]:
        print()
        print(f"point {s['point']} ({s['label']})  {s['observable']}  vs {s['axis_name']}")
        print(f"{s['axis_name']:>24} {'mean':>24} {'sem':>24} {'n':>8}")
        for x, m, e, n in zip(s["axis"], s["mean"], s["sem"], s["n"]):
            print(f"{float(x)!r:>24} {float(m)!r:>24} {float(e)!r:>24} {int(n):>8}")


if __name__ == "__main__":
    main()
