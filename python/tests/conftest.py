"""Shared helpers of the driveby Python tests (run by scripts/python-check.sh)."""
import os
import shutil

import numpy as np
import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def row_error(want, got, floor=0.0):
    """Largest over rows (last axis) of max|got - want| / max(max|want row|, floor)."""
    want = np.asarray(want, dtype=np.complex128 if np.iscomplexobj(want) else np.float64)
    got = np.asarray(got, dtype=want.dtype)
    err = np.abs(got - want).max(axis=-1)
    peak = np.maximum(np.abs(want).max(axis=-1), floor)
    return float(np.max(np.where(peak > 0, err / np.where(peak > 0, peak, 1), err)))


@pytest.fixture(scope="session")
def driveby_bin():
    """The CLI binary the round-trip tests compare with: $DRIVEBY_BIN, else
    target/debug/driveby (built by `cargo test`), else target/release."""
    for p in [os.environ.get("DRIVEBY_BIN"),
              os.path.join(REPO, "target", "debug", "driveby"),
              os.path.join(REPO, "target", "release", "driveby"),
              shutil.which("driveby")]:
        if p and os.path.exists(p):
            return p
    pytest.fail("no driveby binary: build it (cargo build) or set DRIVEBY_BIN")


def under_ci():
    v = os.environ.get("CI", "").strip()
    return v != "" and v.lower() not in ("false", "0")
