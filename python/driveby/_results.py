"""Reading a finished study folder back: :func:`driveby.load`.

Everything here reads what ``driveby run`` wrote (formats in docs/studies.md,
"Output files"); nothing is recomputed. Tables are pandas DataFrames where
pandas is installed, else dicts of numpy columns (as :func:`driveby.run`
returns ``summary.csv``); maps are xarray DataArrays over memory-mapped
``.npy`` files where xarray is installed, else an error that says how to read
the bare array.
"""

import csv as _csv
import json as _json
import operator as _operator
import os as _os
import warnings as _warnings

import numpy as _np

#: A commit's journal: while it exists the folder is between two output sets.
_JOURNAL = _os.path.join(".driveby-partial", "commit.json")

#: Per scenario folder: the axes of its maps (written beside them).
_MAPS_AXES = "maps.json"

_warned_no_pandas = False


def _refuse(path, what):
    raise ValueError(f"{path}: {what}")


def _read_columns(path):
    """A CSV file as a dict of numpy columns: float64 where every value is a
    number (empty cells NaN), else str."""
    with open(path, newline="") as f:
        rows = list(_csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    cols = {}
    for j, name in enumerate(header):
        values = [r[j] if j < len(r) else "" for r in body]
        try:
            cols[name] = _np.array([float(v) if v != "" else _np.nan for v in values],
                                   dtype=_np.float64)
        except ValueError:
            cols[name] = _np.array(values, dtype=str)
    return cols


def _table(path, extra=None):
    """`path` as a DataFrame (pandas), else a dict of columns; `extra` is
    (name, value) of a first column to add (the scenario id of runs.csv)."""
    global _warned_no_pandas
    try:
        import pandas as pd
    except ImportError:
        if not _warned_no_pandas:
            _warnings.warn("pandas is not installed: driveby.load() returns its tables as "
                           "dicts of numpy columns (pip install pandas for DataFrames)",
                           stacklevel=3)
            _warned_no_pandas = True
        cols = _read_columns(path)
        if extra is not None:
            n = len(next(iter(cols.values()))) if cols else 0
            cols = {extra[0]: _np.array([extra[1]] * n, dtype=str), **cols}
        return cols
    # round_trip: the shortest-repr floats the program wrote, read back exactly.
    # The shortest-repr floats the program wrote, read back exactly: pandas 3's
    # default parser does (the tests compare every cell with float(text));
    # earlier pandas needs the round-trip parser, which pandas 3 deprecates.
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    df = pd.read_csv(path, keep_default_na=False, na_values=[""], **exact)
    if extra is not None:
        df.insert(0, extra[0], extra[1])
    return df


def _concat(parts):
    if not parts:
        return None
    if isinstance(parts[0], dict):
        return {k: _np.concatenate([p[k] for p in parts]) for k in parts[0]}
    import pandas as pd
    return pd.concat(parts, ignore_index=True)


class Results:
    """A finished study folder (see :func:`load`).

    Attributes
    ----------
    path : str
        The folder.
    manifest : dict
        ``manifest.json``.
    study, study_sha256, program, backend : str
        Provenance from the manifest: the study's name, the SHA-256 of its
        TOML text, the program that ran it and the transform backend.
    scenarios : list of str
        Scenario ids in study order.
    summary : DataFrame or dict
        ``summary.csv``.
    montecarlo, pod, passes : DataFrame or dict or None
        ``montecarlo.csv``, ``pod.csv``, ``passes.csv`` where the study
        wrote them (Monte-Carlo studies), else None.
    runs : DataFrame or dict or None
        Every scenario's ``runs.csv``, one after another, with the scenario
        ``id`` as first column; None outside Monte-Carlo studies.
    """

    def __init__(self, path, study=None):
        path = _os.fspath(path)
        self.path = path
        if not _os.path.isdir(path):
            _refuse(path, "no such folder")
        if _os.path.exists(_os.path.join(path, _JOURNAL)):
            _refuse(path, "an output set is half committed (.driveby-partial/commit.json): "
                          "run the same driveby command again to complete it")
        mpath = _os.path.join(path, "manifest.json")
        if not _os.path.isfile(mpath):
            what = ("it holds compare.json: a `driveby compare` folder, not a study's"
                    if _os.path.isfile(_os.path.join(path, "compare.json"))
                    else "not a finished driveby study folder (`driveby run STUDY --out DIR` "
                         "writes it last)")
            _refuse(path, f"no manifest.json: {what}")
        try:
            with open(mpath) as f:
                manifest = _json.load(f)
        except ValueError as e:
            _refuse(mpath, f"not valid JSON ({e})")
        for key in ("study", "study_sha256", "files", "scenarios"):
            if key not in manifest:
                _refuse(mpath, f"no '{key}': not a study manifest of this driveby version")
        if manifest.get("interrupted"):
            _refuse(path, "the run was interrupted before every scenario finished: "
                          "run it again into the same folder to resume")
        for s in manifest["scenarios"]:
            r = _os.path.join("scenarios", s["id"], "result.json")
            if not _os.path.isfile(_os.path.join(path, r)):
                _refuse(_os.path.join(path, r), f"missing: scenario {s['id']} "
                        f"({s.get('label', '')}) has no result")
        missing = [f for f in manifest["files"] if not _os.path.isfile(_os.path.join(path, f))]
        if missing:
            more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
            _refuse(path, f"manifest.json lists {missing[0]}{more}, which is missing: "
                          "the folder changed after the run")
        if study is not None:
            from . import _driveby

            # The study as the run read it: with `--runs R` (recorded in the
            # manifest) the program hashes the text that override rewrites.
            sha = _driveby.study_sha256(_os.fspath(study))
            runs = (manifest.get("montecarlo") or {}).get("runs")
            if sha != manifest["study_sha256"] and runs is not None:
                try:
                    sha = _driveby.study_sha256(_os.fspath(study), int(runs))
                except ValueError:
                    pass
            if sha != manifest["study_sha256"]:
                _refuse(path, f"holds the results of study '{manifest['study']}' (study file "
                              f"SHA-256 {manifest['study_sha256'][:12]}…), not of "
                              f"{_os.fspath(study)} (SHA-256 {sha[:12]}…)")
        self.manifest = manifest
        self.study = manifest["study"]
        self.study_sha256 = manifest["study_sha256"]
        self.program = manifest.get("program")
        self.backend = manifest.get("backend")
        self.scenarios = [s["id"] for s in manifest["scenarios"]]
        files = set(manifest["files"])

        def top(name):
            return _table(_os.path.join(path, name)) if name in files else None

        self.summary = _table(_os.path.join(path, "summary.csv"))
        self.montecarlo = top("montecarlo.csv")
        self.pod = top("pod.csv")
        self.passes = top("passes.csv")
        self.runs = _concat([
            _table(_os.path.join(path, "scenarios", sid, "runs.csv"), extra=("id", sid))
            for sid in self.scenarios if f"scenarios/{sid}/runs.csv" in files
        ])

    def __repr__(self):
        return (f"<driveby.Results {self.study!r}: {len(self.scenarios)} scenarios "
                f"in {self.path!r}>")

    def result(self, scenario):
        """The scenario's ``result.json`` as a dict (``scenario``: id such as
        ``'s0000'``, or index)."""
        sid = self._id(scenario)
        with open(_os.path.join(self.path, "scenarios", sid, "result.json")) as f:
            return _json.load(f)

    def _id(self, scenario):
        if not isinstance(scenario, (str, bool)):
            try:
                i = _operator.index(scenario)  # int, numpy integers
            except TypeError:
                _invalid_scenario(self, scenario)
            if not 0 <= i < len(self.scenarios):
                _invalid_scenario(self, scenario)
            return self.scenarios[i]
        if scenario not in self.scenarios:
            _invalid_scenario(self, scenario)
        return scenario

    def map_axes(self, scenario):
        """The scenario's ``maps.json`` (the axes of its maps) as a dict."""
        sid = self._id(scenario)
        p = _os.path.join(self.path, "scenarios", sid, _MAPS_AXES)
        if not _os.path.isfile(p):
            _refuse(_os.path.join(self.path, "scenarios", sid),
                    "no maps kept: the study writes maps only with [output] maps = true "
                    "(the default outside Monte-Carlo studies)")
        with open(p) as f:
            return _json.load(f)

    def maps(self, scenario=0, channel=None, kind="dw"):
        """One map of a scenario as an ``xarray.DataArray`` (memory-mapped).

        Parameters
        ----------
        scenario : str or int
            Scenario id (``'s0000'``) or index (default the first).
        channel : str, optional
            Channel name (``'axle1'``, ``'contact1'``, …); default the
            scenario's first map's.
        kind : {'dw', 'w-test', 'w-reference'}
            ΔW (default), or the |W| maps a study keeps with
            ``coefficient-maps``.

        Returns
        -------
        xarray.DataArray
            float32, dims ``('frequency', 'time')``: coordinates
            ``frequency`` (Hz) and ``scale`` (samples) along the rows,
            ``time`` (s from the front axle's entry) and ``position`` (m
            from the entry, of the channel's axle) along the columns;
            attributes: scenario, label, swept values, channel, kind,
            passes, study, study_sha256, program, backend.
        """
        try:
            import xarray as xr
        except ImportError:
            raise ImportError("Results.maps() needs xarray (pip install xarray); without it "
                              "numpy.load(path, mmap_mode='r') reads the bare array, with its "
                              "axes in the scenario's maps.json (Results.map_axes)") from None
        sid = self._id(scenario)
        axes = self.map_axes(sid)
        entries = [m for m in axes["maps"] if m["kind"] == kind
                   and (channel is None or m["channel"] == channel)]
        if not entries:
            have = ", ".join(f"{m['kind']} {m['channel']}" for m in axes["maps"])
            raise ValueError(f"scenario {sid}: no {kind} map of channel {channel!r}; "
                             f"it keeps: {have}")
        m = entries[0]
        data = _np.load(_os.path.join(self.path, "scenarios", sid, m["file"]), mmap_mode="r")
        if list(data.shape) != list(m["shape"]):
            _refuse(_os.path.join(self.path, "scenarios", sid, m["file"]),
                    f"shape {data.shape}, but maps.json says {tuple(m['shape'])}")
        g, rows = axes["grid"], axes["rows"]
        t = g["t0_s"] + g["dt_s"] * _np.arange(g["n"])
        result = self.result(sid)
        attrs = {
            "scenario": sid, "label": axes["label"],
            "swept": "; ".join(f"{k}={v}" for k, v in result.get("swept", [])),
            "channel": m["channel"], "kind": m["kind"], "holds": m["holds"],
            "passes": m["passes"], "axle_offset_m": m["axle_offset_m"],
            "wavelet": axes["wavelet"], "precision": axes["precision"],
            "study": self.study, "study_sha256": self.study_sha256,
            "program": self.program or "", "backend": self.backend or "",
        }
        for k, v in result.get("swept", []):
            attrs[f"swept_{k}"] = v
        return xr.DataArray(
            data,
            dims=("frequency", "time"),
            coords={
                "frequency": ("frequency", _np.asarray(rows["frequencies_hz"]),
                              {"units": "Hz"}),
                "scale": ("frequency", _np.asarray(rows["scales_samples"]),
                          {"units": "samples"}),
                "time": ("time", t, {"units": "s"}),
                "position": ("time", g["speed_m_s"] * t - m["axle_offset_m"],
                             {"units": "m", "of": "the channel's axle, from the entry"}),
            },
            name=f"{m['kind']}-{m['channel']}",
            attrs=attrs,
        )


def _invalid_scenario(r, scenario):
    raise ValueError(f"{r.path}: no scenario {scenario!r}; it has "
                     f"{len(r.scenarios)} ({', '.join(r.scenarios[:5])}"
                     f"{', …' if len(r.scenarios) > 5 else ''})")


def load(out_dir, study=None):
    """Reads a finished study folder: its tables, maps and provenance.

    Parameters
    ----------
    out_dir : str or path
        The folder ``driveby run`` wrote (``--out``).
    study : str or path, optional
        The study file the folder should hold the results of; a folder of
        another study (another SHA-256 of the TOML text) is refused.

    Returns
    -------
    Results
        ``summary``, ``montecarlo``, ``runs``, ``pod``, ``passes`` (pandas
        DataFrames; without pandas, dicts of numpy columns, with a warning),
        ``maps(scenario, channel)`` (xarray), ``result(scenario)``,
        ``manifest`` and the provenance attributes.

    Raises
    ------
    ValueError
        A folder that is not a finished study: no ``manifest.json``, a
        scenario without ``result.json``, a file the manifest lists missing,
        an interrupted run, a half-committed output set, another study.
    """
    return Results(out_dir, study=study)
