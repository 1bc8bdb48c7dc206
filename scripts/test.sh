#!/usr/bin/env bash
# Runs every test of the repository: formatting and lints, the Rust test suite (release mode:
# the integration tests run the real meshes), then the Python package (built and installed
# into a virtual environment) with pytest and mypy's stubtest.
#
# Needs: a Rust toolchain (cargo, with rustfmt and clippy) and Python >= 3.9 with venv; the
# Python packages come from the package registry.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets --release -- -D warnings
echo "== cargo test"
cargo test --workspace --release
if [ -f crates/vsamesh-py/scripts/test.sh ]; then
  echo "== python"
  bash crates/vsamesh-py/scripts/test.sh
fi
