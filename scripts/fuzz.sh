#!/usr/bin/env bash
# Runs the structured fuzz generators (crates/sdfray/tests/fuzz.rs) for as
# many cases as asked: scripts/fuzz.sh [CASES per generator, default 100000].
# The test suite runs them with 48 cases each.
set -euo pipefail
cd "$(dirname "$0")/.."
PROPTEST_CASES="${1:-100000}" cargo test --release -p sdfray --test fuzz -- --nocapture
