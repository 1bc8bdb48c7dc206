#!/usr/bin/env bash
# Runs every test of the repository: formatting and lints, the Rust test suite (release mode:
# the integration tests run the real meshes), then the Python package (built and installed
# into a virtual environment) with pytest and mypy's stubtest, and the viewer's end-to-end tests
# in headless Chromium.
#
# Needs: a Rust toolchain (cargo, with rustfmt and clippy) and Python >= 3.9 with venv; the
# Python packages come from the package registry, Chromium from apt-get (as root).
set -euo pipefail
cd "$(dirname "$0")/.."

# The Python side of the tests lives in one virtual environment (created once, reused): the
# Rust suite's cross-check against pymeshlab runs there too, and must not be skipped.
venv="${VSAMESH_VENV:-$PWD/target/python-venv}"
if [ ! -x "$venv/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check pymeshlab
export VSAMESH_VENV="$venv" VSAMESH_PYTHON="$venv/bin/python" VSAMESH_REQUIRE_PYMESHLAB=1

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets --release -- -D warnings
echo "== cargo test"
cargo test --workspace --release
echo "== viewer in a browser"
# `vsamesh view` end to end in headless Chromium: Debian's browser (never one that a tool
# downloads), driven by Playwright; the tests fail with a clear message if it is missing.
if [ ! -x /usr/bin/chromium ] && command -v apt-get >/dev/null; then
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } \
    || echo "warning: could not install chromium with apt-get"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check playwright pytest
cargo build --release -p vsamesh-cli
"$venv/bin/python" -m pytest -q crates/vsamesh-cli/tests/browser
echo "== python"
bash crates/vsamesh-py/scripts/test.sh
