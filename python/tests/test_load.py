"""driveby.load (issue 28): a finished study folder read back, value for value.

Each test runs a shipped study with the CLI binary of this checkout (the
tables and maps are what the program wrote), then compares what load()
returns with the files read independently here: the CSVs by the csv module
(exact shortest-repr floats), the maps by numpy, the axes from the study's
own [transform] and fs, not from the program's maps.json.
"""
import csv
import json
import os
import shutil
import subprocess
import tomllib

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import driveby
from conftest import REPO


def run_study(driveby_bin, name, out, *extra):
    study = os.path.join(REPO, "studies", f"{name}.toml")
    subprocess.run([driveby_bin, "run", study, "--out", str(out), "--backend", "cpu", *extra],
                   check=True, capture_output=True)
    return study


@pytest.fixture(scope="module")
def fig03(driveby_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("fig03") / "out"
    study = run_study(driveby_bin, "fig03-span", out)
    return study, out


@pytest.fixture(scope="module")
def lab(driveby_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("lab") / "out"
    study = run_study(driveby_bin, "lab-figs12-14", out)
    return study, out


@pytest.fixture(scope="module")
def detection(driveby_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("det") / "out"
    study = run_study(driveby_bin, "detection-roughness", out, "--runs", "4")
    return study, out


def csv_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_frame_is_csv(df, path, extra=None):
    """Every cell of the DataFrame is the CSV's text read as a float (exact)
    or, in text columns, the text (true/false as booleans); empty cells are NaN."""
    header, body = csv_rows(path)
    cols = list(df.columns)
    if extra:
        assert cols[0] == extra
        cols = cols[1:]
    assert cols == header, path
    assert len(df) == len(body), path
    for j, name in enumerate(header):
        got = df[name].to_numpy()
        for i, row in enumerate(body):
            text = row[j]
            if text == "":
                assert pd.isna(got[i]), (path, name, i)
                continue
            try:
                want = float(text)
            except ValueError:
                if isinstance(got[i], (bool, np.bool_)):
                    # pandas reads the program's true/false as booleans.
                    assert text == ("true" if got[i] else "false"), (path, name, i)
                else:
                    assert str(got[i]) == text, (path, name, i)
                continue
            assert float(got[i]) == want, (path, name, i, got[i], text)


def test_load_fig03_tables_maps_and_axes(fig03):
    study, out = fig03
    r = driveby.load(out, study=study)
    with open(out / "manifest.json") as f:
        manifest = json.load(f)
    assert r.manifest == manifest
    assert r.study == "fig03-span"
    assert r.study_sha256 == manifest["study_sha256"]
    assert r.program.startswith("driveby ")
    assert r.scenarios == ["s0000", "s0001", "s0002"]
    assert isinstance(r.summary, pd.DataFrame)
    assert_frame_is_csv(r.summary, out / "summary.csv")
    assert r.montecarlo is None and r.runs is None and r.pod is None

    spec = tomllib.load(open(study, "rb"))
    f = spec["transform"]["frequencies"]
    want_hz = np.geomspace(f["min"], f["max"], f["count"])
    fs = 100.0  # the default fs of docs/studies.md; fig03 sets none
    assert "fs" not in spec.get("base", {})
    for sid in r.scenarios:
        m = r.maps(sid, "axle1")
        assert isinstance(m, xr.DataArray)
        raw = np.load(out / "scenarios" / sid / "dw-axle1.npy")
        assert m.dtype == np.float32 and m.shape == raw.shape
        np.testing.assert_array_equal(m.values, raw)
        assert m.dims == ("frequency", "time")
        np.testing.assert_allclose(m["frequency"].values, want_hz, rtol=1e-12)
        # a = cf·fs/f with morl's cf (pywt.central_frequency('morl') = 0.8125).
        np.testing.assert_allclose(m["scale"].values, 0.8125 * fs / want_hz, rtol=1e-12)
        t = np.arange(raw.shape[1]) / fs
        np.testing.assert_allclose(m["time"].values, t, rtol=0, atol=1e-12)
        np.testing.assert_allclose(m["position"].values, 2.0 * t, rtol=0, atol=1e-12)
        assert m.attrs["scenario"] == sid and m.attrs["channel"] == "axle1"
        assert m.attrs["study_sha256"] == manifest["study_sha256"]
        label = next(s["label"] for s in manifest["scenarios"] if s["id"] == sid)
        assert m.attrs["label"] == label
        assert m.attrs["swept_bridge"] == label.split("=")[1]
    # The memory map is lazy: the array is not read until asked for.
    assert isinstance(r.maps(0).variable._data, np.memmap) or \
        isinstance(np.asarray(r.maps(0).data), np.memmap)


def test_load_lab_coefficient_maps_and_a_rear_axle_position(lab):
    study, out = lab
    r = driveby.load(out)
    axes = r.map_axes(0)
    kinds = {(m["kind"], m["channel"]) for m in axes["maps"]}
    assert ("w-test", "axle1") in kinds and ("w-reference", "axle1") in kinds
    for kind in ("dw", "w-test", "w-reference"):
        m = r.maps(0, "axle1", kind=kind)
        raw = np.load(out / "scenarios" / r.scenarios[0] / f"{kind}-axle1.npy")
        np.testing.assert_array_equal(m.values, raw)
    with pytest.raises(ValueError, match="no dw map of channel 'axle9'"):
        r.maps(0, "axle9")


def test_load_monte_carlo_tables(detection):
    study, out = detection
    r = driveby.load(out, study=study)
    assert_frame_is_csv(r.summary, out / "summary.csv")
    assert_frame_is_csv(r.montecarlo, out / "montecarlo.csv")
    assert_frame_is_csv(r.pod, out / "pod.csv")
    assert_frame_is_csv(r.passes, out / "passes.csv")
    # runs: every scenario's runs.csv in order, with its id first.
    n = 0
    for sid in r.scenarios:
        part = r.runs[r.runs["id"] == sid].drop(columns="id").reset_index(drop=True)
        path = out / "scenarios" / sid / "runs.csv"
        assert_frame_is_csv(part, path)
        n += len(part)
    assert n == len(r.runs) == 4 * len(r.scenarios)
    # maps = false in this study: said so, not a missing-file error.
    with pytest.raises(ValueError, match="no maps kept"):
        r.maps(0)


def test_load_refuses_what_is_not_a_finished_study(fig03, detection, tmp_path):
    study, out = fig03
    with pytest.raises(ValueError, match="no such folder"):
        driveby.load(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no manifest.json"):
        driveby.load(tmp_path / "empty")
    # A scenario without its result.json.
    broken = tmp_path / "broken"
    shutil.copytree(out, broken)
    os.remove(broken / "scenarios" / "s0001" / "result.json")
    with pytest.raises(ValueError, match=r"s0001.result\.json: missing"):
        driveby.load(broken)
    # A listed map gone.
    gone = tmp_path / "gone"
    shutil.copytree(out, gone)
    os.remove(gone / "scenarios" / "s0002" / "dw-axle1.npy")
    with pytest.raises(ValueError, match="lists scenarios/s0002/dw-axle1.npy.*missing"):
        driveby.load(gone)
    # Another study's folder.
    other, _ = detection
    with pytest.raises(ValueError, match="holds the results of study 'fig03-span'"):
        driveby.load(out, study=other)
    # A half-committed output set.
    half = tmp_path / "half"
    shutil.copytree(out, half)
    (half / ".driveby-partial").mkdir()
    (half / ".driveby-partial" / "commit.json").write_text("{}")
    with pytest.raises(ValueError, match="half committed"):
        driveby.load(half)
    # Unknown scenario.
    with pytest.raises(ValueError, match="no scenario 's9999'"):
        driveby.load(out).maps("s9999")


def test_tables_without_pandas_are_dicts_of_columns(fig03, monkeypatch):
    """Without pandas: the tables as dicts of numpy columns, with a warning
    that says so (pandas is an optional dependency)."""
    import builtins

    from driveby import _results

    real = builtins.__import__

    def no_pandas(name, *a, **k):
        if name == "pandas" or name.startswith("pandas."):
            raise ImportError("no pandas here")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    monkeypatch.setattr(_results, "_warned_no_pandas", False)
    _, out = fig03
    with pytest.warns(UserWarning, match="pandas is not installed"):
        r = driveby.load(out)
    assert isinstance(r.summary, dict)
    header, body = csv_rows(out / "summary.csv")
    assert list(r.summary) == header
    np.testing.assert_array_equal(r.summary["peak_abs_diff"],
                                  [float(b[header.index("peak_abs_diff")]) for b in body])
