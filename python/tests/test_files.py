"""Files cut short, still being written, damaged, or not run files at all."""

import os
import subprocess
import time

import pytest

import granular
from conftest import bin_dir, inspect_json, same


def cut(src, dst, at):
    dst.write_bytes(src.read_bytes()[:at])
    return dst


@pytest.mark.parametrize("name", ["fractional", "tapping"])
def test_cut_file_reads_like_inspect(runs, inspected, tmp_path, name):
    """A copy cut anywhere reads its whole records, says it is interrupted, shows the curves
    of its committed units (partial) and holds what `inspect --json` reads of the same cut
    file, every float bit for bit; cut before the `run` record, both refuse it as not a run
    file."""
    full = granular.open(runs[name])
    size = os.path.getsize(runs[name])
    seen_run = False
    for frac in (0.01, 0.1, 0.3, 0.5, 0.6, 0.75, 0.9, 0.97, 0.995):
        path = cut(runs[name], tmp_path / f"cut{frac}.mcap", int(size * frac))
        doc = inspect_json(path)
        if doc is None:
            assert not seen_run, f"inspect refused a cut at {frac} after a readable one"
            with pytest.raises(granular.NotARunError):
                granular.open(path)
            continue
        seen_run = True
        r = granular.open(path)
        same(r.inspect(), doc)
        assert r.state == "interrupted" and r.partial and not r.complete
        assert doc["state"] == "interrupted" and doc["partial"] is True
        if r.units_committed:
            assert doc["points"], "no committed curve"
            df = r.ensemble(r.observables[0])
            committed = sum(u["realizations"] for u in r.units().to_dict("records")
                            if u["point"] == 0)
            assert df[df.point == 0]["n"].max() == committed
        assert r.config == full.config
        # what survived is a prefix of the finished file's
        units = r.units()
        assert units.to_dict("records") == full.units().head(len(units)).to_dict("records")
        if name == "tapping":
            steps = r.steps()  # empty before the first replica's records
            if len(steps) == 0:
                continue
            assert set(steps.columns) == set(full.steps().columns)
            merged = steps.merge(full.steps(), on=["point", "replica", "tap"],
                                 suffixes=("", "_full"))
            assert len(merged) == len(steps)
            assert (merged["height"] == merged["height_full"]).all()
    assert seen_run


def test_cut_anywhere_never_fails(runs, tmp_path):
    """Like the Rust reader's test: once the `run` record is in, every cut reads, its units a
    prefix of the finished file's."""
    path = runs["fractional"]
    data = path.read_bytes()
    full = granular.open(path).units()["unit"].tolist()
    readable = 0
    for at in range(0, len(data), 97):
        p = tmp_path / "cut.mcap"
        p.write_bytes(data[:at])
        try:
            r = granular.open(p)
        except granular.NotARunError:
            assert readable == 0, f"cut at {at}"
            continue
        readable += 1
        assert not r.complete
        units = r.units()["unit"].tolist()
        assert units == full[: len(units)]
    assert readable > 0


def test_file_still_being_written(tmp_path):
    """Reads a tapping run's file while the binary writes it: every read succeeds."""
    out = tmp_path / "live.mcap"
    exe = bin_dir() / "granular"
    proc = subprocess.Popen([str(exe), "run", "tapping", "--disks", "60", "--taps", "80",
                             "--replicas", "2", "--workers", "1", "--quiet", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    states = []
    try:
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            if out.exists():
                try:
                    r = granular.open(out)
                except granular.NotARunError:
                    pass  # just created: the `run` record is not in yet
                else:
                    states.append((r.state, r.units_committed, len(r.steps())))
            time.sleep(0.02)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
    assert proc.returncode == 0, proc.stderr.read()
    assert any(s[0] == "running" for s in states), states
    assert states == sorted(states, key=lambda s: (s[1], s[2])), "the file only grows"
    r = granular.open(out)
    assert r.state == "finished" and len(r.steps()) == 2 * 81


def test_chunk_being_written(runs, tmp_path):
    """The writer fills a chunk's length in when the chunk ends (2^64 - 1 until then): a file
    caught inside a chunk reads up to the chunk before, as `inspect` reads it."""
    from mcap.reader import make_reader

    src = runs["tapping"]
    with open(src, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    c = chunks[len(chunks) // 2]
    data = bytearray(src.read_bytes()[: c.chunk_start_offset + c.chunk_length // 2])
    data[c.chunk_start_offset + 1: c.chunk_start_offset + 9] = b"\xff" * 8
    path = tmp_path / "writing.mcap"
    path.write_bytes(bytes(data))
    r = granular.open(path)
    assert r.state == "interrupted"
    same(r.inspect(), inspect_json(path))


@pytest.mark.parametrize("where", ["records", "crc"])
def test_damaged_chunk_is_an_error(runs, tmp_path, where):
    """A byte flipped inside a chunk of a finished file, in its compressed records or in its
    CRC: CorruptRunError (and the binary refuses the file too)."""
    from mcap.reader import make_reader

    with open(runs["fractional"], "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    data = bytearray(runs["fractional"].read_bytes())
    c = chunks[len(chunks) // 2]
    if where == "records":
        data[c.chunk_start_offset + c.chunk_length - 1] ^= 0x55  # their last byte
    else:
        # opcode (1), record length (8), start and end times, uncompressed size (24): the CRC
        data[c.chunk_start_offset + 9 + 24] ^= 0x55
    path = tmp_path / "damaged.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(granular.CorruptRunError, match="damaged"):
        granular.open(path)
    assert inspect_json(path) is None


def test_record_running_past_a_finished_files_end_is_an_error(runs, tmp_path):
    """A finished file (ending with the magic) that cannot be read to its end is damaged,
    not cut short: as the Rust reader says."""
    data = runs["fractional"].read_bytes()
    path = tmp_path / "holed.mcap"
    path.write_bytes(data[: len(data) // 2] + data[len(data) // 2 + 1000:])
    with pytest.raises(granular.CorruptRunError):
        granular.open(path)
    assert inspect_json(path) is None


def test_not_run_files(tmp_path):
    rnd = tmp_path / "random.bin"
    rnd.write_bytes(os.urandom(4096))
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    text = tmp_path / "notes.txt"
    text.write_text("hello\n")
    for p in (rnd, empty, text):
        with pytest.raises(granular.NotARunError):
            granular.open(p)
    with pytest.raises(FileNotFoundError):
        granular.open(tmp_path / "missing.mcap")


def test_foreign_mcap(tmp_path):
    """A valid MCAP file of someone else's: NotARunError."""
    from mcap.writer import Writer

    path = tmp_path / "foreign.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        schema = w.register_schema("point", "jsonschema", b'{"type":"object"}')
        channel = w.register_channel("/pose", "json", schema)
        w.add_message(channel, log_time=1, data=b'{"x": 1}', publish_time=1)
        w.add_metadata("other", {"k": "v"})
        w.finish()
    with pytest.raises(granular.NotARunError, match="no `run` metadata"):
        granular.open(path)
    assert inspect_json(path) is None


def test_exception_hierarchy():
    for e in (granular.NotARunError, granular.CorruptRunError, granular.ModelError):
        assert issubclass(e, granular.GranularError)
    assert issubclass(granular.GranularError, Exception)
