"""driveby.cwt against pywt.cwt itself (PyWavelets 1.9.0, the installed one).

Tolerances (max over rows of max|driveby - pywt| / max|pywt row|):
- float64: 1e-12 (the issue's target; measured up to ~3e-13 here: both
  sides are float64 sums of up to thousands of terms in different orders);
- float32 input: driveby's float32 output against pywt's *float64* result
  on the same (float32-representable) input, 1e-5 (target; measured
  ~5e-7: f32 rounding of input, taps and FFT). pywt's own float32 path
  rounds its table to float32 and is up to 5e-2 (morl) off its float64 result
  (scripts/pywt-f32-error.py, docs/cwt.md), so it
  is not the reference.
"""
import importlib.metadata
import threading
import time

import numpy as np
import pytest
import pywt

import driveby
from conftest import row_error, under_ci

F64_TOL = 1e-12
F32_TOL = 1e-5
WAVELETS = ["morl", "mexh"] + [f"gaus{k}" for k in range(1, 9)]


def test_versions_are_pinned():
    assert importlib.metadata.version("PyWavelets") == "1.9.0"
    assert driveby.wavelist() == WAVELETS


def signal(rng, shape):
    return rng.standard_normal(shape) + 0.3 * np.sin(np.arange(shape[-1]) * 0.07)


def scales_for(wavelet):
    """From the smallest scale pywt accepts to filters far longer than the signals."""
    smallest = 0.1 if wavelet.startswith("gaus") else 0.0625
    return np.concatenate([[smallest, 0.5, 1.0], np.geomspace(1.7, 300.0, 13)])


@pytest.mark.parametrize("wavelet", WAVELETS)
@pytest.mark.parametrize("precision", [10, 12])
def test_every_wavelet_and_precision(wavelet, precision):
    rng = np.random.default_rng(1000 * precision + WAVELETS.index(wavelet))
    scales = scales_for(wavelet)
    # Lengths: odd, prime, a power of two, long; shorter ones in the next test.
    for n in [99, 257, 1024, 3001]:
        x = signal(rng, (2, n))
        want, wf = pywt.cwt(x, scales, wavelet, precision=precision)
        got, gf = driveby.cwt(x, scales, wavelet, precision=precision)
        assert got.shape == want.shape and got.dtype == np.float64
        assert got.flags.c_contiguous
        e = row_error(want, got)
        assert e <= F64_TOL, f"{wavelet} p{precision} n{n}: f64 {e:.2e}"
        np.testing.assert_array_equal(gf, wf)
        x32 = x.astype(np.float32)
        want64, _ = pywt.cwt(x32.astype(np.float64), scales, wavelet, precision=precision)
        got32, _ = driveby.cwt(x32, scales, wavelet, precision=precision)
        assert got32.dtype == np.float32
        e32 = row_error(want64, got32)
        assert e32 <= F32_TOL, f"{wavelet} p{precision} n{n}: f32 {e32:.2e}"


def reference_row(x, scale, wavelet, precision):
    """pywt.cwt's formula (same float64 filter) evaluated in extended
    precision (np.longdouble): conv, -sqrt(a)·diff, centred trim."""
    int_psi, grid = pywt.integrate_wavelet(wavelet, precision=precision)
    step = grid[1] - grid[0]
    j = (np.arange(scale * (grid[-1] - grid[0]) + 1) / (scale * step)).astype(int)
    h = int_psi[j[j < int_psi.size]][::-1].astype(np.longdouble)
    conv = np.convolve(x.astype(np.longdouble), h)
    coef = -np.sqrt(np.longdouble(scale)) * np.diff(conv)
    d = (coef.size - x.size) / 2
    return coef[int(np.floor(d)):coef.size - int(np.ceil(d))]


@pytest.mark.parametrize("wavelet", ["morl", "mexh", "gaus1", "gaus4"])
def test_short_signals_against_an_extended_precision_reference(wavelet):
    """Signals far shorter than the filter (5 samples, 3001 taps): pywt's
    conv-then-diff cancels there (its own error reaches ~4e-12 of the row
    maximum), so the reference is its formula in extended precision, which
    driveby must meet to 1e-12 (measured ~1e-15); pywt within 1e-10. Rows
    that cancel to rounding noise (|W| ~ 1e-17 for a single sample and an
    antisymmetric filter) are measured against 1e-4 of the largest row."""
    rng = np.random.default_rng(77 + WAVELETS.index(wavelet))
    for n in [1, 2, 5, 17]:
        x = signal(rng, (n,))
        got, _ = driveby.cwt(x, scales_for(wavelet), wavelet)
        want, _ = pywt.cwt(x, scales_for(wavelet), wavelet)
        ref = np.array([reference_row(x, a, wavelet, 12) for a in scales_for(wavelet)])
        ref = ref.astype(np.float64)
        floor = 1e-4 * np.abs(ref).max()
        assert row_error(ref, got, floor) <= F64_TOL, n
        assert row_error(ref, want, floor) <= 1e-10, n


