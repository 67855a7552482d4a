#!/usr/bin/env bash
# Installs what the tests need and runs every test: Rust (unit, integration,
# property, doc) and Python (pytest against the installed wheel).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust: format, lints, tests"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo test --workspace --exclude gm-py --quiet
scripts/browser-test.sh

echo "== Python: build the wheel into a virtual environment and run pytest"
# The tests compare with the CLI: a dev build of gm, quick after the tests above.
cargo build -p gm-cli --quiet
python3 -m venv .venv
# shellcheck disable=SC1091
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
# Uninstalling first makes pip build this tree even when the version is
# unchanged. maturin builds the wheel in the dev profile (dependencies and
# gm-core optimised, see Cargo.toml) into the same target folder as the
# tests, so it reuses their artifacts instead of compiling everything again
# with release's link-time optimisation (the tests then run with debug
# assertions on); --strip drops the debug information from the library.
python -m pip uninstall --quiet --yes graspless 2>/dev/null || true
MATURIN_PEP517_ARGS="--profile dev --strip" CARGO_TARGET_DIR="$PWD/target" \
    python -m pip install --quiet ".[test,dask,sim]"
# From tests/python, `import graspless` finds the installed package, not python/.
export GM="$PWD/target/debug/gm"
cd tests/python
python -m pytest -q
