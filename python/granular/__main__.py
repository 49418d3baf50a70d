"""``python -m granular RUN.mcap [--json]``: a run file's config and ensemble tables, or the
``granular inspect --json`` document (same fields, same numbers)."""

import argparse
import json
import sys

from . import GranularError, open as open_run


def main(argv=None):
    """The command line; returns the exit code (2 for a file that is not a readable run)."""
    ap = argparse.ArgumentParser(prog="python -m granular", description=__doc__.split("\n")[0])
    ap.add_argument("run", help="the run's .mcap file")
    ap.add_argument("--json", action="store_true",
                    help="print the `granular inspect --json` document")
    args = ap.parse_args(argv)
    try:
        r = open_run(args.run)
    except (GranularError, OSError) as e:
        print(f"python -m granular: {e}", file=sys.stderr)
        return 2
    if args.json:
        json.dump(r.inspect(), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
        return 0
    m = r.meta
    print(f"run {m.get('run_id', '?')}  program {m.get('program_version', '?')}  "
          f"master_seed {m.get('master_seed', '?')}  {r.state}")
    print(f"command: {m.get('command_line', '?')}")
    print("config:")
    print(json.dumps(r.config, indent=2, sort_keys=True))
    for obs in r.observables:
        df = r.ensemble(obs)
        for (point, label), g in df.groupby(["point", "label"], sort=True):
            print(f"\npoint {point} ({label})  {obs}  vs {df.attrs['axis_name']}")
            print(g[["time", "mean", "sem", "n"]]
                  .rename(columns={"time": df.attrs["axis_name"]})
                  .to_string(index=False, float_format=repr))
    return 0


if __name__ == "__main__":
    sys.exit(main())