@pytest.mark.parametrize("precision", [1, 4, 8, 14, 16])
def test_other_precisions_and_their_frequencies(precision):
    rng = np.random.default_rng(precision)
    x = signal(rng, (300,))
    scales = np.geomspace(1.0, 50.0, 7)
    for w in WAVELETS:
        want, wf = pywt.cwt(x, scales, w, sampling_period=0.01, precision=precision)
        got, gf = driveby.cwt(x, scales, w, sampling_period=0.01, precision=precision)
        assert row_error(want, got) <= F64_TOL, (w, precision)
        np.testing.assert_array_equal(gf, wf)
        assert driveby.central_frequency(w, precision) == pywt.central_frequency(w, precision)


@pytest.mark.parametrize("shape,axis", [((3, 4, 200), -1), ((3, 4, 200), 0), ((3, 200, 4), 1),
                                        ((200, 3), 0), ((2, 1, 3, 50), 2), ((7,), 0)])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_nd_shapes_and_axes(shape, axis, dtype):
    rng = np.random.default_rng(len(shape) * 10 + axis)
    x = signal(rng, shape).astype(dtype)
    scales = np.geomspace(0.8, 40.0, 9)
    want, wf = pywt.cwt(x.astype(np.float64), scales, "morl", axis=axis)
    got, gf = driveby.cwt(x, scales, "morl", axis=axis)
    assert got.shape == want.shape == (len(scales),) + shape
    assert got.dtype == dtype and got.flags.c_contiguous
    tol = F64_TOL if dtype == np.float64 else F32_TOL
    # Row error along the transformed axis.
    ax = (axis % len(shape)) + 1
    e = row_error(np.moveaxis(want, ax, -1), np.moveaxis(got, ax, -1))
    assert e <= tol, f"{shape} axis {axis}: {e:.2e}"
    np.testing.assert_array_equal(gf, wf)


def test_dtypes_like_pywt():
    rng = np.random.default_rng(5)
    x = signal(rng, (120,))
    sc = [1, 2, 5, 20]  # int scales
    cases = {
        "int": (rng.integers(-5, 5, 120), np.float64),
        "list": (list(x), np.float64),
        "float16": (x.astype(np.float16), np.float32),
        "complex128": (x + 1j * x[::-1], np.complex128),
        "complex64": ((x + 1j * x[::-1]).astype(np.complex64), np.complex64),
    }
    for name, (data, dt) in cases.items():
        want, wf = pywt.cwt(data, sc, "mexh")
        got, gf = driveby.cwt(data, sc, "mexh")
        assert got.dtype == dt == want.dtype, name
        ref, _ = pywt.cwt(np.asarray(data).astype(np.complex128 if dt in (np.complex64, np.complex128)
                                                  else np.float64), sc, "mexh")
        tol = F64_TOL if dt in (np.float64, np.complex128) else F32_TOL
        assert row_error(ref, got) <= tol, name
        np.testing.assert_array_equal(gf, wf)
    # Scalar scale and float32 scales give pywt's frequencies too.
    for sc in [3.0, np.float32(2.5), np.array([1.5, 4.0], dtype=np.float32)]:
        want, wf = pywt.cwt(x, sc, "gaus2", sampling_period=0.5)
        got, gf = driveby.cwt(x, sc, "gaus2", sampling_period=0.5)
        assert got.shape == want.shape
        np.testing.assert_array_equal(gf, wf)
        assert gf.dtype == wf.dtype


def test_non_contiguous_and_fortran_inputs():
    rng = np.random.default_rng(9)
    x = np.asfortranarray(signal(rng, (4, 333)))
    sc = np.geomspace(1, 64, 6)
    want, _ = pywt.cwt(x, sc, "morl")
    for data in [x, x[:, ::2], x[::-1]]:
        want, _ = pywt.cwt(data, sc, "morl")
        got, _ = driveby.cwt(data, sc, "morl")
        assert row_error(want, got) <= F64_TOL


def test_methods_give_the_same_numbers():
    rng = np.random.default_rng(2)
    x = signal(rng, (2, 777))
    sc = np.geomspace(1, 200, 12)
    a, _ = driveby.cwt(x, sc, "morl", method="conv")
    b, _ = driveby.cwt(x, sc, "morl", method="fft")
    np.testing.assert_array_equal(a, b)
    want, _ = pywt.cwt(x, sc, "morl", method="fft")
    assert row_error(want, a) <= F64_TOL


