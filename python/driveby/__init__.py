"""driveby from Python.

A drop-in for ``pywt.cwt`` (PyWavelets >= 1.9: same arguments, shapes,
dtypes and numbers) computed by driveby's batched CPU (or GPU) transform,
and the engine's bridge models, crossings and study runner as numpy arrays.

Functions
---------
cwt
    ``pywt.cwt`` of real or complex data with a real wavelet (``morl``,
    ``mexh``, ``gaus1`` ... ``gaus8``).
central_frequency
    ``pywt.central_frequency`` of those wavelets.
modes
    Natural frequencies of a bridge model (``driveby modes``).
simulate
    One vehicle crossing (``driveby simulate``), or several vehicles in one
    event (``traffic=[...]``), a dict of numpy columns.
run
    A study file (``driveby run``); returns its summary as numpy columns, or
    with ``check=True`` / ``vbi_only=True`` the check's or the rate's report.
load
    A finished study folder read back (:class:`Results`): its tables as
    pandas DataFrames, its maps as xarray DataArrays with their axes, its
    manifest and provenance.
Study
    A study from a TOML file (``Study.from_toml``, its text kept) or a dict
    (``Study(dict, base_dir=...)``, written as TOML deterministically),
    validated by the program's loader; ``check()`` and ``run()`` as the CLI.
plot_map, plot_detection, plot_pod
    matplotlib pictures of what ``load`` reads: a map with the damaged
    element marked, AUC by channel and K with intervals, the POD curves.
"""
import os as _os
import tempfile as _tempfile

import numpy as _np

# Mesa's Vulkan drivers probe for a Wayland display when a device is opened
# and print "error: XDG_RUNTIME_DIR is invalid or not set" on a headless
# machine; the CLI gives the probe a folder so that it fails quietly, and so
# does the package, before any device exists (only where the variable is unset).
if "XDG_RUNTIME_DIR" not in _os.environ:
    _os.environ["XDG_RUNTIME_DIR"] = _tempfile.gettempdir()

from . import _driveby  # noqa: E402
from ._results import Results, _read_columns, load  # noqa: E402
from ._study import Study  # noqa: E402
from .plots import plot_detection, plot_map, plot_pod  # noqa: E402

__all__ = ["cwt", "central_frequency", "wavelist", "modes", "simulate", "run", "load", "Results",
           "Study", "plot_map", "plot_detection", "plot_pod"]
__version__ = _driveby.__version__

_METHODS = ("conv", "fft")
_BACKENDS = ("cpu", "gpu", "auto")


def _invalid(name, value, allowed):
    """The CLI's one-line message: ``invalid NAME = VALUE: ALLOWED``."""
    return ValueError(f"invalid {name} = {value}: {allowed}")


def _check_dtype(data):
    """The dtype ``pywt.cwt`` computes in (pywt's own ``_check_dtype`` rule)."""
    try:
        dt = _np.dtype(data.dtype)
    except AttributeError:
        return _np.dtype(_np.float64)
    if dt in (_np.float64, _np.float32, _np.complex64, _np.complex128):
        return dt
    if dt == _np.float16:
        return _np.dtype(_np.float32)
    if dt.kind == "c":  # complex256: run at reduced precision, as pywt does
        return _np.dtype(_np.complex128)
    return _np.dtype(_np.float64)


def wavelist():
    """The real wavelet names :func:`cwt` accepts.

    Returns
    -------
    list of str
        ``['morl', 'mexh', 'gaus1', ..., 'gaus8']``: PyWavelets' real
        continuous wavelets. :func:`cwt` also takes the complex families
        with their parameters in the name, as PyWavelets spells them:
        ``cmorB-C`` (complex Morlet), ``shanB-C`` (Shannon) and
        ``fbspM-B-C`` (frequency B-spline), e.g. ``'cmor1.5-1.0'``
        (B the bandwidth, C the centre frequency, M the spline order).
        ``cgauN`` is not implemented.
    """
    return list(_driveby.wavelists())


