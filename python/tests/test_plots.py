"""The plot helpers (issue 28): each returns the Axes it drew, with the
artists it promises, drawn from the files a shipped study wrote (checked
here against those files and closed forms, not against the helpers)."""
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import QuadMesh  # noqa: E402
from matplotlib.container import ErrorbarContainer  # noqa: E402
from scipy import stats  # noqa: E402  (a dependency of statsmodels)

import driveby  # noqa: E402
from test_load import csv_rows, run_study  # noqa: E402


@pytest.fixture(scope="module")
def fig03(driveby_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("pfig03") / "out"
    run_study(driveby_bin, "fig03-span", out)
    return driveby.load(out)


@pytest.fixture(scope="module")
def pod(driveby_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("ppod") / "out"
    run_study(driveby_bin, "pod-roughness", out, "--runs", "4")
    return driveby.load(out)


@pytest.mark.parametrize("x", ["time", "position"])
def test_plot_map_marks_the_damaged_element(fig03, x):
    ax = driveby.plot_map(fig03, "s0001", "axle1", x=x)
    meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
    assert len(meshes) == 1
    raw = np.load(os.path.join(fig03.path, "scenarios", "s0001", "dw-axle1.npy"))
    np.testing.assert_array_equal(np.asarray(meshes[0].get_array()).ravel(),
                                  np.abs(raw).ravel())
    with open(os.path.join(fig03.path, "scenarios", "s0001", "result.json")) as f:
        element = json.load(f)["element_m"]
    # fig03: 2 m/s, axle 1 is the front axle (offset 0).
    want = element if x == "position" else [e / 2.0 for e in element]
    got = sorted(line.get_xdata()[0] for line in ax.lines)
    np.testing.assert_allclose(got, want, rtol=1e-12)
    assert ax.get_yscale() == "log"
    plt.close(ax.figure)


def test_plot_detection_draws_auc_with_intervals_per_channel(pod):
    ax = driveby.plot_detection(pod, "s0005", "band_peak_abs_diff")
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    header, body = csv_rows(os.path.join(pod.path, "montecarlo.csv"))
    col = {n: i for i, n in enumerate(header)}
    rows = [r for r in body if r[col["id"]] == "s0005"
            and r[col["indicator"]] == "band_peak_abs_diff"]
    channels = list(dict.fromkeys(r[col["channel"]] for r in rows))
    assert len(bars) == len(channels) == 2
    for bar, ch in zip(bars, channels):
        mine = sorted((int(r[col["passes"]]), float(r[col["auc"]])) for r in rows
                      if r[col["channel"]] == ch)
        line = bar.lines[0]
        assert list(line.get_xdata()) == [k for k, _ in mine]
        assert list(line.get_ydata()) == [a for _, a in mine]
    plt.close(ax.figure)


def test_plot_pod_draws_each_fitted_model_and_says_why_not(pod, driveby_bin, tmp_path):
    ax = driveby.plot_pod(pod, "axle1", "band_peak_abs_diff", 16)
    header, body = csv_rows(os.path.join(pod.path, "pod.csv"))
    col = {n: i for i, n in enumerate(header)}
    fits = [r for r in body if r[col["channel"]] == "axle1"
            and r[col["indicator"]] == "band_peak_abs_diff" and r[col["passes"]] == "16"
            and r[col["mu"]] != ""]
    curves = {line.get_label(): line for line in ax.lines if not line.get_label().startswith("_")}
    assert set(curves) == {r[col["method"]] for r in fits}
    for r in fits:
        line = curves[r[col["method"]]]
        a, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        z = (np.log(a) - float(r[col["mu"]])) / float(r[col["sigma"]])
        F = stats.logistic.cdf if r[col["method"]].endswith("logit") else stats.norm.cdf
        np.testing.assert_allclose(y, F(z), rtol=1e-12, atol=1e-15)
    assert any(isinstance(c, ErrorbarContainer) for c in ax.containers)
    plt.close(ax.figure)
    # detection-roughness sweeps 2 severities: the status, not a picture.
    out = tmp_path / "det"
    run_study(driveby_bin, "detection-roughness", out, "--runs", "4")
    with pytest.raises(ValueError, match="too few severities"):
        driveby.plot_pod(driveby.load(out))
