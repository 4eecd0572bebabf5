#!/usr/bin/env bash
# Runs every check of the project: formatting, lints, Rust tests, Python tests.
# The same script runs in CI (.ci/run) and on a developer machine.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets --locked -- -D warnings
echo "== cargo test"
cargo test --workspace --locked

if [ -f pyproject.toml ]; then
  echo "== python package"
  python3 -m venv .venv
  # shellcheck disable=SC1091
  . .venv/bin/activate
  python -m pip install --quiet --upgrade pip
  python -m pip install --quiet -r python/requirements-test.txt
  # Builds the abi3 wheel in release mode (maturin) and installs it, replacing
  # any editable `maturin develop` install of the checkout.
  python -m pip install --quiet .
  # Tests import the installed package, never the sources in python/.
  python -m pytest -q python/tests
  # Types: the Python modules are annotated inline, the native module has
  # stubs (python/sdfray/_native.pyi). stubtest checks every module of the
  # installed package against its types; mypy checks them all, strictly.
  python -m mypy.stubtest sdfray --allowlist python/stubtest-allowlist.txt
  python -m mypy --strict python/sdfray
fi
echo "== all checks passed"
