#!/usr/bin/env bash
# The Python package's check (issue 12): builds the wheel of python/, installs
# it into a fresh virtual environment with numpy, PyWavelets 1.9.0 and
# statsmodels 0.15.0 from PyPI (and pandas, xarray, matplotlib for
# driveby.load and the plot helpers, nbclient and ipykernel for the
# notebook examples/monte_carlo.ipynb), and
# runs python/tests (agreement with pywt.cwt, errors, the modes/simulate/run
# round trip against the CLI binary, the POD fits against statsmodels, and
# load() against the files a shipped study wrote).
#
# Usage (repository root, after `cargo test`, which builds target/debug/driveby):
#
#     bash scripts/python-check.sh
#
# The wheel is built with the dev profile into the root target/ (python/
# Cargo.toml mirrors the root's profiles), so it reuses much of what `cargo
# test` compiled; `pip install ./python` (the README's command) builds the
# optimised release wheel instead. Set PYTHON to choose the interpreter.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
python=${PYTHON:-python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

start=$(date +%s)
"$python" -m venv "$work/venv"
py="$work/venv/bin/python"
"$py" -m pip install -q --upgrade pip
"$py" -m pip install -q numpy "PyWavelets==1.9.0" "statsmodels==0.15.0" pandas xarray matplotlib nbclient nbformat ipykernel pytest "maturin>=1.7,<2"
echo "python-check: venv ready ($(( $(date +%s) - start )) s): $("$py" -c 'import importlib.metadata as m, sys; print("Python", sys.version.split()[0], *(f"{p} {m.version(p)}" for p in ("numpy", "PyWavelets", "statsmodels", "pandas", "xarray", "matplotlib", "nbclient", "ipykernel")))')"

cargo fmt --manifest-path python/Cargo.toml -- --check
CARGO_TARGET_DIR="$root/target" "$work/venv/bin/maturin" build --profile dev \
    -m python/Cargo.toml -i "$py" -o "$work/wheels" --locked --quiet
echo "python-check: wheel built ($(( $(date +%s) - start )) s)"
"$py" -m pip install -q --no-deps "$work"/wheels/driveby-*.whl

# The round-trip tests compare with the CLI binary of this checkout.
export DRIVEBY_BIN=${DRIVEBY_BIN:-$root/target/debug/driveby}
[ -x "$DRIVEBY_BIN" ] || cargo build --bin driveby
# Run from outside the tree so that `import driveby` is the installed wheel.
(cd "$work" && "$py" -m pytest -q -p no:cacheprovider "$root/python/tests")
echo "python-check: done in $(( $(date +%s) - start )) s"
