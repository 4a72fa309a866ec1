#!/usr/bin/env python3
"""Writes the golden CWT fixtures of tests/cwt_golden.rs from PyWavelets.

Usage (from the repository root; needs numpy and PyWavelets 1.9.0, pinned:
its `precision` keyword and default 12 are what the fixtures record):

    python3 -m venv /tmp/fx && /tmp/fx/bin/pip install numpy PyWavelets==1.9.0
    /tmp/fx/bin/python scripts/make_cwt_fixtures.py [OUT_DIR]  # default tests/fixtures/cwt
    # optional: also check that PyWavelets 1.8.0 equals 1.9.0 with precision=10
    /tmp/fx/bin/python scripts/make_cwt_fixtures.py --check-legacy /tmp/fx18/bin/python

The Morlet cases use pywt.cwt's default precision (12). The "wavelets" set
covers every real wavelet driveby implements at precision 10 (PyWavelets
<= 1.8, MATLAB's legacy cwt), 12 (the default) and 14:
    wavelets.x.npy      float64 [signals, samples]
    wavelets.scales.npy float64 [scales]
    wavelets.pP.npy     float64 [wavelets, signals, scales, samples]
                        pywt.cwt(x, scales, name, precision=P)  (method='conv')
    wavelets.json       the wavelet order, precisions, and per (wavelet,
                        precision) pywt.central_frequency and the frequencies
                        pywt.cwt returns with sampling_period = 0.01 s
The "complex" set: the complex wavelets driveby implements (COMPLEX_WAVELETS)
on the wavelet set's signals and scales, at precision 10 and 12:
    complex.pP.npy      complex128 [wavelets, signals, scales, samples]
    complex.json        as wavelets.json

For every case NAME it writes
    NAME.x.npy      float64 [signals, samples]   the input signals
    NAME.scales.npy float64 [scales]             scales in samples
    NAME.coef.npy   float64 [signals, scales, samples]
                    pywt.cwt(x, scales, 'morl')  (method='conv', float64)
    NAME.norm.npy   same shape, of x / x.std(axis=-1, keepdims=True)  (ddof=0)
and too_small.json: for scales near PyWavelets' lower limit, whether
pywt.cwt accepts them (it raises "Selected scale of ... too small" otherwise),
plus meta.json with the package versions (from the installed packages'
metadata: the PyPI wheel of PyWavelets 1.9.0 reports pywt.__version__ ==
"1.8.0") and the precision of the Morlet cases.
"""
import importlib.metadata
import json
import os
import subprocess
import sys

import numpy as np
import pywt

WAVELETS = ["morl", "mexh"] + [f"gaus{k}" for k in range(1, 9)]
PRECISIONS = [10, 12, 14]
# The scales of the wavelet set: 0.1 is about the smallest gausN accepts
# (support width 10: a filter of 2 taps); 40 gives filters longer than the signal.
WAVELET_SCALES = [0.1, 0.7, 1.0, 2.5, 6.3, 17.0, 40.0]
# The complex set: each family, parameters that are not float32-exact
# (0.7, 0.4: PyWavelets keeps B and C in C floats), a higher spline order.
COMPLEX_WAVELETS = ["cmor1.5-1.0", "cmor0.7-2.5", "shan1.5-1.0", "fbsp2-1.0-0.5", "fbsp3-0.4-1.25"]
COMPLEX_PRECISIONS = [10, 12]


def signals(n, count, rng):
    t = np.arange(n, dtype=np.float64)
    out = [
        rng.standard_normal(n),  # white noise
        np.sin(2 * np.pi * (0.01 + 0.2 * t / max(n, 1)) * t) + 0.1 * rng.standard_normal(n),  # chirp
        3.0 + 0.5 * rng.standard_normal(n) + np.where(t > n / 2, 1.0, 0.0),  # offset + step
    ]
    return np.stack(out[:count])


def cwt_batch(x, scales):
    c, _ = pywt.cwt(x, scales, "morl", axis=-1, precision=12)  # (scales, signals, samples)
    return np.ascontiguousarray(np.transpose(c, (1, 0, 2)))


def version(dist):
    return importlib.metadata.version(dist)


def write_set(out, prefix, wavelets, precisions, x, scales):
    """One wavelet x precision set: PREFIX.pP.npy per precision (wavelets,
    signals, scales, samples) and PREFIX.json (the wavelet order, the
    precisions, each pair's pywt.central_frequency and frequencies)."""
    freqs = {}
    for p in precisions:
        coefs = []
        for w in wavelets:
            c, f = pywt.cwt(x, scales, w, sampling_period=0.01, axis=-1, precision=p)
            coefs.append(np.transpose(c, (1, 0, 2)))
            freqs[f"{w}/{p}"] = {
                "central_frequency": float(pywt.central_frequency(w, precision=p)),
                "frequencies_hz": [float(v) for v in f],
            }
        np.save(os.path.join(out, f"{prefix}.p{p}.npy"), np.ascontiguousarray(np.stack(coefs)))
    with open(os.path.join(out, f"{prefix}.json"), "w") as fh:
        json.dump({"wavelets": wavelets, "precisions": precisions,
                   "sampling_period_s": 0.01, "central": freqs}, fh, indent=1)


def wavelet_set(out):
    """The wavelet x precision fixtures (see the module docstring)."""
    rng = np.random.default_rng(20250612)
    x = signals(131, 2, rng)
    scales = np.array(WAVELET_SCALES)
    np.save(os.path.join(out, "wavelets.x.npy"), x)
    np.save(os.path.join(out, "wavelets.scales.npy"), scales)
    write_set(out, "wavelets", WAVELETS, PRECISIONS, x, scales)


