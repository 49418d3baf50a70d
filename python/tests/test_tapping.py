"""Per-tap records and packing snapshots of tapping runs."""

import json

import numpy as np
import pytest

import granular

REPLICAS, TAPS = 2, 4  # RUNS["tapping"]


def test_steps(runs):
    r = granular.open(runs["tapping"])
    s = r.steps()
    # one row per replica and tap; tap 0 is the initial packing
    assert len(s) == REPLICAS * (TAPS + 1)
    assert list(s.columns[:4]) == ["point", "label", "replica", "tap"]
    for c in ("density", "global_density", "height", "coordination", "collisions",
              "connectivity_0", "stopped_by_speed"):
        assert c in s.columns and s[c].dtype == np.float64
    assert s.groupby("replica")["tap"].apply(list).tolist() == [list(range(TAPS + 1))] * 2
    assert s[["replica", "tap"]].dtypes.tolist() == [np.int64, np.int64]
    # the observables of the channel's schema, all of them
    assert set(s.columns[4:]) == set(r.observables)
    # the per-tap values average to the ensemble the binary wrote
    for obs in ("global_density", "height", "coordination"):
        e = r.ensemble(obs)
        by_tap = s.groupby("tap")[obs]
        np.testing.assert_allclose(by_tap.mean().to_numpy(), e["mean"].to_numpy(), rtol=1e-12)
        assert by_tap.count().tolist() == e["n"].tolist()


def test_snapshots(runs):
    r = granular.open(runs["tapping"])
    sn = r.snapshots()
    assert len(sn) == REPLICAS * (TAPS // 2 + 1)  # --snapshot-every 2: taps 0, 2, 4
    assert list(sn.columns[:4]) == ["point", "label", "replica", "tap"]
    assert sn["tap"].tolist() == [0, 2, 4, 0, 2, 4]
    for c in sn["centres"]:
        assert isinstance(c, np.ndarray) and c.shape == (60, 2) and c.dtype == np.float64
        assert ((c >= 0) & (c <= 1)).all()
    assert (sn["width"] == 1.0).all() and (sn["diameter"] > 0).all()


def test_tapping_without_snapshots(runs):
    r = granular.open(runs["tapping_checkpoints"])
    assert r.snapshots().empty
    s = r.steps()
    assert len(s) == 2 * 2 * (6 + 1)  # two points (xi = 2 %, 3 %), two replicas, taps 0..6
    assert s.groupby("point")["label"].first().tolist() == ["type=A xi=2%", "type=A xi=3%"]


@pytest.mark.parametrize("name", ["fractional", "rsa"])
def test_steps_of_other_models(runs, name):
    r = granular.open(runs[name])
    with pytest.raises(granular.ModelError, match="tapping"):
        r.steps()
    with pytest.raises(granular.ModelError):
        r.snapshots()


def test_units_record_of_tapping(runs):
    u = granular.open(runs["tapping"]).units()
    assert len(u) == REPLICAS and (u["realizations"] == 1).all()  # a replica is one unit
    json.dumps(u.to_dict("records"))  # plain values
