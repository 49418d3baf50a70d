"""The exceptions of :mod:`granular`."""


class GranularError(Exception):
    """Base class of every error this package raises about a run file."""


class NotARunError(GranularError):
    """The file is not a granular run file: not MCAP at all, or an MCAP file without the
    ``run`` metadata record that every run file starts with."""


class CorruptRunError(GranularError):
    """The run file is damaged: a chunk fails its CRC or does not decompress, a record does
    not parse, or a file that ends with the MCAP end magic cannot be read to its end. (A file
    merely cut short — still being written, or its run killed — is not an error: it is read
    up to its last whole record.)"""


class ModelError(GranularError, LookupError):
    """The run has no such data: an observable it does not have, ``steps()`` or
    ``snapshots()`` of a model without per-step records (only tapping has them)."""
