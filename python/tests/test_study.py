"""driveby.Study (issue 28): studies from TOML files and from dicts, validated
and run by the program's own loader and runner."""
import glob
import hashlib
import json
import os
import subprocess
import tomllib

import pytest

import driveby
from conftest import REPO

STUDIES = sorted(glob.glob(os.path.join(REPO, "studies", "*.toml")))


@pytest.mark.parametrize("path", STUDIES, ids=os.path.basename)
def test_from_toml_keeps_every_shipped_study_s_text(path):
    s = driveby.Study.from_toml(path)
    with open(path, "rb") as f:
        raw = f.read()
    assert s.to_toml() == raw.decode("utf-8")
    assert s.sha256 == hashlib.sha256(raw).hexdigest()
    assert s.name == tomllib.loads(raw.decode())["name"]
    # Its dict, written back as TOML, is the same study to the program.
    twin = driveby.Study(tomllib.loads(raw.decode()), base_dir=os.path.dirname(path))
    assert twin.name == s.name
    a, b = s.check(), twin.check()
    for key in ("scenarios", "jobs", "crossings", "steps", "memory_bytes"):
        assert a[key] == b[key], key


def test_a_dict_study_runs_as_its_toml_twin_and_resumes(driveby_bin, tmp_path):
    path = os.path.join(REPO, "studies", "fig03-span.toml")
    cli = tmp_path / "cli"
    subprocess.run([driveby_bin, "run", path, "--out", str(cli), "--backend", "cpu"],
                   check=True, capture_output=True)
    spec = tomllib.load(open(path, "rb"))
    study = driveby.Study(spec, base_dir=os.path.dirname(path))
    # Deterministic: the same dict, the same text and SHA-256.
    again = driveby.Study(tomllib.load(open(path, "rb")), base_dir=os.path.dirname(path))
    assert again.to_toml() == study.to_toml() and again.sha256 == study.sha256
    r = study.run(tmp_path / "py", backend="cpu")
    assert isinstance(r, driveby.Results)
    want = json.load(open(cli / "manifest.json"))
    assert [s["hash"] for s in r.manifest["scenarios"]] == [s["hash"] for s in want["scenarios"]]
    assert (tmp_path / "py" / "summary.csv").read_bytes() == (cli / "summary.csv").read_bytes()
    assert r.manifest["study_sha256"] == study.sha256
    # The same dict into the same folder: resumed, every scenario reused.
    r2 = driveby.Study(spec, base_dir=os.path.dirname(path)).run(tmp_path / "py", backend="cpu")
    assert [s["status"] for s in r2.manifest["scenarios"]] == ["reused"] * 3


def test_relative_files_are_found_from_base_dir(tmp_path):
    (tmp_path / "roads").mkdir()
    xs = [-40.0 + 0.05 * i for i in range(2001)]
    (tmp_path / "roads" / "profile.csv").write_text(
        "x_m,r_m\n" + "".join(f"{x!r},{1e-3 * (x % 1.0)!r}\n" for x in xs))
    spec = {
        "name": "road-file-from-python",
        "base": {"bridge": "15", "speed": 5.0, "road-file": "roads/profile.csv",
                 "damage-at": "L/2", "severity": 0.2},
        "reference": {"severity": 0.0},
        "output": {"channels": ["axle1"], "maps": False, "pictures": False},
    }
    report = driveby.Study(spec, base_dir=tmp_path).check()
    assert report["kind"] == "check" and report["scenarios"] == 1
    with pytest.raises(ValueError, match="profile.csv"):
        driveby.Study(spec, base_dir=tmp_path / "roads")


def test_bad_dicts_get_the_loader_s_message():
    with pytest.raises(ValueError, match="speed"):
        driveby.Study({"name": "bad", "base": {"speed": -1.0}})
    with pytest.raises(TypeError, match="not set"):
        driveby.Study({"name": "bad", "base": {"speed": {1.0}}})
    with pytest.raises(TypeError, match="a dict"):
        driveby.Study("name = 'x'")


def test_ctrl_c_stops_a_run_which_then_resumes(tmp_path):
    """Ctrl-C in a live session (SIGINT to this process while the run works
    with the GIL released) stops the run after its current chunk: nothing is
    committed, the finished work stays staged, the lock is released, and the
    same call resumes."""
    import signal
    import threading
    import time

    study = driveby.Study.from_toml(os.path.join(REPO, "studies", "detection-roughness.toml"))
    out = tmp_path / "o"
    total = 4 * 24 * 64  # scenarios x runs x crossings per run

    def interrupt():
        # Only once the run is at work, so the signal cannot land elsewhere.
        deadline = time.monotonic() + 60
        while not (out / ".driveby-partial").is_dir() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)
        os.kill(os.getpid(), signal.SIGINT)

    t = threading.Thread(target=interrupt)
    t.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        study.run(out, backend="cpu", runs=24)
    stopped = time.monotonic() - t0
    t.join()
    assert not (out / "manifest.json").exists(), "an interrupted run commits nothing"
    assert (out / ".driveby-partial").is_dir(), "its work stays staged"
    r = study.run(out, backend="cpu", runs=24)
    assert isinstance(r, driveby.Results)
    assert 0 < r.manifest["crossings"] < total, (stopped, r.manifest["crossings"])


def test_progress_reports_the_crossings_as_they_are_done(tmp_path):
    """progress=callable is called as progress(done, total) while the run
    works and once at its end, with done rising to the crossings it ran."""
    calls = []
    study = driveby.Study.from_toml(os.path.join(REPO, "studies", "detection-roughness.toml"))
    r = study.run(tmp_path / "p", backend="cpu", runs=4, progress=lambda d, t: calls.append((d, t)))
    total = 4 * 4 * 64
    assert calls and calls[-1] == (total, total)
    assert all(a[0] <= b[0] for a, b in zip(calls, calls[1:])), "done never goes back"
    assert r.manifest["crossings"] == total


def test_toml_strings_are_valid_toml_whatever_they_hold():
    from driveby._study import to_toml_text

    spec = {"name": "x", "description": "a\x7fb \"q\" \\ \n\t é 🌉", "weird key": {"k.1": -0.0}}
    assert tomllib.loads(to_toml_text(spec)) == spec
    with pytest.raises(ValueError, match="not valid Unicode"):
        to_toml_text({"name": "\ud800"})
