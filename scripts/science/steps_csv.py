#!/usr/bin/env python3
"""Per-replica step records of a tapping run, as a compressed CSV (one row per replica and tap).

    python3 scripts/science/steps_csv.py RUN.mcap OUT.csv.gz [FIELD ...]

FIELDs default to `global_density density coordination collisions`; values are written to 7 significant
digits (a float32's precision, far below a replica's tap-to-tap noise). Columns: point,
replica, tap, then the fields. Reads the `/tapping/p<point>/step` channels with the official
`mcap` reader only.
"""
import gzip
import json
import re
import sys

from mcap.reader import make_reader


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    run, out = sys.argv[1], sys.argv[2]
    fields = sys.argv[3:] or ["global_density", "density", "coordination", "collisions"]
    rows = []
    with open(run, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            m = re.fullmatch(r"/tapping/p(\d+)/step", channel.topic)
            if not m:
                continue
            r = json.loads(message.data)
            vals = [r.get(k) for k in fields]
            rows.append((int(m.group(1)), r["realization"], r["step"], vals))
    rows.sort(key=lambda x: x[:3])
    with gzip.open(out, "wt", encoding="ascii", compresslevel=9) as g:
        g.write(",".join(["point", "replica", "tap", *fields]) + "\n")
        for p, rep, tap, vals in rows:
            cells = ["" if v is None else f"{v:.7g}" for v in vals]
            g.write(f"{p},{rep},{tap},{','.join(cells)}\n")
    print(f"{out}: {len(rows)} rows")


if __name__ == "__main__":
    main()
