#!/usr/bin/env python3
"""How far PyWavelets' own float32 path is from its float64 path.

For float32 input `pywt.cwt` builds its filter indices in float32 and shifts
some kernels; docs/cwt.md states the size of that error, measured here:
the worst row-relative error max|c32 - c64| / max|c64| over every scale row,
for white-noise signals of 256, 1024 and 4096 samples (seeds 0-2), 32
geometric scales from 1 to min(256, n/4), the input rounded to float32 first
(so both paths see the same numbers). Prints PyWavelets' version from its
package metadata (pywt 1.9.0's own `__version__` string reads 1.8.0).

    python3 scripts/pywt-f32-error.py      # needs numpy and PyWavelets
"""
import importlib.metadata

import numpy as np
import pywt

print(f"PyWavelets {importlib.metadata.version('PyWavelets')}, numpy {np.__version__}")
worst = {}
for seed in range(3):
    rng = np.random.default_rng(seed)
    for n in (256, 1024, 4096):
        x32 = rng.standard_normal(n).astype(np.float32)
        scales = np.geomspace(1.0, min(256.0, n / 4), 32)
        for w in ["morl", "mexh", "gaus1", "gaus4", "gaus8"]:
            c64, _ = pywt.cwt(x32.astype(np.float64), scales, w)
            c32, _ = pywt.cwt(x32, scales, w)
            e = np.abs(c32 - c64).max(axis=-1) / np.abs(c64).max(axis=-1)
            k = int(np.argmax(e))
            if e[k] > worst.get(w, (0.0,))[0]:
                worst[w] = (float(e[k]), float(scales[k]), n, seed, float(np.median(e)))
for w, (e, s, n, seed, med) in worst.items():
    print(f"{w}: worst row {e:.2e} at scale {s:.1f} (n {n}, seed {seed}); median row of that case {med:.1e}")