def complex_set(out):
    """The complex wavelets on the wavelet set's signals and scales (see the
    module docstring): complex128 coefficients, float64 input."""
    x = np.load(os.path.join(out, "wavelets.x.npy"))
    scales = np.load(os.path.join(out, "wavelets.scales.npy"))
    write_set(out, "complex", COMPLEX_WAVELETS, COMPLEX_PRECISIONS, x, scales)


LEGACY_PROBE = """
import importlib.metadata, json, sys
import numpy as np, pywt
rng = np.random.default_rng(int(sys.argv[1]))
x = rng.standard_normal((3, 1024))
sc = np.geomspace(4.0, 160.0, 16)
for w in sys.argv[2].split(","):
    c, f = pywt.cwt(x, sc, w, axis=-1)
    np.save(sys.argv[3] + "/" + w + ".npy", c)
    np.save(sys.argv[3] + "/" + w + ".f.npy", f)
print(importlib.metadata.version("PyWavelets"))
"""


def check_legacy(python18):
    """PyWavelets 1.8.0 (run by `python18`) against this interpreter's
    PyWavelets with precision=10: bit for bit, coefficients and frequencies,
    for every wavelet on 3 seeds. Also prints how far the default (12) is."""
    import tempfile
    for seed in (1, 2, 3):
        with tempfile.TemporaryDirectory() as d:
            v18 = subprocess.run([python18, "-c", LEGACY_PROBE, str(seed), ",".join(WAVELETS), d],
                                 check=True, capture_output=True, text=True).stdout.strip()
            rng = np.random.default_rng(seed)
            x = rng.standard_normal((3, 1024))
            sc = np.geomspace(4.0, 160.0, 16)
            for w in WAVELETS:
                old = np.load(os.path.join(d, w + ".npy"))
                old_f = np.load(os.path.join(d, w + ".f.npy"))
                c10, f10 = pywt.cwt(x, sc, w, axis=-1, precision=10)
                c12, _ = pywt.cwt(x, sc, w, axis=-1)
                same = np.array_equal(old, c10) and np.array_equal(old_f, f10)
                peak = np.abs(c10).max(axis=-1)
                rel = (np.abs(c12 - c10).max(axis=-1) / peak).max(axis=-1)
                print(f"seed {seed} {w:5}: PyWavelets {v18} == {version('PyWavelets')} "
                      f"precision=10: {same}; precision 12 vs 10: worst row "
                      f"{rel.max():.2e} of the row max, rows > 10 %: {(rel > 0.1).sum()}/16")
                if not same:
                    sys.exit(f"PyWavelets {v18} differs from precision=10 for {w}, seed {seed}")


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "--check-legacy":
        check_legacy(sys.argv[2])
        return
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join("tests", "fixtures", "cwt")
    if version("PyWavelets") != "1.9.0":
        sys.exit(f"PyWavelets {version('PyWavelets')} installed; the fixtures pin 1.9.0")
    OUT = out_dir
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(20240601)
    bench = 0.8125 * 100.0 / np.geomspace(0.5, 20.0, 10)
    cases = {
        # signal shorter than every kernel (L = 17 … 641 taps)
        "short": (20, 3, np.array([1.0, 2.5, 10.0, 40.0])),
        # prime length, non-integer scales, scale 1, PyWavelets' smallest scale
        "prime": (257, 3, np.array([0.0625, 0.3, 1.0, 1.37, 3.3, 7.77, 12.5, 31.4])),
        # odd length, log-spaced non-integer scales 1 … 100
        "odd": (999, 2, np.geomspace(1.0, 100.0, 12)),
        # prime length, the benchmark's 0.5–20 Hz at fs = 100 Hz (scales 4.06 … 162.5)
        "bench": (2053, 2, bench),
        # a single sample
        "one": (1, 1, np.array([1.0, 5.0])),
    }
    for name, (n, count, scales) in cases.items():
        x = signals(n, count, rng)
        np.save(os.path.join(OUT, f"{name}.x.npy"), x)
        np.save(os.path.join(OUT, f"{name}.scales.npy"), scales)
        np.save(os.path.join(OUT, f"{name}.coef.npy"), cwt_batch(x, scales))
        if n > 1:
            xn = x / x.std(axis=-1, keepdims=True)
            np.save(os.path.join(OUT, f"{name}.norm.npy"), cwt_batch(xn, scales))
    probe = [0.03, 0.05, 0.06, 0.062, 0.0624, 0.0625, 0.063, 0.07, 0.1, 0.5, 1.0]
    accepted = []
    for a in probe:
        try:
            pywt.cwt(np.ones(8), [a], "morl")
            accepted.append(True)
        except ValueError:
            accepted.append(False)
    with open(os.path.join(OUT, "too_small.json"), "w") as f:
        json.dump({"scale": probe, "accepted": accepted}, f, indent=1)
    wavelet_set(OUT)
    complex_set(OUT)
    with open(os.path.join(OUT, "meta.json"), "w") as f:
        json.dump({"PyWavelets": version("PyWavelets"), "numpy": version("numpy"),
                   "pywt.__version__": pywt.__version__,
                   "precision": 12, "method": "conv",
                   "versions_from": "importlib.metadata",
                   "script": "scripts/make_cwt_fixtures.py"}, f, indent=1)


if __name__ == "__main__":
    main()
