#!/usr/bin/env bash
# Builds the vsamesh Python package as a user would (`pip install crates/vsamesh-py`, maturin
# from the package index as PEP 517 backend) into a virtual environment, then runs its tests:
# pytest, which includes mypy.stubtest, the docstring and README examples, and the comparison
# with the Rust library.
#
# Needs: Python >= 3.9 with venv, a Rust toolchain (cargo), access to the package registries.
# Usage: crates/vsamesh-py/scripts/test.sh [extra pytest arguments]
# Environment:
#   PYTHON        interpreter that creates the venv (default: python3)
#   VSAMESH_VENV  venv directory, created if missing and reused (default: target/python-venv)
set -euo pipefail

crate="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
repo="$(cd "$crate/../.." && pwd)"
venv="${VSAMESH_VENV:-$repo/target/python-venv}"

if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
py="$venv/bin/python"
export PIP_DISABLE_PIP_VERSION_CHECK=1

# dask[distributed], pyarrow, tqdm: the batch engines, Parquet table and progress bar
# (tests/test_batch.py runs a real local Dask cluster)
"$py" -m pip install --quiet maturin numpy trimesh pytest mypy "dask[distributed]" pyarrow tqdm
# --force-reinstall: the version does not change between builds of a working tree
"$py" -m pip install --quiet --force-reinstall --no-deps "$crate"

cd "$crate"
"$py" -m pytest tests "$@"