def central_frequency(wavelet, precision=12):
    """Centre frequency of a wavelet, as ``pywt.central_frequency``.

    Parameters
    ----------
    wavelet : str or pywt.ContinuousWavelet
        As :func:`cwt` takes it (a real name of :func:`wavelist`, or
        ``cmorB-C``, ``shanB-C``, ``fbspM-B-C``).
    precision : int, optional
        The wavelet is sampled on ``2**precision`` points (1 ... 20).

    Returns
    -------
    float
        Cycles per unit time (``morl`` 0.8125, ``mexh`` 0.25, ``gaus1`` 0.2).
    """
    return _driveby.central_frequency(_name(wavelet), _precision(precision))


def _name(wavelet):
    """The wavelet's name: a str as given, or a ``pywt.ContinuousWavelet``
    read by its family and parameters (its ``bandwidth_frequency``,
    ``center_frequency`` and ``fbsp_order``, which may have been set after
    construction); other wavelet objects are refused."""
    if isinstance(wavelet, str):
        return wavelet
    kind = type(wavelet).__name__
    if kind == "ContinuousWavelet" and hasattr(wavelet, "short_family_name"):
        family = wavelet.short_family_name
        if family in ("cmor", "shan", "fbsp"):
            b, c = float(wavelet.bandwidth_frequency), float(wavelet.center_frequency)
            name = (f"fbsp{int(wavelet.fbsp_order)}-{b!r}-{c!r}" if family == "fbsp"
                    else f"{family}{b!r}-{c!r}")
        else:
            name = wavelet.name
        # A ContinuousWavelet whose bounds were changed is another
        # discretisation than PyWavelets' default support (driveby's).
        support = tuple(_driveby.support(name))
        bounds = (float(wavelet.lower_bound), float(wavelet.upper_bound))
        if bounds != support:
            raise _invalid("wavelet", repr(wavelet),
                           f"its support {bounds} is not PyWavelets' default {support}: "
                           "driveby integrates the wavelet on the default support only")
        if _np.dtype(getattr(wavelet, "dtype", _np.float64)) != _np.float64:
            raise _invalid("wavelet", repr(wavelet),
                           "must have dtype float64 (driveby tabulates the wavelet in float64)")
        return name
    raise TypeError(f"invalid wavelet = {wavelet!r}: must be a wavelet name (str) or a "
                    f"pywt.ContinuousWavelet: one of {', '.join(wavelist())}, or cmorB-C, "
                    "shanB-C, fbspM-B-C (e.g. 'cmor1.5-1.0')")


def _precision(precision):
    if isinstance(precision, bool) or not isinstance(precision, (int, _np.integer)):
        raise TypeError(f"invalid precision = {precision!r}: must be an integer 1 … 20")
    return int(precision)


