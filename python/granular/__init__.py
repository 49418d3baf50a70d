"""Read granular run files (MCAP) from Python: ensembles as pandas DataFrames.

    import granular
    r = granular.open("RUN.mcap")
    r.ensemble("density")          # long DataFrame: point, parameters, time, mean, sem, n

Pure Python over the official ``mcap`` reader; the run file's messages are plain JSON.
"""

from .errors import CorruptRunError, GranularError, ModelError, NotARunError
from .run import Run, open

__version__ = "0.1.0"

__all__ = ["CorruptRunError", "GranularError", "ModelError", "NotARunError", "Run", "open"]
