"""Finished run files of every model, against what `granular inspect --json` reads."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import granular
from conftest import RUNS, same


@pytest.mark.parametrize("name", RUNS)
def test_inspect_document_is_the_binarys(runs, inspected, name):
    """Every field of `inspect --json`, every float bit for bit."""
    r = granular.open(runs[name])
    same(r.inspect(), inspected[name])
    assert r.complete and r.state == "finished" and not r.partial
    assert r.units_committed == inspected[name]["units"]
    assert r.checkpoints == inspected[name]["checkpoints"]


@pytest.mark.parametrize("name", RUNS)
def test_ensemble_equals_inspect_exactly(runs, inspected, name):
    """`.ensemble()` holds the same floats and counts as inspect, for every point and
    observable, NaN where inspect says null."""
    r = granular.open(runs[name])
    doc = inspected[name]
    assert sorted(r.observables) == sorted({p["observable"] for p in doc["points"]})
    assert set(r.observables) and len(doc["points"]) > 0
    for series in doc["points"]:
        df = r.ensemble(series["observable"])
        assert list(df.columns[:2]) == ["point", "label"]
        assert list(df.columns[-4:]) == ["time", "mean", "sem", "n"]
        assert df.attrs["axis_name"] == series["axis_name"]
        rows = df[df["point"] == series["point"]]
        assert (rows["label"] == series["label"]).all()
        for col, key in (("time", "axis"), ("mean", "mean"), ("sem", "sem")):
            got = [None if math.isnan(x) else x for x in rows[col].tolist()]
            same(got, series[key], f"{name} p{series['point']} {series['observable']} {col}")
        assert rows["n"].tolist() == series["n"]
        assert rows["n"].dtype == np.int64


def test_config_meta_and_metadata(runs, inspected):
    r = granular.open(runs["fractional"])
    same(r.config, inspected["fractional"]["config"])
    assert r.config["plan"]["points"][1]["model"]["fractional"]["gamma"] == 1.5
    assert r.meta["master_seed"] == "1" and r.meta["run_id"]
    assert "command_line" in r.meta and "config" not in r.meta
    assert "timing" in r.metadata and "batch_means" not in r.metadata
    assert r.model == "fractional" and r.target is None
    assert "fractional" in repr(r) and "finished" in repr(r)


def test_points_and_parameters(runs):
    r = granular.open(runs["fractional"])
    p = r.points
    assert p["point"].tolist() == [0, 1]
    assert p["label"].tolist() == ["gamma=1", "gamma=3/2"]
    assert p["gamma"].tolist() == [1.0, 1.5]
    assert (p["realizations"] == 40).all() and (p["bins"] == 20).all()
    assert "gamma" in r.parameters and "t_max" in r.parameters
    assert "objects" not in r.parameters and "label" not in r.parameters
    df = r.ensemble("density")
    assert len(df) == 2 * 20
    assert df.groupby("point")["gamma"].first().tolist() == [1.0, 1.5]

    t = granular.open(runs["tapping"]).points
    assert t.loc[0, "mu"] == 0.4 and t.loc[0, "disks"] == 60 and t.loc[0, "taps"] == 4
    assert granular.open(runs["tapping_checkpoints"]).parameters == ["xi"]


def test_rsa_axes_and_nan(runs, inspected):
    r = granular.open(runs["rsa"])
    assert r.parameters == ["protocol"]
    assert r.ensemble("coverage").attrs["axis_name"] == "t"
    th = r.ensemble("t_theta")
    assert th.attrs["axis_name"] == "theta"
    assert th["sem"].isna().any() and (th.loc[th["n"] < 2, "sem"].isna()).all()
    assert (th["protocol"].unique() == ["const:0.01", "density"]).all()
    assert any(x is None for p in inspected["rsa"]["points"] for x in p["sem"])


def test_unknown_observable(runs):
    r = granular.open(runs["rsa"])
    with pytest.raises(granular.ModelError, match="no ensemble of 'nope'"):
        r.ensemble("nope")
    with pytest.raises(LookupError):
        r.ensemble("density")


def test_units(runs, inspected):
    r = granular.open(runs["fractional"])
    u = r.units()
    assert len(u) == inspected["fractional"]["units"]
    assert list(u.columns) == ["unit", "point", "label", "first_realization", "realizations",
                               "worker", "lease", "wall_ns", "digests"]
    assert u.groupby("point")["realizations"].sum().tolist() == [40, 40]
    assert all(len(d) == n for d, n in zip(u["digests"], u["realizations"]))
    assert all(len(h) == 16 for d in u["digests"] for h in d)


def test_target(runs, inspected):
    r = granular.open(runs["target"])
    assert r.target == inspected["target"]["target"]
    assert [t["point"] for t in r.target] == [0, 1]


def test_xarray(runs):
    xr = pytest.importorskip("xarray")
    r = granular.open(runs["tapping_checkpoints"])
    ds = r.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds.sizes == {"point": 2, "time": 7}  # taps 0..6, the same for both points
    assert ds.attrs["axis_name"] == "tap" and ds["time"].attrs["axis_name"] == "tap"
    df = r.ensemble("height")
    np.testing.assert_array_equal(ds["height"].values.ravel(), df["mean"].to_numpy())
    np.testing.assert_array_equal(ds["height_sem"].values.ravel(), df["sem"].to_numpy())
    np.testing.assert_array_equal(ds["height_n"].values.ravel(), df["n"].to_numpy())
    assert ds["xi"].values.tolist() == [0.02, 0.03]

    # fractional points have bins of their own: dims point × bin, time a 2-d coordinate
    f = granular.open(runs["fractional"]).to_xarray()
    assert f.sizes == {"point": 2, "bin": 20} and f["time"].dims == ("point", "bin")
    np.testing.assert_array_equal(f["time"].values.ravel(),
                                  granular.open(runs["fractional"]).ensemble("density")["time"])
    # RSA: t by default, theta on request
    r = granular.open(runs["rsa"])
    assert "coverage" in r.to_xarray() and "t_theta" not in r.to_xarray()
    assert "t_theta_sem" in r.to_xarray("theta")


def test_cli_json_and_table(runs, inspected, tmp_path):
    """`python -m granular` supersedes scripts/read_run.py (its --json and its table)."""
    out = subprocess.run([sys.executable, "-m", "granular", str(runs["rsa"]), "--json"],
                         check=True, capture_output=True, text=True).stdout
    same(json.loads(out), inspected["rsa"])
    out = subprocess.run([sys.executable, "-m", "granular", str(runs["rsa"])],
                         check=True, capture_output=True, text=True).stdout
    assert "config:" in out and "point 1 (protocol=density)  t_theta  vs theta" in out
    (tmp_path / "notes.txt").write_text("not a run\n")
    bad = subprocess.run([sys.executable, "-m", "granular", str(tmp_path / "notes.txt")],
                         check=False, capture_output=True, text=True)
    assert bad.returncode == 2 and "not an MCAP file" in bad.stderr


def test_files_describe_themselves(runs):
    """Units and long names per observable, bin edges, plain parameters, an ISO start time
    (issue 30, item 2): in the file, readable without this package's knowledge."""
    r = granular.open(runs["fractional"])
    df = r.ensemble("density")
    assert df.attrs["units"] == "1" and "density" in df.attrs["long_name"]
    params = r.metadata["parameters"]
    labels = list(r.points["label"])
    assert [params[f"p{i}/label"] for i in range(len(labels))] == labels
    assert float(params["p0/fractional.omega"]) == r.config["plan"]["points"][0]["model"]["fractional"]["omega"]
    assert r.meta["started_utc"].endswith("Z") and r.meta["started_utc"][4] == "-"
    import json
    described = json.loads(r._scan.metadata["observables"]["p0/density"])
    edges, centres = described["edges"], described["axis"]
    assert len(edges) == len(centres) + 1
    assert all(a < c < b for a, c, b in zip(edges, centres, edges[1:]))
    t = granular.open(runs["tapping"])
    assert t.ensemble("height").attrs["units"] == "W"
