"""A run file opened: :class:`Run`."""

import builtins
import json
import math
import os

import numpy as np
import pandas as pd

from ._scan import loads, scan
from .errors import CorruptRunError, ModelError

# Metadata records that `granular inspect --json` leaves out of its `metadata`.
_HIDDEN_METADATA = ("run", "batch_means", "observables")
# How a model's per-step records name their realization and step.
_STEP_NAMES = {"tapping": ("replica", "tap")}
_ENSEMBLE_COLUMNS = ("time", "mean", "sem", "n")


def _num(x):
    """A JSON number or null as a float (null: NaN)."""
    return math.nan if x is None else float(x)


def _lock_holder(path):
    """The pid of the process holding the run file's lock (``RUN.mcap.lock``; 0 if it has not
    written its pid yet), or None if nobody does: decided by the lock itself, as the binary
    does (``runfile/src/lock.rs``) — a shared lock tried and dropped at once."""
    try:
        import fcntl
    except ImportError:  # no flock (Windows): a lock cannot be asked
        return None
    try:
        f = builtins.open(os.fspath(path) + ".lock", "rb")
    except OSError:
        return None
    with f:
        try:
            fcntl.flock(f, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            text = f.read().decode(errors="replace").strip()
            return int(text) if text.isdigit() else 0
        fcntl.flock(f, fcntl.LOCK_UN)
        return None


def _stats(n, s, ss):
    """(mean, sem) in quanta of a bin's exact sums — n values, Σq = s, Σq² = ss — with the
    binary's floating-point steps (``runfile/src/domain/accumulate.rs``), so the floats
    are the same bit for bit."""
    if n == 0:
        return math.nan, math.nan
    q, r = divmod(abs(s), n)
    mean = float(q) + float(r) / float(n)
    if s < 0:
        mean = -mean
    if n < 2:
        return mean, math.nan
    num = n * ss - s * s
    wide = float(num >> 128) * 2.0 ** 128 + float(num & ((1 << 128) - 1))
    return mean, math.sqrt(wide / (float(n) * float(n) * float(n - 1)))


def _plain(x):
    """A float as the JSON document has it: a non-finite one is None (null)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _flatten(d, prefix=""):
    """A nested dict as {dotted.key: leaf}."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _same(values):
    """Whether all values are equal (JSON-equal, NaN and None alike)."""
    keys = {json.dumps(None if isinstance(v, float) and math.isnan(v) else v, sort_keys=True,
                       default=str) for v in values}
    return len(keys) <= 1


class Run:
    """A granular run file, read once when opened (see :func:`granular.open`).

    Attributes
    ----------
    path : str
        The file.
    config : dict
        The run's validated config (the ``run`` metadata record's ``config``).
    meta : dict
        The other fields of the ``run`` record, as stored (strings): ``master_seed``,
        ``program_version``, ``protocol_version``, ``run_id``, ``started``, ``command_line``.
    metadata : dict
        Every other metadata record by name (``timing``, ``resume``, ``merge``, ``fits``, …),
        except ``batch_means``: ``{name: {field: str}}``, as ``granular inspect --json``.
    complete : bool
        Whether the file was finished (False: still being written, or its run was killed).
    """

    def __init__(self, path):
        s = scan(path)
        self._scan = s
        self.path = s.path
        run = s.metadata["run"]
        if "config" not in run:
            raise CorruptRunError(f"{self.path}: `run` metadata lacks `config`")
        self.config = loads(run["config"], "`run` metadata `config`", self.path)
        self.meta = {k: v for k, v in run.items() if k != "config"}
        self.metadata = {k: v for k, v in s.metadata.items() if k not in _HIDDEN_METADATA}
        self.complete = s.complete
        self.finished = s.complete and s.counts.get("/sums", 0) > 0
        self.holder = None if self.finished else _lock_holder(self.path)
        try:
            self._plan_points = list(self.config["plan"]["points"])
        except (KeyError, TypeError) as e:
            raise CorruptRunError(f"{self.path}: the run config holds no plan points") from e
        self._units = [loads(m.data, "unit message", self.path)
                       for m in self._topic_messages("/units")]
        self._series = self._read_series() if self.finished else self._committed_series()
        self._target = [loads(m.data, "target message", self.path)
                        for m in self._topic_messages("/target")]
        self._points_df = None

    # -- what the file is ------------------------------------------------------------------

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def __repr__(self):
        n = len(self._plan_points)
        return (f"<granular.Run {os.path.basename(self.path)!r}: {self.model}, {n} point"
                f"{'s' if n != 1 else ''}, {len(self.observables)} observables, {self.state}>")

    @property
    def state(self):
        """``"finished"`` (the file ends with its results), ``"running"`` (not finished, and
        a run, resume or merge holds its lock: it is being written) or ``"interrupted"`` (not
        finished and nothing writes it: stopped or killed; ``granular resume`` continues it):
        what ``granular inspect --json`` says in ``state``, by the same rule
        (``runfile/src/state.rs``)."""
        if self.finished:
            return "finished"
        return "running" if self.holder is not None else "interrupted"

    @property
    def partial(self):
        """Whether the ensembles are those of the committed units of a run not finished
        (``inspect --json``'s ``partial``)."""
        return not self.finished

    @property
    def model(self):
        """The model's name (``fractional``, ``rsa``, ``tapping``); several are joined with
        ``+`` if the points differ."""
        names = []
        for p in self._plan_points:
            for name in p.get("model", {}):
                if name not in names:
                    names.append(name)
        return "+".join(names)

    @property
    def units_committed(self):
        """Work units committed (``granular inspect --json``'s ``units``)."""
        return len(self._units)

    @property
    def checkpoints(self):
        """Checkpoints of realizations in progress in the file (``inspect``'s
        ``checkpoints``)."""
        return self._scan.counts.get("/checkpoint", 0)

    @property
    def target(self):
        """Where each point of a ``--target-sem`` run stopped (one dict per point), or None
        for other runs and for a target run not yet ended."""
        return [dict(t) for t in self._target] or None

    # -- parameter points ------------------------------------------------------------------

    @property
    def points(self):
        """One row per parameter point: ``point``, ``label``, ``model``, ``realizations``,
        the bins (``bins``, ``t_min``, ``t_max``; absent for tapping), and every model
        parameter (nested ones by their own name, or dotted where that is ambiguous)."""
        if self._points_df is None:
            rows = []
            for i, p in enumerate(self._plan_points):
                model = p.get("model") or {}
                name, params = next(iter(model.items())) if len(model) == 1 else (None, {})
                row = {"point": i, "label": p.get("label"), "model": name,
                       "realizations": p.get("realizations")}
                bins = p.get("bins")
                if isinstance(bins, dict):
                    row.update(bins=bins.get("count"), t_min=bins.get("t_min"),
                               t_max=bins.get("t_max"))
                row["checkpoint_every"] = p.get("checkpoint_every")
                row.update(_flatten(params) if isinstance(params, dict) else {})
                rows.append(row)
            df = pd.DataFrame(rows)
            # a key that is null in some points and an object in others: keep the object's
            # fields only
            df = df.drop(columns=[c for c in df.columns
                                  if df[c].isna().all()
                                  and any(o.startswith(c + ".") for o in df.columns)])
            leaves = [c.rsplit(".", 1)[-1] for c in df.columns]
            df.columns = [leaf if leaves.count(leaf) == 1 else c
                          for c, leaf in zip(df.columns, leaves)]
            self._points_df = df
        return self._points_df.copy()

    @property
    def parameters(self):
        """The columns of :attr:`points` that vary from point to point (those
        :meth:`ensemble` adds)."""
        df = self.points
        return [c for c in df.columns
                if c not in ("point", "label") and not _same(df[c].tolist())]

    # -- ensembles -------------------------------------------------------------------------

    def _topic_messages(self, topic):
        s = self._scan
        for cid, msgs in s.messages.items():
            if s.channels[cid].topic == topic:
                yield from msgs

    def _read_series(self):
        s = self._scan
        series = []
        for cid, msgs in s.messages.items():
            ch = s.channels[cid]
            if not ch.topic.startswith("/ensemble/"):
                continue
            md = ch.metadata
            try:
                point, label = int(md["point"]), md["label"]
                observable, axis_name = md["observable"], md["axis_name"]
            except (KeyError, ValueError) as e:
                raise CorruptRunError(f"{self.path}: channel {ch.topic} lacks {e}") from e
            bins = [loads(m.data, "ensemble message", self.path) for m in msgs]
            try:
                series.append({
                    "point": point, "label": label, "observable": observable,
                    "axis_name": axis_name,
                    "axis": np.array([_num(b[axis_name]) for b in bins], dtype=np.float64),
                    "mean": np.array([_num(b["mean"]) for b in bins], dtype=np.float64),
                    "sem": np.array([_num(b["sem"]) for b in bins], dtype=np.float64),
                    "n": np.array([int(b["n"]) for b in bins], dtype=np.int64),
                    "attrs": {k: md[k] for k in ("units", "long_name") if k in md},
                })
            except (KeyError, TypeError, ValueError) as e:
                raise CorruptRunError(f"{self.path}: ensemble message lacks fields") from e
        series.sort(key=lambda x: (x["point"], x["observable"]))  # stable, as inspect
        return series

    def _committed_series(self):
        """The curves of the committed units of a run not finished: per point and observable
        the sum of their exact sums (``/unit_sums`` of units also in ``/units``), turned into
        physical values with the ``observables`` metadata record, as the binary does
        (``runfile/src/view.rs``). Empty for a file without that record (older
        versions) or without committed units."""
        described = self._scan.metadata.get("observables")
        if not described:
            return []
        obs = {}  # (point, index) -> (name, description)
        for key, text in described.items():
            point, name = key.split("/", 1)
            d = loads(text, f"`observables` metadata `{key}`", self.path)
            obs[(int(point[1:]), int(d["index"]))] = (name, d)
        units = {(u["point"], u["first_realization"], u["realizations"]) for u in self._units}
        sums = {k: ([0] * len(d["axis"]), [0] * len(d["axis"]), [0] * len(d["axis"]))
                for k, (_, d) in obs.items()}
        for m in self._topic_messages("/unit_sums"):
            u = loads(m.data, "unit sums message", self.path)
            if (u["point"], u["first_realization"], u["realizations"]) not in units:
                continue
            parts = [(o, b) for o, batches in enumerate(u["sums"]) for b in batches if b]
            if any((u["point"], o) not in sums or len(b["n"]) != len(sums[(u["point"], o)][0])
                   for o, b in parts):
                continue  # sums of another shape: skipped, as the binary does
            for o, b in parts:
                n, s, ss = sums[(u["point"], o)]
                for i in range(len(n)):
                    n[i] += int(b["n"][i])
                    s[i] += int(b["sum"][i])
                    ss[i] += int(b["sum_sq"][i])
        labels = {i: p.get("label", "") for i, p in enumerate(self._plan_points)}
        series = []
        for (point, index), (name, d) in sorted(obs.items()):
            n, s, ss = sums[(point, index)]
            if not any(n):
                continue
            st = [_stats(*b) for b in zip(n, s, ss)]
            quantum, offset = float(d["quantum"]), float(d["offset"])
            series.append({
                "point": point, "label": labels.get(point, ""), "observable": name,
                "axis_name": d["axis_name"], "index": index,
                "axis": np.array([_num(x) for x in d["axis"]], dtype=np.float64),
                "mean": np.array([offset + quantum * m for m, _ in st], dtype=np.float64),
                "sem": np.array([e * abs(quantum) for _, e in st], dtype=np.float64),
                "n": np.array(n, dtype=np.int64),
                "attrs": {},
            })
        series.sort(key=lambda x: (x["point"], x["observable"]))  # stable, as inspect
        return series

    @property
    def observables(self):
        """The observables with an ensemble in the file, in the model's order (for a run not
        finished, those its committed units have values of)."""
        if self.partial:
            seen = sorted({(x["index"], x["observable"]) for x in self._series})
            return list(dict.fromkeys(name for _, name in seen))
        s = self._scan
        names = []
        for cid in s.messages:
            ch = s.channels[cid]
            if ch.topic.startswith("/ensemble/") and ch.metadata.get("observable") not in names:
                names.append(ch.metadata.get("observable"))
        return names

    def _param_columns(self):
        points = self.points.set_index("point")
        return [c for c in self.parameters if c not in _ENSEMBLE_COLUMNS], points

    def ensemble(self, observable):
        """The ensemble of `observable` as a long DataFrame: one row per point and bin, with
        columns ``point``, ``label``, the parameters that vary (:attr:`parameters`),
        ``time`` (the bin's position), ``mean``, ``sem`` (NaN where n < 2) and ``n``
        (realizations in the bin). ``df.attrs["axis_name"]`` is the file's name of the axis:
        ``t`` (time), ``theta`` (coverage, RSA's ``t_theta``) or ``tap``."""
        series = [x for x in self._series if x["observable"] == observable]
        if not series:
            why = "" if self.finished else \
                f" (the run is {self.state}: its committed units hold no value of it yet)"
            raise ModelError(f"{self.path}: no ensemble of {observable!r}{why}; "
                             f"it has {self.observables}")
        params, points = self._param_columns()
        frames = []
        for x in series:
            df = pd.DataFrame({"point": np.full(len(x["axis"]), x["point"], dtype=np.int64),
                               "label": x["label"]})
            for c in params:
                df[c] = points.at[x["point"], c] if x["point"] in points.index else None
            df["time"], df["mean"], df["sem"], df["n"] = x["axis"], x["mean"], x["sem"], x["n"]
            frames.append(df)
        df = pd.concat(frames, ignore_index=True)
        df.attrs["axis_name"] = series[0]["axis_name"]
        df.attrs["observable"] = observable
        df.attrs.update(series[0]["attrs"])
        return df

    def to_xarray(self, axis=None):
        """The ensembles as an ``xarray.Dataset`` (needs ``xarray``): per observable on the
        axis `axis` (default: the first observable's, e.g. ``t``; RSA's ``t_theta`` is on
        ``theta``) three variables, ``<obs>`` (mean), ``<obs>_sem`` and ``<obs>_n``, over the
        dims ``point`` × ``time``. When the points' bins differ (e.g. fractional points of
        their own ``t_max``) the second dim is ``bin`` and ``time`` a (point, bin)
        coordinate. ``label`` and the varying parameters are ``point`` coordinates."""
        try:
            import xarray as xr
        except ImportError as e:
            raise ImportError("Run.to_xarray() needs xarray: pip install xarray") from e

        if not self._series:
            raise ModelError(f"{self.path}: no ensembles in the file"
                             + ("" if self.finished else f" (the run is {self.state})"))
        axis = axis or self._series_in_model_order()[0]["axis_name"]
        series = [x for x in self._series_in_model_order() if x["axis_name"] == axis]
        if not series:
            raise ModelError(f"{self.path}: no ensemble on the axis {axis!r}")
        points = self.points
        npts = len(points)
        nbins = max(len(x["axis"]) for x in series)
        axes = {}
        for x in series:
            axes.setdefault(x["point"], x["axis"])
        first = next(iter(axes.values()))
        common = len(axes) == npts and all(
            len(a) == len(first) and np.array_equal(a, first, equal_nan=True)
            for a in axes.values())
        dims = ("point", "time") if common else ("point", "bin")
        data = {}
        for obs in dict.fromkeys(x["observable"] for x in series):
            mean = np.full((npts, nbins), np.nan)
            sem = np.full((npts, nbins), np.nan)
            n = np.zeros((npts, nbins), dtype=np.int64)
            attrs = {}
            for x in series:
                if x["observable"] == obs and x["point"] < npts:
                    k = len(x["axis"])
                    mean[x["point"], :k], sem[x["point"], :k] = x["mean"], x["sem"]
                    n[x["point"], :k] = x["n"]
                    attrs = attrs or dict(x["attrs"])
            data[obs] = (dims, mean, attrs)
            data[f"{obs}_sem"] = (dims, sem, {k: v for k, v in attrs.items() if k == "units"})
            data[f"{obs}_n"] = (dims, n)
        coords = {"point": points["point"].to_numpy(),
                  "label": ("point", points["label"].astype(str).to_numpy())}
        for c in self.parameters:
            if c not in data and c not in coords:
                coords[c] = ("point", points[c].to_numpy())
        taxis = {"long_name": axis, "axis_name": axis}
        if common:
            coords["time"] = ("time", first, taxis)
        else:
            t = np.full((npts, nbins), np.nan)
            for p, a in axes.items():
                if p < npts:
                    t[p, : len(a)] = a
            coords["time"] = (("point", "bin"), t, taxis)
        attrs = {"axis_name": axis, "model": self.model, "state": self.state,
                 "run_id": self.meta.get("run_id", ""), "config": json.dumps(self.config)}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def _series_in_model_order(self):
        order = {o: i for i, o in enumerate(self.observables)}
        return sorted(self._series, key=lambda x: (order.get(x["observable"], 0), x["point"]))

    # -- per-step records (tapping) --------------------------------------------------------

    def _record_channels(self, kind):
        s = self._scan
        return [cid for cid in s.messages if s.channels[cid].metadata.get("record_kind") == kind]

    def _require_records(self, kind, method):
        chans = self._record_channels(kind)
        if not chans and "tapping" not in self.model.split("+"):
            raise ModelError(f"{self.path}: a {self.model} run has no per-step records: "
                             f"{method}() is for tapping runs")
        return chans

    def _point_of(self, cid):
        md = self._scan.channels[cid].metadata
        try:
            return int(md["point"]), md.get("label")
        except (KeyError, ValueError) as e:
            raise CorruptRunError(f"{self.path}: channel {self._scan.channels[cid].topic} "
                                  "lacks a numeric `point`") from e

    def _names(self, cid):
        topic = self._scan.channels[cid].topic
        model = topic.split("/")[1] if topic.count("/") >= 3 else ""
        return _STEP_NAMES.get(model, ("realization", "step"))

    def steps(self):
        """The per-tap records of a tapping run (channels ``/tapping/p<point>/step``): one
        row per point, replica and tap (tap 0 is the initial packing), with columns
        ``point``, ``label``, ``replica``, ``tap`` and every per-tap observable (NaN where
        not finite), sorted by (point, replica, tap). Raises :class:`ModelError` for other
        models."""
        rows, fields = [], []
        real, step = "replica", "tap"
        for cid in self._require_records("step", "steps"):
            point, label = self._point_of(cid)
            real, step = self._names(cid)
            schema = self._scan.schemas.get(self._scan.channels[cid].schema_id)
            try:
                props = list(json.loads(schema.data).get("properties", {})) if schema else []
            except ValueError:
                props = []
            fields += [p for p in props if p not in ("realization", "step") and p not in fields]
            for m in self._scan.messages[cid]:
                v = loads(m.data, "step record", self.path)
                row = {"point": point, "label": label,
                       real: v.pop("realization", None), step: v.pop("step", m.log_time)}
                row.update(v)
                rows.append(row)
        df = pd.DataFrame(rows, columns=None if rows else ["point", "label", real, step])
        for c in df.columns[4:]:
            df[c] = df[c].astype(np.float64)
        for c in fields:
            if c not in df.columns:
                df[c] = pd.Series(dtype=np.float64)
        return self._sorted(df, ["point", real, step])

    def snapshots(self):
        """The packing snapshots of a tapping run (``--snapshot-every K``; channels
        ``/tapping/p<point>/snapshot``): one row per point, replica and tap, with
        ``centres`` an (N, 2) float array of the disk centres, ``diameter``, ``width`` and
        any other field the model stores. Empty for a run without snapshots; raises
        :class:`ModelError` for models other than tapping."""
        rows, real = [], "replica"
        for cid in self._require_records("snapshot", "snapshots"):
            point, label = self._point_of(cid)
            real, _ = self._names(cid)
            for m in self._scan.messages[cid]:
                v = loads(m.data, "snapshot record", self.path)
                row = {"point": point, "label": label, real: v.pop("realization", None),
                       "tap": v.pop("tap", m.log_time)}
                if "centres" in v:
                    row["centres"] = np.asarray(v.pop("centres"), dtype=np.float64).reshape(-1, 2)
                row.update(v)
                rows.append(row)
        if not rows:
            return pd.DataFrame(columns=["point", "label", real, "tap", "centres",
                                         "diameter", "width"])
        return self._sorted(pd.DataFrame(rows), ["point", real, "tap"])

    @staticmethod
    def _sorted(df, keys):
        if len(df):
            df = df.sort_values(keys, kind="stable").reset_index(drop=True)
        for k in keys:
            if k in df.columns and len(df):
                df[k] = df[k].astype(np.int64)
        return df

    # -- work units ------------------------------------------------------------------------

    def units(self):
        """The committed work units (``/units``), in commit order: ``unit``, ``point``,
        ``label``, ``first_realization``, ``realizations``, ``worker``, ``lease``,
        ``wall_ns`` and ``digests`` (one 16-hex-digit string per realization)."""
        cols = ["unit", "point", "label", "first_realization", "realizations", "worker",
                "lease", "wall_ns", "digests"]
        df = pd.DataFrame(self._units, columns=None if self._units else cols)
        return df

    # -- the inspect document --------------------------------------------------------------

    def inspect(self):
        """The document ``granular inspect --json`` prints for this file, as plain Python
        (non-finite floats as None): ``checkpoints``, ``complete``, ``config``, ``metadata``,
        ``points`` (one entry per ensemble series: ``axis``, ``axis_name``, ``label``,
        ``mean``, ``n``, ``observable``, ``point``, ``sem``), ``target`` (target runs only)
        and ``units``."""
        doc = {
            "checkpoints": self.checkpoints,
            "complete": self.complete,
            "config": self.config,
            "metadata": {k: dict(v) for k, v in sorted(self.metadata.items())},
            "partial": self.partial,
            "points": [
                {"axis": [_plain(v) for v in x["axis"]], "axis_name": x["axis_name"],
                 "label": x["label"], "mean": [_plain(v) for v in x["mean"]],
                 "n": [int(v) for v in x["n"]], "observable": x["observable"],
                 "point": x["point"], "sem": [_plain(v) for v in x["sem"]]}
                for x in self._series
            ],
        }
        doc["state"] = self.state
        if self._target:
            doc["target"] = self.target
        doc["units"] = self.units_committed
        return doc


def open(path):
    """Opens the granular run file (MCAP) at `path` and reads it: a finished file, or one
    still being written or cut short (read up to its last whole record; ``run.state`` is
    then ``"incomplete"``). Raises :class:`NotARunError` for a file that is not a run file,
    :class:`CorruptRunError` for a damaged one, ``FileNotFoundError`` if there is none."""
    return Run(path)

