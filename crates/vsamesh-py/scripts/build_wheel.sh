#!/usr/bin/env bash
# Builds the vsamesh wheel that is shipped: one abi3 wheel (CPython >= 3.9) for manylinux_2_28
# x86_64 (glibc >= 2.28), compiled with the workspace's `dist` profile (release without debug
# info). Linking goes through zig (the `ziglang` package from the Python package index) so the
# wheel meets manylinux_2_28 whatever the build machine's glibc; maturin checks the result
# (auditwheel rules) before it writes it.
#
# Needs: Python >= 3.9 with venv, a Rust toolchain (cargo), the package registries.
# Usage: crates/vsamesh-py/scripts/build_wheel.sh [OUT_DIR]   (default: target/wheels)
# Environment:
#   PYTHON         interpreter that creates the build venv (default: python3)
#   VSAMESH_BUILD_VENV  the build venv, created if missing and reused
#                  (default: target/wheel-build-venv)
# Prints the path of the wheel on its last line.
set -euo pipefail

crate="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
repo="$(cd "$crate/../.." && pwd)"
out="${1:-$repo/target/wheels}"
venv="${VSAMESH_BUILD_VENV:-$repo/target/wheel-build-venv}"

if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "maturin>=1.9.4,<2" ziglang

mkdir -p "$out"
# maturin finds zig through `python -m ziglang` of the interpreter it runs under
PATH="$venv/bin:$PATH" "$venv/bin/maturin" build \
    --manifest-path "$crate/Cargo.toml" \
    --profile dist \
    --compatibility manylinux_2_28 --zig \
    --out "$out" >&2
wheel="$(ls -t "$out"/vsamesh-*.whl | head -1)"
case "$wheel" in
    *-abi3-manylinux_2_28_x86_64.whl) ;;
    *) echo "unexpected wheel tag: $wheel" >&2; exit 1 ;;
esac
echo "$wheel"
