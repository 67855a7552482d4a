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

if [ -d tests/python ]; then
  echo "== Python: build the wheel into a virtual environment and run pytest"
  python3 -m venv .venv
  # shellcheck disable=SC1091
  . .venv/bin/activate
  python -m pip install --quiet --upgrade pip
  python -m pip install --quiet maturin pytest numpy mypy
  python -m pip install --quiet --force-reinstall --no-deps .
  python -m pip install --quiet .[test]
  cd tests/python
  python -m pytest -q
fi