def cwt(data, scales, wavelet="morl", sampling_period=1.0, method="conv", axis=-1,
        *, precision=12, backend="cpu"):
    """Continuous wavelet transform: ``pywt.cwt``, computed by driveby.

    Same signature, defaults, shapes, dtypes and numbers as ``pywt.cwt`` of
    PyWavelets 1.9 (``precision=10`` reproduces PyWavelets <= 1.8 and
    MATLAB's legacy ``cwt``): float64 agrees with pywt to ~1e-14 of each
    row's maximum, float32 input gives float32 output within ~5e-7 of
    pywt's float64 result. The transform is batched over every axis but
    ``axis`` and runs on all cores with the GIL released; a C-contiguous
    input transformed along its last axis is not copied.

    Parameters
    ----------
    data : array_like
        Input signal(s). float32 and float16 compute in float32, float64
        and integers in float64, complex as its real and imaginary parts.
        Every sample must be finite (pywt would propagate NaN; driveby
        raises ``ValueError`` naming the sample).
    scales : array_like
        Scales (in samples), a scalar or 1-d; each must be > 0 and not so
        small that the filter has fewer than 2 taps (< 1/16 for morl and
        mexh, < 1/10 for gausN), as in pywt.
    wavelet : str or pywt.ContinuousWavelet, optional
        ``morl`` (default), ``mexh``, ``gaus1`` ... ``gaus8``, or the complex
        ``cmorB-C``, ``shanB-C``, ``fbspM-B-C`` (e.g. ``'cmor1.5-1.0'``;
        B and C are used rounded to float32, as pywt stores them). A
        ``pywt.ContinuousWavelet`` is read by its family and parameters
        (on pywt's default support only). pywt has no default; ``morl`` is
        driveby's.
    sampling_period : float, optional
        Sampling period for the returned frequencies only.
    method : {'conv', 'fft'}, optional
        Accepted for compatibility; both give the same numbers (driveby
        picks direct or FFT evaluation per scale by a cost model).
    axis : int, optional
        Axis of ``data`` to transform (default: the last).
    precision : int, optional, keyword-only
        The integrated wavelet has ``2**precision`` points (1 ... 20);
        default 12 as PyWavelets >= 1.9.
    backend : {'cpu', 'gpu', 'auto'}, optional, keyword-only
        As the CLI's ``--backend``: ``gpu`` computes float32 on any wgpu
        adapter (float64 falls back to the CPU), ``auto`` takes a hardware
        GPU when there is one, else the CPU.

    Returns
    -------
    coefs : ndarray
        Shape ``(len(scales),) + data.shape``, C-contiguous, dtype of the
        computation; complex for complex data or a complex wavelet
        (complex64 for float32 data, as pywt).
    frequencies : ndarray
        ``central_frequency(wavelet, precision) / scales / sampling_period``
        (float64), as pywt returns them.

    Raises
    ------
    ValueError
        Bad input, with the CLI's message: ``invalid NAME = VALUE: ALLOWED``.
    TypeError
        A wavelet or precision of the wrong type.

    Examples
    --------
    >>> import numpy as np, driveby
    >>> x = np.cos(2 * np.pi * np.exp(np.linspace(0, 2, 512)))
    >>> coef, freqs = driveby.cwt(x, np.geomspace(1, 128, 64), 'morl')
    >>> coef.shape
    (64, 512)
    """
    wavelet = _name(wavelet)
    precision = _precision(precision)
    if method not in _METHODS:
        raise _invalid("method", repr(method), "must be 'conv' or 'fft' (both give the same numbers)")
    if backend not in _BACKENDS:
        raise _invalid("backend", repr(backend), "must be 'cpu', 'gpu' or 'auto'")
    dt = _check_dtype(data)
    data = _np.asarray(data, dtype=dt)
    scales = _np.atleast_1d(scales)
    if scales.ndim != 1:
        raise _invalid("scales", f"array of shape {scales.shape}", "must be a scalar or 1-d")
    if scales.dtype.kind not in "biuf":
        raise TypeError(f"invalid scales = array of dtype {scales.dtype}: must be real numbers")
    if not _np.isscalar(axis) or isinstance(axis, bool) or not isinstance(axis, (int, _np.integer)):
        raise _invalid("axis", repr(axis), "must be an integer")
    if data.ndim == 0:
        raise _invalid("data", "a 0-d array", "must have at least 1 dimension")
    if not -data.ndim <= axis < data.ndim:
        raise _invalid("axis", axis, f"must be in [{-data.ndim}, {data.ndim - 1}] for {data.ndim}-d data")
    axis = int(axis) % data.ndim
    cf = _np.float64(central_frequency(wavelet, precision))
    complex_wavelet = _driveby.is_complex(wavelet)
    if dt.kind == "c":
        # Linear in the data: W(re + i·im) = W(re) + i·W(im), each complex
        # for a complex wavelet.
        real_dt = _np.float32 if dt == _np.complex64 else _np.float64
        re, _ = cwt(data.real.astype(real_dt), scales, wavelet, sampling_period, method, axis,
                    precision=precision, backend=backend)
        im, _ = cwt(data.imag.astype(real_dt), scales, wavelet, sampling_period, method, axis,
                    precision=precision, backend=backend)
        if complex_wavelet:
            coefs = re + 1j * im
        else:
            coefs = _np.empty(re.shape, dtype=dt)
            coefs.real = re
            coefs.imag = im
    else:
        moved = _np.moveaxis(data, axis, -1)
        n = moved.shape[-1]
        batch = int(_np.prod(moved.shape[:-1], dtype=_np.int64))
        rows = _np.ascontiguousarray(moved.reshape(batch, n))  # a view when already C-contiguous
        fn = _driveby.cwt_f32 if dt == _np.float32 else _driveby.cwt_f64
        sc = _np.asarray(scales, dtype=_np.float64)

        def part(which):
            out = fn(rows, sc, wavelet, precision, backend, which)
            out = out.reshape((scales.size,) + moved.shape)
            if axis != data.ndim - 1:
                out = _np.moveaxis(out, -1, axis + 1)
            return out

        if complex_wavelet:
            # The real and imaginary parts of conj(int_psi), each a real
            # transform (as pywt's complex convolution of a real signal).
            re = part("re")
            coefs = _np.empty(re.shape, dtype=_np.complex64 if dt == _np.float32 else _np.complex128)
            coefs.real = re
            del re
            coefs.imag = part("im")
        else:
            coefs = _np.ascontiguousarray(part("re"))
    # pywt: scale2frequency(wavelet, scales, precision) / sampling_period.
    frequencies = cf / scales
    if _np.isscalar(frequencies):
        frequencies = _np.array([frequencies])
    frequencies /= sampling_period
    return coefs, frequencies


