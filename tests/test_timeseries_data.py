"""The time series as data: names and units in the file, xarray and pandas views (issue 24)."""

import json

import numpy as np
import pytest
from _support import with_sim

from yieldgrasp.exceptions import OutputError
from yieldgrasp.plan import make_plan
from yieldgrasp.rollout import run_rollout
from yieldgrasp.scenario import load_scenario
from yieldgrasp.timeseries import DIMS, KEYS, Timeseries, load_timeseries, timeseries_from_mapping


@pytest.fixture(scope="module")
def ts():
    scn = with_sim(load_scenario("paper-elastic"), ramp_s=0.3, hold_s=0.1, max_hold_s=0.1)
    return run_rollout(make_plan(scn)).timeseries


def test_a_rollout_names_its_contacts_and_joints(ts):
    assert ts.contact_names == ("c1", "c2", "c3") and ts.joint_names == ("joint1", "joint2", "joint3")
    assert list(np.unique(ts.phase_names)) == ["close", "hold", "ramp"]


def test_to_xarray_has_every_key_with_its_dims_units_and_labels(ts):
    ds = ts.to_xarray()
    assert set(ds.data_vars) == set(KEYS) - {"time_s"}
    assert np.array_equal(ds["time"].values, ts.time_s) and ds["time"].attrs["units"] == "s"
    for key, dims in DIMS.items():
        if key == "time_s":
            continue
        assert ds[key].dims == dims and ds[key].attrs["units"] == KEYS[key]["unit"]
        assert np.array_equal(ds[key].values, ts[key], equal_nan=True)
    f = ds["contact_force_n"].sel(contact="c2", contact_component="normal")
    assert np.array_equal(f.values, ts.contact_force_n[:, 1, 0])
    assert list(ds["wrench_component"].values) == ["fx", "fy", "fz", "mx", "my", "mz"]
    assert ds["joint_angle_rad"].sel(joint="joint2").values[-1] == ts.joint_angle_rad[-1, 1]


def test_to_dataframe_is_one_row_per_sample_with_units(ts):
    df = ts.to_dataframe()
    assert df.index.name == "time_s" and np.array_equal(df.index.values, ts.time_s)
    width = sum(int(np.prod(ts[k].shape[1:])) for k in KEYS if k != "time_s")
    assert df.shape == (ts.samples, width + 1)  # + phase_name
    assert np.array_equal(df["contact_force_n[c3,tangent1]"].values, ts.contact_force_n[:, 2, 1])
    assert np.array_equal(df["tip_twist_rad"].values, ts.tip_twist_rad)
    assert df.attrs["units"]["contact_force_n[c3,tangent1]"] == "N" and df.attrs["units"]["tip_twist_rad"] == "rad"
    assert set(df["phase_name"]) == {"close", "ramp", "hold"}


def test_the_file_keeps_names_and_units_and_old_files_still_load(ts, tmp_path):
    path = ts.save(tmp_path / "timeseries.npz")
    back = load_timeseries(path)
    assert back == ts and back.contact_names == ts.contact_names and back.joint_names == ts.joint_names
    with np.load(path) as z:  # a reader without yieldgrasp has them too
        assert json.loads(str(z["units"]))["root_moment_n_m"] == "N*m"
        assert list(z["contact_names"]) == ["c1", "c2", "c3"]
    old = timeseries_from_mapping({k: ts[k] for k in KEYS})  # a file of before: no names
    assert old.contact_names == () and old.labels("contact") == ["c1", "c2", "c3"]
    assert old.labels("joint") == ["q1", "q2", "q3"]


def test_names_must_match_the_columns(ts):
    with pytest.raises(OutputError, match="contact_names has 2 names for 3 columns of contact_force_n"):
        Timeseries(**{k: ts[k] for k in KEYS}, contact_names=("a", "b"))


def test_without_the_data_libraries_the_error_says_what_to_install(ts, monkeypatch):
    import importlib

    real = importlib.import_module

    def no_data(name, *a, **k):
        if name in ("xarray", "pandas"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(importlib, "import_module", no_data)
    with pytest.raises(OutputError, match=r"to_xarray: xarray is not installed; pip install -e '\.\[data\]'"):
        ts.to_xarray()
    with pytest.raises(OutputError, match="to_dataframe: pandas is not installed"):
        ts.to_dataframe()
