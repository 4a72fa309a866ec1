"""driveby.modes / simulate / run against the CLI's own outputs, in the
same process tree: the Python results must equal what the binary writes."""
import json
import subprocess

import numpy as np

import driveby

STUDY = """
name = "py-roundtrip"
[base]
bridge = "15"
severity = 0.2
[sweep]
speed = [10.0, 20.0]
damage-at = ["L/2", "5L/8"]
[transform]
frequencies = { min = 0.5, max = 10.0, count = 12 }
[output]
channels = ["axle1"]
pictures = false
"""


def test_modes_equals_cli(driveby_bin):
    cli = json.loads(subprocess.run([driveby_bin, "modes", "--bridge", "25", "--count", "4",
                                     "--damage-at", "10", "--severity", "0.3", "--json"],
                                    check=True, capture_output=True, text=True).stdout)
    py = driveby.modes(bridge="25", count=4, damage_at=10.0, severity=0.3)
    for k in ("frequencies_hz", "analytic_uniform_hz"):
        np.testing.assert_array_equal(py[k], np.array(cli[k]))
    assert py["damage"] == cli["damage"]


def test_simulate_equals_cli_csv(driveby_bin, tmp_path):
    opts = dict(bridge="15", vehicle="halfcar", speed=5.0, road="B", seed=7, fs=200.0)
    csv = tmp_path / "c.csv"
    argv = [driveby_bin, "simulate", "--out", str(csv)]
    for k, v in opts.items():
        argv += ["--" + k.replace("_", "-"), str(v)]
    subprocess.run(argv, check=True, capture_output=True)
    with open(csv) as f:
        header = f.readline().strip().split(",")
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    py = driveby.simulate(**opts)
    assert list(py) == header
    for j, name in enumerate(header):
        # The CSV holds the shortest round-trip text of each f64: exact.
        np.testing.assert_array_equal(py[name], table[:, j], err_msg=name)
        assert py[name].dtype == np.float64


def test_run_equals_cli(driveby_bin, tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(STUDY)
    cli_out = tmp_path / "cli"
    subprocess.run([driveby_bin, "run", str(study), "--out", str(cli_out), "--backend", "cpu"],
                   check=True, capture_output=True)
    py_out = tmp_path / "py"
    summary = driveby.run(study, out=py_out, backend="cpu")
    assert (py_out / "summary.csv").read_bytes() == (cli_out / "summary.csv").read_bytes()
    assert len(summary["speed"]) == 4
    assert summary["speed"].dtype == np.float64
    assert summary["channel"].dtype.kind == "U"
    assert np.all(summary["peak_abs_diff"] > 0)
    # Resuming into the same folder returns the same summary.
    again = driveby.run(study, out=py_out, backend="cpu")
    for k in summary:
        np.testing.assert_array_equal(again[k], summary[k])


def test_check_and_vbi_only_return_their_reports_and_write_nothing(tmp_path):
    """Issue 28: ``run(check=True)`` and ``run(vbi_only=True)`` return what
    the CLI prints (they used to read a summary.csv that is never written)."""
    study = tmp_path / "s.toml"
    study.write_text(STUDY)
    out = tmp_path / "o"
    c = driveby.run(study, out=out, backend="cpu", check=True)
    assert c["kind"] == "check" and c["valid"] is True
    assert (c["scenarios"], c["jobs"], c["crossings"]) == (4, 4, 8)
    assert 0 < c["memory_bytes"] <= c["budget_bytes"] and c["eta_s"] > 0
    v = driveby.run(study, out=out, backend="cpu", vbi_only=True)
    assert v["kind"] == "vbi-only" and v["crossings"] == 8 and v["crossings_per_s"] > 0
    assert not out.exists(), "nothing is written"


def test_repeatable_options_take_lists(driveby_bin, tmp_path):
    """Issue 28: a list repeats the option, as the CLI's repeatable options
    (``--damage``, ``--traffic``) are given; ``traffic`` returns the event's
    columns, equal to the CLI's CSV."""
    py = driveby.modes(bridge="15", count=3, damage=["element:7.7:0.1", "element:3:0.2"])
    cli = json.loads(subprocess.run(
        [driveby_bin, "modes", "--bridge", "15", "--count", "3", "--damage", "element:7.7:0.1",
         "--damage", "element:3:0.2", "--json"], check=True, capture_output=True, text=True).stdout)
    np.testing.assert_array_equal(py["frequencies_hz"], np.array(cli["frequencies_hz"]))
    one = driveby.modes(bridge="15", count=3, damage=["element:7.7:0.1"])
    assert not np.array_equal(one["frequencies_hz"], py["frequencies_hz"])
    traffic = ["halfcar:0:10", "sprung-mass:-20:12:0.5"]
    csv = tmp_path / "t.csv"
    argv = [driveby_bin, "simulate", "--road", "A", "--fs", "200", "--out", str(csv)]
    for t in traffic:
        argv += ["--traffic", t]
    subprocess.run(argv, check=True, capture_output=True)
    with open(csv) as f:
        header = f.readline().strip().split(",")
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    ev = driveby.simulate(road="A", fs=200.0, traffic=traffic)
    assert list(ev) == header and "v2_axle1_on_road" in header
    for j, name in enumerate(header):
        # e-notation in the CSV is the shortest round-trip text: exact.
        np.testing.assert_array_equal(ev[name], table[:, j], err_msg=name)
    try:
        driveby.simulate(traffic=[{"kind": "halfcar"}])
    except TypeError as e:
        assert "traffic" in str(e)
    else:
        raise AssertionError("a dict item is refused")
