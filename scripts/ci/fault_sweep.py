#!/usr/bin/env python3
"""The fault and bad-input sweep (issue 31, item 6): runs the real binaries through bad input
of every subcommand and through faults — a coordinator, a resume or a worker killed at seeded
moments, a stopped worker, SIGINT/SIGTERM, a merge onto a live run, a stale lock, a closed
stdout, many workers — and checks what a careful user expects of each: bad input exits 2 with
a message naming the flag or file and writes nothing; a fault loses nothing (the finished run
is bit-identical, digests and ensembles, to an uninterrupted one) and nothing hangs or panics.

    scripts/ci/fault_sweep.py [--quick] [--bin DIR] [--jobs N] [--filter TEXT]

Prints one row per case (case, expected, observed, verdict) and a summary, and exits 1 if any
case fails. `--quick` (what CI runs) keeps every bad-input case and one fault case of each
kind. `--bin`: the directory of `granular` and `granular-worker` (default target/release).
Standard library only.
"""

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


class Sweep:
    def __init__(self, bin_dir, work):
        self.exe = str(Path(bin_dir) / "granular")
        self.work = Path(work)

    def dir(self, name):
        d = self.work / name
        d.mkdir(parents=True, exist_ok=True)
        return d

    def run(self, args, cwd, timeout=300, env=None, stdout=subprocess.PIPE):
        e = dict(os.environ, NO_COLOR="1")
        e.update(env or {})
        return subprocess.run([self.exe, *args], cwd=cwd, stdout=stdout,
                              stderr=subprocess.PIPE, timeout=timeout, env=e)

    def start(self, args, cwd):
        return subprocess.Popen([self.exe, *args], cwd=cwd, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, env=dict(os.environ, NO_COLOR="1"))

    def inspect(self, path):
        p = self.run(["inspect", "--json", str(path)], cwd=self.work)
        return json.loads(p.stdout) if p.returncode == 0 else None