def _argv(options):
    """CLI options from keyword arguments: ``span=25.0`` -> ``--span 25.0``.

    ``None`` leaves the CLI's default, ``True`` passes a flag, floats are
    written with ``repr`` (the shortest text that reads back exactly), and a
    list or tuple repeats the option once per item (the CLI's repeatable
    options: ``damage``, ``traffic``, ``support``, ...).
    """
    def text(key, value):
        if isinstance(value, bool) or not isinstance(
                value, (int, float, str, _os.PathLike, _np.integer, _np.floating)):
            raise TypeError(f"invalid {key} = {value!r}: must be a number, a string or a path"
                            " (or a list of them for a repeatable option)")
        if isinstance(value, (float, _np.floating)):
            return repr(float(value))
        return _os.fspath(value) if isinstance(value, _os.PathLike) else str(value)

    argv = []
    for key, value in options.items():
        if value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        if value is True:
            argv.append(flag)
        elif isinstance(value, (list, tuple)):
            for item in value:
                argv += [flag, text(key, item)]
        else:
            argv += [flag, text(key, value)]
    return argv


def modes(**options):
    """Natural frequencies of a bridge model, as ``driveby modes --json``.

    Parameters
    ----------
    **options
        The options of ``driveby modes``, ``-`` written ``_``; omitted or
        ``None`` means the CLI's default: ``bridge`` ('15', '25', '35',
        'lab', 'custom'), ``span`` (m), ``ej`` (N m²), ``mu`` (kg/m),
        ``elements``, ``damage_at`` (m), ``severity``, ``bridge_damping``,
        ``midspan_mass`` (kg), ``count`` (default 6).

    Returns
    -------
    dict
        ``frequencies_hz`` and ``analytic_uniform_hz`` as float64 arrays
        (ascending, Hz), and the bridge's ``span_m``, ``ej_nm2``,
        ``mu_kg_per_m``, ``elements``, ``damage``.

    Raises
    ------
    ValueError
        An option out of range, with the CLI's message.
    """
    import json
    v = json.loads(_driveby.modes_json(_argv(options)))
    for key in ("frequencies_hz", "analytic_uniform_hz"):
        v[key] = _np.asarray(v[key], dtype=_np.float64)
    return v