def test_empty_batch():
    got, f = driveby.cwt(np.zeros((0, 50)), [1.0, 2.0])
    want, wf = pywt.cwt(np.zeros((0, 50)), [1.0, 2.0], "morl")
    assert got.shape == want.shape == (2, 0, 50)


def test_gil_is_released():
    """A Python thread keeps running while a long transform runs."""
    x = np.random.default_rng(0).standard_normal((64, 8192)).astype(np.float32)
    sc = np.geomspace(4, 160, 128)
    driveby.cwt(x[:1], sc)  # plan built once
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    for _ in range(3):
        driveby.cwt(x, sc)
    t1 = time.perf_counter()
    done.set()
    t.join()
    during = [v for v in ticks if t0 < v < t1]
    # With the GIL held through the transform, the counter would stall for
    # its whole duration (only the interpreter's 5 ms switch points remain).
    assert len(during) > 1000, f"{len(during)} ticks in {t1 - t0:.3f} s"


def _gpu_available():
    try:
        driveby.cwt(np.ones(8), [1.0], backend="gpu")
        return True
    except (ValueError, RuntimeError) as e:
        return str(e)


def test_gpu_backend_matches_pywt():
    ok = _gpu_available()
    if ok is not True:
        if under_ci():
            pytest.fail(f"no GPU adapter under CI: {ok}")
        pytest.skip(f"no GPU adapter: {ok}")
    rng = np.random.default_rng(4)
    x = signal(rng, (3, 500)).astype(np.float32)
    sc = np.geomspace(0.5, 100, 10)
    for w in ["morl", "mexh", "gaus3", "cmor1.5-1.0", "cmor0.7-2.5"]:
        want, _ = pywt.cwt(x.astype(np.float64), sc, w)
        got, _ = driveby.cwt(x, sc, w, backend="gpu")
        assert got.dtype == (np.complex64 if w.startswith("cmor") else np.float32)
        # f32 arithmetic on the device (as the Rust GPU golden tests: 1e-4).
        assert row_error(want, got) <= 1e-4, w
    got, _ = driveby.cwt(x, sc, "morl", backend="auto")
    assert row_error(pywt.cwt(x.astype(np.float64), sc, "morl")[0], got) <= 1e-4


def test_recycled_output_buffers_stay_independent():
    """Outputs live in buffers recycled from freed results: a result kept
    alive is never overwritten, results are writeable, and a recycled
    buffer gives the same numbers as a fresh one."""
    rng = np.random.default_rng(12)
    x1, x2 = signal(rng, (4, 500)), signal(rng, (4, 500))
    sc = np.geomspace(1, 80, 10)
    a, _ = driveby.cwt(x1, sc)
    keep = a.copy()
    for _ in range(6):  # more results than the pool keeps, freed at once
        b, _ = driveby.cwt(x2, sc)
        del b
    c, _ = driveby.cwt(x1, sc)
    np.testing.assert_array_equal(a, keep)
    np.testing.assert_array_equal(c, keep)
    assert a.flags.writeable and c.flags.c_contiguous
    c[...] = 0.0
    np.testing.assert_array_equal(a, keep)
    # Different sizes and dtypes draw from the same pool.
    small, _ = driveby.cwt(x1[:, :100].astype(np.float32), sc[:3])
    want, _ = pywt.cwt(x1[:, :100].astype(np.float32).astype(np.float64), sc[:3], "morl")
    assert row_error(want, small) <= F32_TOL


def test_the_gpu_probe_prints_nothing_on_a_headless_machine():
    """Issue 28: Mesa's Vulkan drivers printed "XDG_RUNTIME_DIR is invalid or
    not set" twice per ``cwt(..., backend='auto')`` call where the variable is
    unset; the package sets it at import, as the CLI does."""
    import os
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k != "XDG_RUNTIME_DIR"}
    code = ("import numpy, driveby\n"
            "for _ in range(2):\n"
            "    driveby.cwt(numpy.sin(numpy.arange(256) / 7.0), [2.0, 8.0], 'morl', backend='auto')\n")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "XDG_RUNTIME_DIR" not in r.stderr, r.stderr


COMPLEX = ["cmor1.5-1.0", "cmor0.7-2.5", "cmor2-0.8", "shan1.5-1.0", "shan0.3-0.7",
           "fbsp2-1.0-0.5", "fbsp3-0.4-1.25", "fbsp1-1.5-1.0"]


