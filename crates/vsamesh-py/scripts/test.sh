#!/usr/bin/env bash
# Builds the vsamesh wheel once (scripts/build_wheel.sh: abi3, manylinux_2_28, the `dist`
# profile), installs that wheel into the test virtual environment, then runs the tests:
# pytest, which includes mypy.stubtest, the docstring and README examples, the comparison with
# the Rust library, the reader table (trimesh, open3d, pymeshlab, pygltflib) and the same wheel
# installed into a fresh venv with no Rust on PATH (tests/test_wheel.py, via VSAMESH_WHEEL).
#
# Needs: Python >= 3.9 with venv, a Rust toolchain (cargo), access to the package registries.
# Usage: crates/vsamesh-py/scripts/test.sh [extra pytest arguments]
# Environment:
#   PYTHON        interpreter that creates the venvs (default: python3)
#   VSAMESH_VENV  test venv, created if missing and reused (default: target/python-venv)
set -euo pipefail

crate="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
repo="$(cd "$crate/../.." && pwd)"
venv="${VSAMESH_VENV:-$repo/target/python-venv}"

if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
py="$venv/bin/python"
export PIP_DISABLE_PIP_VERSION_CHECK=1

# open3d, pymeshlab, pygltflib: the readers of the interop table (open3d has x86_64 wheels for
# CPython 3.8-3.12); dask[distributed], pyarrow, tqdm: the batch engines, Parquet table and
# progress bar (tests/test_batch.py runs a real local Dask cluster)
"$py" -m pip install --quiet numpy trimesh pytest mypy open3d pymeshlab pygltflib "dask[distributed]" pyarrow tqdm

wheel="$(bash "$crate/scripts/build_wheel.sh" "$repo/target/wheels" | tail -1)"
# --force-reinstall: the version does not change between builds of a working tree
"$py" -m pip install --quiet --force-reinstall --no-deps "$wheel"
export VSAMESH_WHEEL="$wheel"

cd "$crate"
"$py" -m pytest tests "$@"