def simulate(**options):
    """One vehicle crossing, as ``driveby simulate`` (without writing a file).

    Parameters
    ----------
    **options
        The options of ``driveby simulate``, ``-`` written ``_``; omitted or
        ``None`` means the CLI's default. Bridge: as :func:`modes`. Vehicle:
        ``vehicle`` ('moving-force', 'sprung-mass', 'halfcar', 'lab-v1',
        'lab-v2', 'lab-v3', 'quarter-car'), ``force``, ``mass``,
        ``inertia``, ``stiffness``, ``suspension_damping``,
        ``axle_distance``, ``unsprung_mass``, ``tyre_stiffness``,
        ``tyre_damping``. Crossing: ``speed`` (m/s), ``road`` ('smooth' or
        ISO class 'A' ... 'H'), ``seed``, ``road_file``, ``approach`` (m),
        ``dt`` (s), ``fs`` (Hz). Repeatable options take a list, e.g.
        ``damage=['element:7.7:0.1', 'element:3:0.2']`` or
        ``traffic=['halfcar:0:10', 'sprung-mass:-20:12']`` (several
        vehicles in one event, with ``run_out`` in m).

    Returns
    -------
    dict of str to ndarray
        The CSV's columns, float64, in its order: ``t`` (s), ``x_front``
        (m), ``mid_disp`` (m), ``mid_acc`` (m/s²), ``axleN_acc`` (m/s²),
        ``axleN_force`` (N), ``roadN_m`` (m), ``roadN_rate_m_s`` (m/s); with
        ``traffic``, ``t``, ``mid_disp``, ``mid_acc`` and per vehicle k
        ``vk_x_front`` and per axle i ``vk_axlei_acc``, ``vk_axlei_force``,
        ``vk_roadi_m``, ``vk_roadi_rate_m_s``, ``vk_axlei_on_road`` (1 or 0).

    Raises
    ------
    ValueError
        An option out of range, with the CLI's message.
    """
    if "out" in options:
        raise TypeError("simulate() returns the columns; it takes no 'out' option")
    return dict(_driveby.simulate(_argv(options)))


def run(study, out=None, backend="auto", progress=False, **options):
    """Runs a study file, as ``driveby run``; returns its summary.

    Parameters
    ----------
    study : str or path
        The study file (TOML; format in docs/studies.md).
    out : str or path, optional
        Output folder (default ``out/<study name>``, as the CLI). Running
        into the same folder again resumes.
    backend : {'auto', 'cpu', 'gpu'}, optional
        Transform backend.
    progress : bool or callable, optional
        True: a progress bar over the crossings (tqdm's where installed, a
        widget in Jupyter; else a line on stderr); a callable is called as
        ``progress(done, total)`` every 50 ms while the run works.
    **options
        Further options of ``driveby run`` (e.g. ``jobs``, ``runs``,
        ``force``), ``-`` written ``_``.

    Returns
    -------
    dict of str to ndarray
        ``summary.csv``'s columns in order: float64 where every value is a
        number (an empty cell NaN), else str. :func:`load` reads the whole
        folder (DataFrames, maps).
    dict
        With ``check=True``: the check's report (``kind`` 'check',
        ``valid``, ``scenarios``, ``jobs``, ``crossings``, ``steps``,
        ``memory_bytes``, ``budget_bytes``, ``eta_s``, ``threads``); nothing
        is written. With ``vbi_only=True``: the crossings and their rate
        (``kind`` 'vbi-only', ``crossings``, ``wall_s``,
        ``crossings_per_s``, ``threads``); nothing is written.

    Raises
    ------
    ValueError
        A bad study file or option, with the CLI's message.
    KeyboardInterrupt
        Ctrl-C while it runs: the run stops after its current chunk, commits
        nothing, keeps its finished work staged and releases the folder's
        lock; the same call resumes.
    """
    study = _os.fspath(study)
    if out is None:
        out = _os.path.join("out", _driveby.study_name(study))
    out = _os.fspath(out)
    from ._study import progress_callback

    cb, close = progress_callback(progress)
    try:
        report = _driveby.run([study] + _argv(dict(out=out, backend=backend, **options)), cb)
    finally:
        close()
    if report["kind"] != "run" or options.get("shard"):
        return report
    return _read_columns(_os.path.join(out, "summary.csv"))