def units_of(sweep, path):
    """(point, first realization, digests) of every committed unit, read with the project's
    Python package (`inspect` does not print digests)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"))
    code = ("import granular,json,sys; r=granular.open(sys.argv[1]);"
            "print(json.dumps(sorted((u['point'],u['first_realization'],u['digests'])"
            " for u in r.units().to_dict('records'))))")
    p = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, env=env)
    return json.loads(p.stdout) if p.returncode == 0 else None


def same_run(sweep, a, b):
    """Whether two finished run files hold the same realizations and ensembles."""
    da, db = sweep.inspect(a), sweep.inspect(b)
    if da is None or db is None:
        return False, "not readable"
    if da["state"] != "finished" or db["state"] != "finished":
        return False, f"states {da['state']}, {db['state']}"
    if da["points"] != db["points"]:
        return False, "ensembles differ"
    ua, ub = units_of(sweep, a), units_of(sweep, b)
    if ua is None or ub is None:
        return False, "units not readable"
    flat = lambda us: sorted((p, f + i, d) for p, f, ds in us for i, d in enumerate(ds))
    if flat(ua) != flat(ub):
        return False, "digests differ"
    return True, "bit-identical"


# ---- bad input -------------------------------------------------------------------------

BAD_NUMBERS = ["-1", "nan", "inf", "abc", "", "1e999"]
FLAGS = {
    "fractional": {
        "--gamma": BAD_NUMBERS + ["0", "1/0", "-3/7"],
        "--omega": BAD_NUMBERS + ["0"],
        "--objects": BAD_NUMBERS + ["0", "1.5", "99999999999"],
        "--ratio": BAD_NUMBERS + ["0", "1", "2"],
        "--realizations": BAD_NUMBERS + ["0", "1.5"],
        "--bins": BAD_NUMBERS + ["0", "1.5"],
        "--t-min": BAD_NUMBERS + ["0"],
        "--t-max": BAD_NUMBERS + ["0", "0.5"],
        "--estimator": ["", "bogus", "1"],
        "--switch": ["", "1", "a:b@c", "1:2", "0:1@10", "1:1@-5"],
        "--stream": ["", "0", "3", "v9"],
    },
    "tapping": {
        "--disks": BAD_NUMBERS + ["0", "1", "99999999999999"],
        "--type": ["", "C", "1"],
        "--xi": BAD_NUMBERS,
        "--taps": BAD_NUMBERS + ["0"],
        "--replicas": BAD_NUMBERS + ["0"],
        "--snapshot-every": BAD_NUMBERS,
        "--cutoff": BAD_NUMBERS + ["0.5", "3"],
        "--eps0": BAD_NUMBERS + ["2"],
        "--mu": BAD_NUMBERS,
        "--rules": ["", "bogus"],
        "--rule": ["", "x", "lift-off=bogus", "nosuch=1"],
        "--powers": ["", "bogus"],
        "--stream": ["", "v3"],
        "--max-collisions": BAD_NUMBERS + ["0"],
    },
    "rsa": {
        "--lattice": BAD_NUMBERS + ["0", "2", "99999999999"],
        "--lattices": BAD_NUMBERS + ["0"],
        "--protocol": ["", "bogus", "const:", "const:2", "const:-1", "step:1", "linear:a..b@c+d",
                       "density:1,2"],
        "--theta-start": BAD_NUMBERS + ["2"],
        "--bins": BAD_NUMBERS + ["0"],
        "--t-max": BAD_NUMBERS + ["0"],
        "--algorithm": ["", "bogus"],
        "--convention": ["", "bogus"],
    },
    "common": {
        "--seed": ["-1", "abc", "", "1.5"],
        "--workers": ["-1", "0", "abc", "", "100000"],
        "--unit-size": ["-1", "0", "abc", ""],
        "--checkpoint-every": ["-1", "abc", ""],
        "--shard": ["", "1", "2/2", "0/0", "a/b", "-1/2"],
        "--target-sem": BAD_NUMBERS + ["0"],
        "--stall-timeout": ["-1", "nan", "soon", ""],
    },
}


def bad_flag_cases(sweep):
    cases = []
    for model, flags in FLAGS.items():
        models = ["fractional", "rsa", "tapping"] if model == "common" else [model]
        for m in models:
            for flag, values in flags.items():
                for v in values:
                    if model == "common" and m != "fractional" and flag not in ("--seed", "--workers"):
                        continue
                    cases.append((f"run {m} {flag} {v!r}", ["run", m, flag, v], flag))
    out = []
    for name, args, flag in cases:
        # the message names the flag, or the parameter behind it (`lattice L = 2 …`)
        needle = flag.lstrip("-")
        out.append((name, "exit 2, names " + needle, bad_input(sweep, args, needle)))
    return out


def bad_input(sweep, args, needle, out_name="x.mcap", cwd=None):
    def check():
        d = cwd or Path(tempfile.mkdtemp(dir=sweep.work))
        extra = ["--out", out_name] if args[0] == "run" else []
        p = sweep.run([*args, *extra], cwd=d, timeout=60)
        err = p.stderr.decode(errors="replace")
        written = args[0] == "run" and (d / out_name).exists()
        ok = p.returncode == 2 and needle in err and not written and "panicked" not in err
        observed = f"exit {p.returncode}" + (", wrote a file" if written else "") + \
            ("" if needle in err else f", message lacks {needle!r}: {err.strip()[:80]!r}")
        return ok, observed
    return check


CONFIGS = [
    ('model = "quantum"\n', "quantum"),
    ('model = "rsa"\n[rsa]\nlattices = 0\n', "rsa.lattices"),
    ('model = "tapping"\n[tapping]\nreplicas = 0\n', "tapping.replicas"),
    ('model = "tapping"\n[tapping]\ntaps = 0\n', "tapping.taps"),
    ('model = "fractional"\n[fractional]\nrealizations = 0\n', "fractional.realizations"),
    ('model = "fractional"\n[fractional]\nbins = 0\n', "bins"),
    ('model = "fractional"\nworkers = 0\n', "workers"),
    ('model = "fractional"\nnosuch = 1\n', "nosuch"),
    ('model = "fractional"\n[fractional]\nnosuch = 1\n', "nosuch"),
    ('model = "fractional"\n[fractional]\ngamma = "abc"\n', "gamma"),
    ('model = "fractional"\n[fractional]\nomega = -1\n', "omega"),
    ('model = "rsa"\n[rsa]\nprotocol = "bogus"\n', "protocol"),
    ('model = "tapping"\n[tapping]\nxi = "x"\n', "xi"),
    ('this is not toml = = \n', "toml"),
    ('model = 5\n', "model"),
    ("", "model"),
]


def config_cases(sweep):
    out = []
    for i, (text, needle) in enumerate(CONFIGS):
        def check(text=text, needle=needle, i=i):
            d = Path(tempfile.mkdtemp(dir=sweep.work))
            (d / "c.toml").write_text(text)
            p = sweep.run(["run", "--config", "c.toml", "--out", "x.mcap"], cwd=d, timeout=60)
            err = p.stderr.decode(errors="replace")
            ok = p.returncode == 2 and needle in err and not (d / "x.mcap").exists()
            return ok, f"exit {p.returncode}: {err.strip()[:90]!r}"
        out.append((f"config {text.strip()[:40]!r}", f"exit 2, names {needle}", check))
    return out


def bad_files(sweep, finished):
    """Files that are not runs, given to every reader and to resume/merge."""
    d = sweep.dir("badfiles")
    data = finished.read_bytes()
    files = {
        "random.mcap": os.urandom(3000),
        "empty.mcap": b"",
        "text.mcap": b"hello\n" * 100,
        "magic-only.mcap": data[:8],
        "cut-header.mcap": data[:20],
        "flipped.mcap": data[: len(data) // 2] + bytes(b ^ 0xFF for b in data[len(data) // 2: len(data) // 2 + 64]) + data[len(data) // 2 + 64:],
    }
    for name, content in files.items():
        (d / name).write_bytes(content)
    (d / "adir.mcap").mkdir(exist_ok=True)
    names = [*files, "adir.mcap", "missing.mcap"]
    commands = [
        ["inspect"], ["inspect", "--json"], ["watch", "--once"], ["fit"], ["report", "--out", "rep"],
        ["resume"], ["replay", "--point", "0", "--realization", "0"], ["analyze", "--tap", "1"],
    ]
    out = []
    for name in names:
        for c in commands:
            args = [c[0], name, *c[1:]]
            def check(args=args, name=name):
                p = sweep.run(args, cwd=d, timeout=60)
                err = p.stderr.decode(errors="replace")
                ok = p.returncode == 2 and "panicked" not in err and name.split(".")[0] in err
                return ok, f"exit {p.returncode}: {err.strip()[:80]!r}"
            out.append((f"{' '.join(args[:1])} {name} {' '.join(args[2:])}", "exit 2, file named", check))
        def merge_check(name=name):
            p = sweep.run(["merge", name, name, "--out", "m.mcap"], cwd=d, timeout=60)
            ok = p.returncode == 2 and not (d / "m.mcap").exists()
            return ok, f"exit {p.returncode}"
        out.append((f"merge {name}", "exit 2, nothing written", merge_check))
    return out


def misc_input_cases(sweep, finished, tapping):
    d = finished.parent
    cases = [
        (["replay", finished.name, "--point", "9", "--realization", "0"], "--point"),
        (["replay", finished.name, "--point", "0", "--realization", "99999"], "--realization"),
        (["replay", finished.name, "--point", "0", "--realization", "0", "--steps", "2"], "--steps"),
        (["replay", finished.name, "--point", "0", "--realization", "0", "--snapshot-every", "2"], "--snapshot-every"),
        (["fit", finished.name, "--law", "bogus"], "--law"),
        (["fit", finished.name, "--from", "10", "--to", "1"], "--from"),
        (["fit", finished.name, "--from", "1e99"], "--from"),
        (["fit", finished.name, "--fix", "bogus=1"], "bogus"),
        (["fit", finished.name, "--fix", "alpha=2"], "alpha"),
        (["report", finished.name, "--out", "/proc/granular-no/rep"], "--out"),
        (["report", finished.name, "--out", finished.name], "--out"),
        (["analyze", tapping.name, "--tap", "99999"], "--tap"),
        (["analyze", tapping.name, "--tap", "1", "--replica", "999"], "--replica"),
        (["analyze", tapping.name, "--tap", "1", "--point", "9"], "--point"),
        (["analyze", finished.name, "--tap", "1"], "tapping"),
        (["merge", finished.name, "--out", "m2.mcap"], "shard"),
        (["merge", finished.name, finished.name, "--out", finished.name, "--force"], "--out"),
        (["watch", finished.name, "--every", "-1"], "--every"),
        (["watch", finished.name, "--html", "/proc/granular-no"], "--html"),
        (["resume", finished.name], "finished"),
        (["ml", "--alpha", "2", "--x", "1"], "--alpha"),
        (["ml", "--alpha", "0.5", "--x", "-1"], "--x"),
        (["completions", "bogus"], "bogus"),
        (["run", "fractional", "--gamma", "0.001", "--omega", "0.001"], "gamma"),
        (["run", "fractional", "--shard", "0/2", "--target-sem", "0.01"], "--shard"),
        (["run", "fractional", "--target-observable", "bogus", "--target-sem", "0.1"], "bogus"),
        (["run", "rsa", "--t-max", "1e30"], "attempts"),
        (["bogus-command"], "bogus-command"),
    ]
    out = []
    for args, needle in cases:
        out.append((" ".join(a if a else "''" for a in args)[:70], f"exit 2, names {needle}",
                    bad_input(sweep, args, needle, cwd=d)))
    def ipc_check():
        dd = Path(tempfile.mkdtemp(dir=sweep.work))
        p = sweep.run(["run", "fractional", "--realizations", "10", "--out", "x.mcap"], cwd=dd,
                      env={"GRANULAR_IPC_ROOT": "/proc/granular-no"}, timeout=60)
        err = p.stderr.decode(errors="replace")
        ok = p.returncode == 2 and "/proc/granular-no" in err and not (dd / "x.mcap").exists()
        return ok, f"exit {p.returncode}: {err.strip()[:80]!r}"
    out.append(("run with an unusable GRANULAR_IPC_ROOT", "exit 2, path named, no file", ipc_check))
    return out


# ---- faults ----------------------------------------------------------------------------

RUNS = {
    "fractional": ["run", "fractional", "--gamma", "2/3,3/2", "--bins", "40", "--t-max", "1e6",
                   "--realizations", "12000", "--unit-size", "50", "--workers", "2", "--quiet",
                   "--seed", "11"],
    "rsa": ["run", "rsa", "--lattice", "4000", "--lattices", "48", "--t-max", "300",
            "--unit-size", "1", "--workers", "2", "--quiet", "--seed", "11"],
    "tapping": ["run", "tapping", "--disks", "150", "--taps", "60", "--replicas", "4",
                "--workers", "2", "--checkpoint-every", "3", "--quiet", "--seed", "11"],
}


def committed(sweep, path):
    doc = sweep.inspect(path)
    return doc["units"] if doc else 0


def wait_until(cond, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        time.sleep(0.01)
    return False


def children(pid):
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
                if int(stat[stat.rfind(")") + 2:].split()[1]) == pid:
                    out.append(int(p.name))
            except (OSError, ValueError, IndexError):
                pass
    return out


WALL = {}


def reference(sweep, model):
    """The uninterrupted run of `model` (made once); its wall time is in WALL[model]."""
    d = sweep.dir(f"ref-{model}")
    ref = d / "ref.mcap"
    if not ref.exists():
        t0 = time.monotonic()
        p = sweep.run([*RUNS[model], "--out", "ref.mcap"], cwd=d)
        assert p.returncode == 0, p.stderr
        WALL[model] = time.monotonic() - t0
    return ref


def fresh_run(sweep, model, name):
    """The case's directory (`name`), cleared of an earlier `k.mcap`, and a started run of
    `model` writing `k.mcap` there: (directory, file, process)."""
    d = sweep.dir(name)
    f = d / "k.mcap"
    for x in d.glob("k.mcap*"):
        x.unlink()
    return d, f, sweep.start([*RUNS[model], "--out", "k.mcap"], cwd=d)


def resumed(sweep, ref, d, f):
    """Resumes `d/k.mcap` and compares it with the uninterrupted run `ref`: (ok, why)."""
    p = sweep.run(["resume", "k.mcap", "--quiet"], cwd=d)
    if p.returncode != 0:
        return False, f"resume exit {p.returncode}: {p.stderr.decode()[:80]!r}"
    return same_run(sweep, ref, f)


def kill_coordinator_case(sweep, model, frac, k):
    def check():
        ref = reference(sweep, model)
        delay = frac * WALL[model]
        d, f, child = fresh_run(sweep, model, f"killc-{model}-{k}")
        time.sleep(delay)
        child.kill()
        child.wait()
        if not f.exists():
            return True, "killed before the file existed (nothing to resume)"
        state = (sweep.inspect(f) or {}).get("state")
        if state == "finished":
            ok, why = same_run(sweep, ref, f)
            return ok, f"finished before the kill; {why}"
        ok, why = resumed(sweep, ref, d, f)
        return ok, f"killed at {delay:.2f} s ({state}), resumed: {why}"
    return (f"kill -9 {model} coordinator at {frac:.0%} of its run", "resume bit-identical", check)


def kill_at_creation_case(sweep, model):
    """A kill the moment the run file appears: the file must already read as a run file."""
    def check():
        ref = reference(sweep, model)
        d, f, child = fresh_run(sweep, model, f"killcreate-{model}")
        while child.poll() is None and not f.exists():
            time.sleep(0.0002)
        child.kill()
        child.wait()
        if not f.exists():
            return False, "the run ended without its file"
        size = f.stat().st_size
        ok, why = resumed(sweep, ref, d, f)
        return ok, f"killed as the file appeared ({size} bytes), resumed: {why}"
    return (f"kill -9 {model} coordinator as its file appears", "resume bit-identical", check)


def kill_resume_case(sweep, model, delay, k):
    def check():
        ref = reference(sweep, model)
        d, f, child = fresh_run(sweep, model, f"killr-{model}-{k}")
        wait_until(lambda: f.exists() and committed(sweep, f) >= 1, 30)
        child.kill()
        child.wait()
        r = sweep.start(["resume", "k.mcap", "--quiet"], cwd=d)
        time.sleep(delay)
        r.kill()
        r.wait()
        p = sweep.run(["resume", "k.mcap", "--quiet"], cwd=d)
        if p.returncode != 0 and b"finished run" not in p.stderr:
            return False, f"second resume exit {p.returncode}: {p.stderr.decode()[:80]!r}"
        ok, why = same_run(sweep, ref, f)
        return ok, f"resume killed at {delay:.2f} s, resumed again: {why}"
    return (f"kill -9 {model} resume at {delay:.2f} s", "bit-identical", check)


def kill_worker_case(sweep, model, delay, k, sig=signal.SIGKILL, stall=False):
    def check():
        ref = reference(sweep, model)
        d = sweep.dir(f"killw-{model}-{k}-{int(sig)}")
        f = d / "w.mcap"
        for x in d.glob("w.mcap*"):
            x.unlink()
        extra = ["--stall-timeout", "2"] if stall else []
        child = sweep.start([*RUNS[model], *extra, "--out", "w.mcap"], cwd=d)
        wait_until(lambda: len(children(child.pid)) >= 2, 20)
        time.sleep(delay)
        kids = children(child.pid)
        if kids:
            os.kill(kids[0], sig)
        try:
            child.wait(timeout=240)
        except subprocess.TimeoutExpired:
            child.kill()
            return False, "the run hung"
        if child.returncode != 0:
            return False, f"exit {child.returncode}: {child.stderr.read().decode()[:80]!r}"
        ok, why = same_run(sweep, ref, f)
        return ok, f"{signal.Signals(sig).name} to a worker at {delay:.2f} s: {why}"
    what = "SIGSTOP (stall)" if stall else signal.Signals(sig).name
    return (f"{what} {model} worker at {delay:.2f} s", "finishes bit-identical", check)


def signal_case(sweep, model, sig, frac, k):
    code = 128 + int(sig)
    def check():
        ref = reference(sweep, model)
        delay = frac * WALL[model]
        d = sweep.dir(f"sig-{model}-{k}")
        f = d / "s.mcap"
        for x in d.glob("s.mcap*"):
            x.unlink()
        child = sweep.start([*RUNS[model], "--out", "s.mcap"], cwd=d)
        wait_until(lambda: f.exists(), 20)
        time.sleep(delay)
        child.send_signal(sig)
        child.wait(timeout=120)
        err = child.stderr.read().decode(errors="replace")
        if child.returncode == 0:
            ok, why = same_run(sweep, ref, f)
            return ok, f"finished first; {why}"
        if child.returncode != code or signal.Signals(sig).name not in err:
            return False, f"exit {child.returncode}: {err.strip()[:80]!r}"
        state = (sweep.inspect(f) or {}).get("state")
        if state != "interrupted":
            return False, f"state {state} after the signal"
        p = sweep.run(["resume", "s.mcap", "--quiet"], cwd=d)
        if p.returncode != 0:
            return False, f"resume exit {p.returncode}"
        ok, why = same_run(sweep, ref, f)
        return ok, f"exit {code}, interrupted, resumed: {why}"
    return (f"{signal.Signals(sig).name} {model} at {frac:.0%} of its run", f"exit {code}, resume identical", check)


def workers_case(sweep, workers):
    def check():
        ref = reference(sweep, "fractional")
        d = sweep.dir(f"workers-{workers}")
        args = list(RUNS["fractional"])
        i = args.index("--workers")
        args[i + 1] = str(workers)
        p = sweep.run([*args, "--out", "w.mcap", "--force"], cwd=d)
        if p.returncode != 0:
            return False, f"exit {p.returncode}: {p.stderr.decode()[:80]!r}"
        ok, why = same_run(sweep, ref, d / "w.mcap")
        return ok, f"{workers} workers: {why}"
    return (f"fractional on {workers} workers", "bit-identical to 2", check)


def closed_stdout_case(sweep, args_fn, name):
    def check():
        d = sweep.dir("closed-stdout")
        r, w = os.pipe()
        os.close(r)
        p = subprocess.run([sweep.exe, *args_fn()], cwd=d, stdout=w, stderr=subprocess.PIPE,
                           timeout=120)
        os.close(w)
        err = p.stderr.decode(errors="replace")
        ok = "panicked" not in err and p.returncode in (0, 1, 141)
        return ok, f"exit {p.returncode}" + (", PANIC" if "panicked" in err else "")
    return (f"{name} into a closed pipe", "no panic", check)


def live_merge_case(sweep):
    def check():
        d = sweep.dir("live-merge")
        for s in ("0/2", "1/2"):
            sweep.run([*RUNS["fractional"], "--shard", s, "--out", f"s{s[0]}.mcap", "--force"], cwd=d)
        f = d / "live.mcap"
        if f.exists():
            f.unlink()
        args = list(RUNS["tapping"])
        args[args.index("--taps") + 1] = "300"
        child = sweep.start([*args, "--out", "live.mcap"], cwd=d)
        wait_until(lambda: f.exists() and (sweep.inspect(f) or {}).get("checkpoints", 0) > 0, 60)
        p = sweep.run(["merge", "s0.mcap", "s1.mcap", "--force", "--out", "live.mcap"], cwd=d)
        child.wait(timeout=300)
        state = (sweep.inspect(f) or {}).get("state")
        ok = p.returncode == 2 and child.returncode == 0 and state == "finished"
        return ok, f"merge exit {p.returncode}, run exit {child.returncode}, file {state}"
    return ("merge --force onto a live run", "refused (2), run intact", check)


def stale_lock_case(sweep):
    def check():
        d = sweep.dir("stale-lock")
        f = d / "k.mcap"
        for x in d.glob("k.mcap*"):
            x.unlink()
        child = sweep.start([*RUNS["fractional"], "--out", "k.mcap"], cwd=d)
        wait_until(lambda: f.exists() and committed(sweep, f) >= 1, 30)
        child.kill()
        child.wait()
        (d / "k.mcap.lock").write_text(f"{os.getpid()}\n")
        p = sweep.run(["watch", "k.mcap", "--once", "--json"], cwd=d)
        doc = json.loads(p.stdout) if p.returncode == 0 else {}
        r = sweep.run(["resume", "k.mcap", "--quiet"], cwd=d)
        ok = doc.get("state") == "interrupted" and r.returncode == 0
        return ok, f"watch says {doc.get('state')}, resume exit {r.returncode}"
    return ("stale lock naming a live unrelated pid", "interrupted, resumes", check)


def fault_cases(sweep, quick):
    rng = random.Random(31)
    out = []
    models = list(RUNS)
    n_kill, n_resume, n_worker, n_sig, n_stall = (1, 1, 1, 1, 1) if quick else (16, 6, 10, 4, 2)
    for m in models:
        for k in range(n_kill):
            out.append(kill_coordinator_case(sweep, m, rng.uniform(0.05, 0.85), k))
        for k in range(n_resume):
            out.append(kill_resume_case(sweep, m, rng.uniform(0.1, 0.8), k))
        for k in range(n_worker):
            out.append(kill_worker_case(sweep, m, rng.uniform(0.05, 0.6), k))
        for k in range(n_sig):
            sig = signal.SIGINT if k % 2 == 0 else signal.SIGTERM
            out.append(signal_case(sweep, m, sig, rng.uniform(0.1, 0.7), k))
    for k in range(n_stall):
        out.append(kill_worker_case(sweep, "tapping", 0.3 + 0.2 * k, k, signal.SIGSTOP, stall=True))
    for m in models:
        out.append(kill_at_creation_case(sweep, m))
    out.append(live_merge_case(sweep))
    out.append(stale_lock_case(sweep))
    for w in ([64] if quick else [1, 64, 256]):
        out.append(workers_case(sweep, w))
    ref = lambda: str(reference(sweep, "fractional"))
    for name, fn in [("inspect", lambda: ["inspect", ref()]),
                     ("inspect --json", lambda: ["inspect", "--json", ref()]),
                     ("fit", lambda: ["fit", ref()]),
                     ("run", lambda: [*RUNS["fractional"], "--out", "cs.mcap", "--force"]),
                     ("--help", lambda: ["run", "--help"])]:
        out.append(closed_stdout_case(sweep, fn, name))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="every bad-input case, one fault case of each kind")
    ap.add_argument("--bin", default=str(ROOT / "target" / "release"))
    ap.add_argument("--jobs", type=int, default=2, help="bad-input cases run this many at a time")
    ap.add_argument("--filter", default="", help="only cases whose name contains this")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="granular-sweep-"))
    sweep = Sweep(args.bin, work)
    started = time.monotonic()
    try:
        base = sweep.dir("base")
        p = sweep.run([*RUNS["fractional"], "--out", "f.mcap"], cwd=base)
        assert p.returncode == 0, p.stderr
        p = sweep.run(["run", "tapping", "--disks", "100", "--taps", "3", "--replicas", "2",
                       "--snapshot-every", "1", "--quiet", "--out", "t.mcap"], cwd=base)
        assert p.returncode == 0, p.stderr
        inputs = (bad_flag_cases(sweep) + config_cases(sweep)
                  + bad_files(sweep, base / "f.mcap")
                  + misc_input_cases(sweep, base / "f.mcap", base / "t.mcap"))
        faults = fault_cases(sweep, args.quick)
        inputs = [c for c in inputs if args.filter in c[0]]
        faults = [c for c in faults if args.filter in c[0]]

        def run_case(case):
            name, expected, check = case
            t0 = time.monotonic()
            try:
                ok, observed = check()
            except Exception as e:  # a case that crashes the sweep is a failure of that case
                ok, observed = False, f"{type(e).__name__}: {e}"
            return name, expected, observed, ok, time.monotonic() - t0

        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            results = list(pool.map(run_case, inputs))
        results += [run_case(c) for c in faults]  # one at a time: they time themselves
        width = max(len(r[0]) for r in results)
        print(f"{'case':<{width}}  {'expected':<32}  verdict  observed")
        for name, expected, observed, ok, secs in results:
            print(f"{name:<{width}}  {expected:<32}  {'ok  ' if ok else 'FAIL'}     {observed}")
        failed = [r for r in results if not r[3]]
        print(f"\n{len(results)} cases ({len(inputs)} bad input, {len(faults)} faults), "
              f"{len(results) - len(failed)} passed, {len(failed)} failed, "
              f"{time.monotonic() - started:.0f} s")
        return 1 if failed else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