@pytest.mark.parametrize("wavelet", COMPLEX)
@pytest.mark.parametrize("precision", [10, 12])
def test_every_complex_wavelet_and_precision(wavelet, precision):
    """Complex wavelets against pywt.cwt's complex128 output: the same
    tolerances per row (modulus of the difference over the row's largest
    modulus), the same frequencies, complex64 for float32 data as pywt."""
    rng = np.random.default_rng(7000 * precision + COMPLEX.index(wavelet))
    scales = np.concatenate([[0.0625, 0.5, 1.0], np.geomspace(1.7, 300.0, 13)])
    for n in [99, 257, 1024, 3001]:
        x = signal(rng, (2, n))
        want, wf = pywt.cwt(x, scales, wavelet, precision=precision)
        got, gf = driveby.cwt(x, scales, wavelet, precision=precision)
        assert want.dtype == np.complex128
        assert got.shape == want.shape and got.dtype == np.complex128
        assert got.flags.c_contiguous
        e = row_error(want, got)
        assert e <= F64_TOL, f"{wavelet} p{precision} n{n}: f64 {e:.2e}"
        np.testing.assert_array_equal(gf, wf)
        x32 = x.astype(np.float32)
        want64, _ = pywt.cwt(x32.astype(np.float64), scales, wavelet, precision=precision)
        got32, _ = driveby.cwt(x32, scales, wavelet, precision=precision)
        assert got32.dtype == pywt.cwt(x32, scales[:2], wavelet, precision=precision)[0].dtype
        assert got32.dtype == np.complex64
        e32 = row_error(want64, got32)
        assert e32 <= F32_TOL, f"{wavelet} p{precision} n{n}: f32 {e32:.2e}"
    assert driveby.central_frequency(wavelet, precision) == pywt.central_frequency(wavelet, precision)


def test_complex_wavelets_on_other_axes_complex_data_and_wavelet_objects():
    rng = np.random.default_rng(11)
    sc = np.geomspace(1.0, 60.0, 7)
    x = signal(rng, (3, 200, 2))
    want, _ = pywt.cwt(x, sc, "cmor1.5-1.0", axis=1)
    got, _ = driveby.cwt(x, sc, "cmor1.5-1.0", axis=1)
    assert got.shape == want.shape and got.flags.c_contiguous
    assert row_error(np.moveaxis(want, 2, -1), np.moveaxis(got, 2, -1)) <= F64_TOL
    # Complex data with a complex wavelet: pywt's complex convolution.
    z = signal(rng, (2, 300)) + 1j * signal(rng, (2, 300))
    want, _ = pywt.cwt(z, sc, "fbsp2-1.0-0.5")
    got, _ = driveby.cwt(z, sc, "fbsp2-1.0-0.5")
    assert got.dtype == want.dtype == np.complex128
    assert row_error(want, got) <= F64_TOL
    # pywt.ContinuousWavelet objects, by family and parameters, also when
    # the parameters were set after construction.
    y = signal(rng, (2, 400))
    for name in ["morl", "gaus3", "cmor0.7-2.5", "shan1.5-1.0", "fbsp3-0.4-1.25"]:
        w = pywt.ContinuousWavelet(name)
        want, wf = pywt.cwt(y, sc, w)
        got, gf = driveby.cwt(y, sc, w)
        assert row_error(want, got) <= F64_TOL, name
        np.testing.assert_array_equal(gf, wf)
        assert driveby.central_frequency(w) == pywt.central_frequency(w, 12)
    w = pywt.ContinuousWavelet("cmor1.5-1.0")
    w.bandwidth_frequency = 0.9
    w.center_frequency = 1.7
    assert row_error(pywt.cwt(y, sc, w)[0], driveby.cwt(y, sc, w)[0]) <= F64_TOL
    w = pywt.ContinuousWavelet("cmor1.5-1.0")
    w.lower_bound = -4
    with pytest.raises(ValueError, match=r"invalid wavelet = .*support"):
        driveby.cwt(y, sc, w)
    with pytest.raises(TypeError, match="pywt.ContinuousWavelet"):
        driveby.cwt(y, sc, pywt.Wavelet("db2"))


@pytest.mark.parametrize("name,says", [
    ("cmor", "cmor1.0-0.5"), ("shan", "shan0.5-1.0"), ("fbsp", "fbsp2-1.0-0.5"),
    ("cmor1.5", "cmorB-C"), ("cmor0-1", "> 0"), ("fbsp0-1-1", "integer 1"),
    ("cgau1", "cgauN is not supported"),
])
def test_bad_complex_names_are_refused_with_the_form(name, says):
    with pytest.raises(ValueError, match=r"invalid wavelet = ") as e:
        driveby.cwt(np.arange(16.0), [1.0, 2.0], name)
    assert says in str(e.value)
