#!/usr/bin/env bash
# Runs the structured fuzz generators for as many cases as asked:
# scripts/fuzz.sh [CASES per generator, default 100000]. The generators are
# those of crates/sdfray/tests/fuzz.rs (expressions, .vm files, scenes) and
# crates/sdfray-grid/tests/fuzz.rs (mesh, .sdfgrid and .npy files).
# The test suite runs them with 48 cases each.
set -euo pipefail
cd "$(dirname "$0")/.."
export PROPTEST_CASES="${1:-100000}"
cargo test --release -p sdfray --test fuzz -- --nocapture
cargo test --release -p sdfray-grid --test fuzz -- --nocapture
