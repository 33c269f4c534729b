#!/usr/bin/env bash
# The test command (README "Quick start"; what .ci/run calls): the Rust
# tests, then the Python package's tests against the CLI just built.
#
# The Python part makes a virtual environment in target/py-venv (once),
# installs what the tests need (crates/fogkit-py/tests/requirements.txt),
# builds the package into it (`maturin develop --release`) and runs pytest
# on crates/fogkit-py/tests with the debug `fogkit` binary that
# `cargo test` built (the tests compare its outputs with the package's).
# FOGKIT_SKIP_PYTHON=1 runs the Rust tests only.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
if [ "${FOGKIT_SKIP_PYTHON:-0}" = 1 ]; then
    exit 0
fi
echo "== Python package (crates/fogkit-py): build and pytest"
PY=${PYTHON:-python3}
VENV=target/py-venv
if [ ! -x "$VENV/bin/python" ]; then
    "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r crates/fogkit-py/tests/requirements.txt
# maturin finds the virtual environment through VIRTUAL_ENV
VIRTUAL_ENV="$PWD/$VENV" PATH="$PWD/$VENV/bin:$PATH" \
    maturin develop --release --quiet -m crates/fogkit-py/Cargo.toml
cargo build --quiet -p fogkit-cli   # the binary the tests compare with (built by cargo test)
FOGKIT_BIN="$PWD/target/debug/fogkit" "$VENV/bin/python" -m pytest -q crates/fogkit-py/tests
