"""One linear pass over a run file with the official reader, ``mcap.stream_reader``.

The layout (written by ``runfile/src/writer.rs``): a metadata record ``run``
(``config`` as a JSON string, ``master_seed``, ``program_version``, ...), then chunks of JSON
messages on ``/units``, ``/unit_sums``, ``/ensemble/p<point>/<observable>`` (one message per
bin), ``/<model>/p<point>/step`` and ``/snapshot`` (channel metadata ``record_kind``),
``/trace/p<point>``, ``/sums``, ``/target``, ``/checkpoint``, ``/unit_progress``, more
metadata records (``timing``, ``batch_means``, ...), and at the end the data end record, the
summary and the end magic. The summary only repeats what came before: it is not read, so a
file without one (still being written, or its run killed) reads the same way, up to its last
whole record.
"""

import builtins
import json
import os
from dataclasses import dataclass, field

from mcap.exceptions import InvalidMagic

try:
    from mcap.exceptions import RecordLengthLimitExceeded
except ImportError:  # mcap < 1.2 has no limit: _StrictFile refuses such a record itself
    class RecordLengthLimitExceeded(Exception):
        """Never raised."""
from mcap.records import Channel, DataEnd, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from .errors import CorruptRunError, NotARunError

MAGIC = b"\x89MCAP0\r\n"

# Channels whose messages are kept (raw), by topic; the rest are only counted.
_KEPT_TOPICS = ("/units", "/target", "/unit_sums")


class _Truncated(Exception):
    """The file ended inside a record."""


class _StrictFile:
    """A read-only view of the first ``size`` bytes of a file whose ``read(n)`` returns
    exactly ``n`` bytes or raises :class:`_Truncated`. ``mcap``'s stream reader accepts a
    short read as data, so that a file cut inside a record would surface as a CRC, zstd or
    struct error, indistinguishable from damage; with this it surfaces as truncation."""

    def __init__(self, f, size):
        self._f = f
        self._left = size

    def read(self, n=-1):
        if n is None or n < 0:
            n = self._left
        if n > self._left:
            raise _Truncated()
        data = self._f.read(n)
        if len(data) != n:
            raise _Truncated()
        self._left -= n
        return data


@dataclass
class Scan:
    """What one pass over a run file collected."""

    path: str
    metadata: dict = field(default_factory=dict)  # name -> {field: str}, later wins
    channels: dict = field(default_factory=dict)  # id -> mcap Channel
    schemas: dict = field(default_factory=dict)  # id -> mcap Schema
    messages: dict = field(default_factory=dict)  # channel id -> [Message] (kept kinds)
    counts: dict = field(default_factory=dict)  # topic -> messages seen
    data_end: bool = False
    cut_short: bool = False

    @property
    def complete(self):
        """Whether the file was finished (``granular inspect --json``'s ``complete``)."""
        return self.data_end and not self.cut_short

    def kept(self, channel):
        """Whether messages of `channel` are kept."""
        return (
            channel.topic in _KEPT_TOPICS
            or channel.topic.startswith("/ensemble/")
            or "record_kind" in channel.metadata
        )


def _ends_with_magic(f, size):
    """Whether the first `size` bytes of `f` (the file as it was when opened: a file being
    written may have been finished since) end with the MCAP end magic."""
    if size < 16:
        return False
    f.seek(size - 8)
    return f.read(8) == MAGIC


def scan(path):
    """Reads the run file at `path` once, linearly. Raises :class:`NotARunError` for a file
    that is not MCAP or has no ``run`` metadata, :class:`CorruptRunError` for a damaged one;
    a file cut short is read up to its last whole record (``Scan.cut_short``)."""
    path = os.fspath(path)
    s = Scan(path=path)
    with builtins.open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        reader = StreamReader(_StrictFile(f, size), validate_crcs=True)
        records = reader.records
        try:
            first = True
            while True:
                try:
                    record = next(records)
                except StopIteration:
                    break
                except (_Truncated, RecordLengthLimitExceeded):
                    # A record running past the end: the file was cut there, or (length
                    # 2^64 - 1) the writer is inside that chunk and fills its length in last.
                    if first:
                        raise NotARunError(f"{path}: too short to be a run file") from None
                    s.cut_short = True
                    break
                except InvalidMagic as e:
                    if first:
                        raise NotARunError(f"{path}: not an MCAP file") from e
                    raise
                first = False
                if s.data_end:
                    continue  # the summary repeats schemas and channels
                _take(s, record)
        except (NotARunError, CorruptRunError):
            raise
        except Exception as e:  # CRC, zstd, struct, JSON errors: damage inside the file
            raise CorruptRunError(f"{path}: damaged: {type(e).__name__}: {e}") from e
        if s.cut_short and _ends_with_magic(f, size):
            # A file cut short does not end with the magic; one that does is damaged inside.
            raise CorruptRunError(f"{path}: damaged: a record runs past the end of the file")
    if "run" not in s.metadata:
        raise NotARunError(f"{path}: no `run` metadata record: not a granular run file")
    return s


def _take(s, record):
    if isinstance(record, DataEnd):
        s.data_end = True
    elif isinstance(record, Metadata):
        s.metadata[record.name] = dict(record.metadata)
    elif isinstance(record, Schema):
        s.schemas[record.id] = record
    elif isinstance(record, Channel):
        s.channels[record.id] = record
        if s.kept(record):
            s.messages.setdefault(record.id, [])
    elif isinstance(record, Message):
        channel = s.channels.get(record.channel_id)
        if channel is None:
            raise CorruptRunError(f"{s.path}: message on unknown channel {record.channel_id}")
        s.counts[channel.topic] = s.counts.get(channel.topic, 0) + 1
        if record.channel_id in s.messages:
            s.messages[record.channel_id].append(record)


def loads(data, what, path):
    """A message's JSON, or :class:`CorruptRunError`."""
    try:
        return json.loads(data)
    except ValueError as e:
        raise CorruptRunError(f"{path}: {what} is not JSON: {e}") from e
