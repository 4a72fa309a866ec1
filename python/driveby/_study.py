"""Studies built in Python: :class:`driveby.Study`.

A study is its TOML text. ``Study.from_toml(path)`` keeps a file's text as it
is; ``Study(dict, base_dir=...)`` writes the dict as TOML, deterministically
(the dict's key order, floats by their shortest round-trip repr), so the same
dict gives the same text, the same study SHA-256, and a rerun into the same
folder resumes. Either way the text is parsed and validated by the program's
own study loader (the one validator), and run by the same code as
``driveby run``.
"""

import json as _json
import math as _math
import os as _os
import re as _re

_BARE_KEY = _re.compile(r"^[A-Za-z0-9_-]+$")


def _string(s, where):
    """A TOML basic string: JSON's escapes, plus DEL, which TOML forbids raw;
    text that is not valid Unicode (a lone surrogate) is refused."""
    try:
        s.encode("utf-8")
    except UnicodeEncodeError:
        raise ValueError(f"{where}: {s!r} is not valid Unicode text") from None
    return _json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _key(k):
    if not isinstance(k, str):
        raise TypeError(f"study keys are strings, not {type(k).__name__} ({k!r})")
    return k if _BARE_KEY.match(k) else _string(k, "a key")


def _plain(v):
    """numpy scalars and arrays as Python values; tuples as lists."""
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):
        return v.tolist()
    if isinstance(v, tuple):
        return list(v)
    return v


def _value(v, where):
    v = _plain(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if _math.isnan(v):
            return "nan"
        if _math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v, where)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x, where) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x, where)}" for k, x in v.items()) + " }"
    raise TypeError(f"{where}: a study value is a string, number, bool, list or dict, "
                    f"not {type(v).__name__} ({v!r})")


def _is_table_array(v):
    v = _plain(v)
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def _emit(lines, path, table):
    """`table` under the header `path` (a list of keys; [] for the root): its
    values first, then its sub-tables, then its arrays of tables."""
    plain = [(k, v) for k, v in table.items()
             if not isinstance(v, dict) and not _is_table_array(v)]
    for k, v in plain:
        lines.append(f"{_key(k)} = {_value(v, '.'.join(path + [k]))}")
    for k, v in table.items():
        if isinstance(v, dict):
            sub = path + [k]
            lines.append("")
            lines.append("[" + ".".join(_key(x) for x in sub) + "]")
            _emit(lines, sub, v)
    for k, v in table.items():
        if _is_table_array(v):
            sub = path + [k]
            for item in _plain(v):
                lines.append("")
                lines.append("[[" + ".".join(_key(x) for x in sub) + "]]")
                _emit(lines, sub, item)


def to_toml_text(spec):
    """The TOML text of a study given as a dict (tables as dicts, `[[case]]`
    and `[[output.heatmap]]` as lists of dicts)."""
    if not isinstance(spec, dict):
        raise TypeError(f"a study is a dict of its TOML tables, not {type(spec).__name__}")
    lines = []
    _emit(lines, [], spec)
    return "\n".join(lines).lstrip("\n") + "\n"


def progress_callback(progress):
    """(callback, close) for a run's ``progress`` argument: None/False, True
    (a tqdm bar where tqdm is installed — a widget in Jupyter — else a line
    on stderr), or a callable ``progress(done, total)`` over crossings."""
    if not progress:
        return None, lambda: None
    if callable(progress):
        return progress, lambda: None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        import sys

        def line(done, total):
            sys.stderr.write(f"\rdriveby run: {done}/{total} crossings")
            sys.stderr.flush()

        return line, lambda: sys.stderr.write("\n")
    bar = tqdm(total=0, unit="crossing", desc="driveby run")

    def update(done, total):
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


class Study:
    """A study file's content, from a TOML file or a dict (see the module).

    Attributes
    ----------
    name : str
        The study's name (its default output folder is ``out/<name>``).
    sha256 : str
        The SHA-256 a run records for it (``manifest.json``'s ``study_sha256``).
    path : str or None
        The file it was read from (``from_toml``), else None.
    base_dir : str
        Where relative road and EJ files are found.
    """

    def __init__(self, spec, base_dir="."):
        self._init(to_toml_text(spec), None, _os.fspath(base_dir), "study")

    @classmethod
    def from_toml(cls, path):
        """The study file at `path`, its text kept as it is."""
        path = _os.fspath(path)
        with open(path, "rb") as f:
            raw = f.read()
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise ValueError(f"{path}: not a UTF-8 text file (invalid byte at offset "
                             f"{e.start}): a study file is TOML, in UTF-8") from None
        self = cls.__new__(cls)
        stem = _os.path.splitext(_os.path.basename(path))[0] or "study"
        self._init(text, path, _os.path.dirname(path) or ".", stem)
        return self

    def _init(self, text, path, base_dir, default_name):
        from . import _driveby

        self._text, self.path, self.base_dir = text, path, base_dir
        self._default_name = default_name
        self.name, self.sha256 = _driveby.study_text_info(text, default_name, base_dir)

    def __repr__(self):
        where = f" from {self.path!r}" if self.path else ""
        return f"<driveby.Study {self.name!r}{where}>"

    def to_toml(self):
        """The study's TOML text (a file's text unchanged)."""
        return self._text

    def _run(self, argv, progress=None):
        from . import _driveby

        cb, close = progress_callback(progress)
        try:
            if self.path is not None:
                return _driveby.run([self.path] + argv, cb)
            return _driveby.run_text(self._text, self._default_name, self.base_dir, argv, cb)
        finally:
            close()

    def check(self, **options):
        """``driveby run --check``: the size, memory estimate and ETA, as a
        dict (see :func:`driveby.run`); nothing is written."""
        from . import _argv

        return self._run(_argv(dict(check=True, **options)))

    def run(self, out=None, backend="auto", progress=False, **options):
        """Runs the study, as ``driveby run`` (resuming into a folder that
        holds its earlier run); returns :func:`driveby.load` of the folder,
        or the report of ``check=True``, ``vbi_only=True``, ``shard=...`` or
        ``merge=True``.

        ``progress=True`` shows a progress bar over the crossings (tqdm's,
        a widget in Jupyter, where tqdm is installed; else a line on
        stderr); a callable is called as ``progress(done, total)``. The work
        runs on a thread of its own with the GIL released; Ctrl-C (in a
        terminal or a live Jupyter kernel) stops it after the chunk at work,
        commits nothing, keeps what is finished staged and releases the
        folder's lock, then raises KeyboardInterrupt: the same call resumes.
        """
        from . import _argv, load

        if out is None:
            out = _os.path.join("out", self.name)
        out = _os.fspath(out)
        report = self._run(_argv(dict(out=out, backend=backend, **options)), progress)
        # A shard's share is not a finished study folder: its report, as a
        # merge's, a check's and a VBI-only run's.
        if report["kind"] != "run" or options.get("shard"):
            return report
        return load(out)
