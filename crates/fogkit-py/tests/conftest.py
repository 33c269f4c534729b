"""Shared fixtures: the `fogkit` binary the Python results are compared with."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


def _binary():
    env = os.environ.get("FOGKIT_BIN")
    if env:
        return Path(env)
    for profile in ("debug", "release"):
        p = ROOT / "target" / profile / "fogkit"
        if p.exists():
            return p
    return None


@pytest.fixture(scope="session")
def fogkit_bin():
    """The CLI (FOGKIT_BIN, else target/debug/fogkit, else target/release/fogkit)."""
    p = _binary()
    if p is None or not p.exists():
        pytest.fail("no fogkit binary: run `cargo build -p fogkit-cli` or set FOGKIT_BIN")
    return p


@pytest.fixture
def cli(fogkit_bin):
    """Run the CLI; returns the completed process (check=False)."""

    def run(*args, check=True):
        p = subprocess.run([str(fogkit_bin), *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"fogkit {' '.join(map(str, args))}: {p.stderr}")
        return p

    return run


def cli_error(proc):
    """The one-line message of a failed CLI run, without `error: `."""
    assert proc.returncode == 2, proc
    line = proc.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), line
    return line[len("error: "):]


def load_json(path):
    with open(path) as f:
        return json.load(f)


def read_csv(path):
    """A CLI CSV as a dict of float columns (Python's float() reads the
    CLI's shortest round-trip numbers back to the same f64)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
        cols = {h: [] for h in header}
        for line in f:
            for h, v in zip(header, line.rstrip("\n").split(",")):
                cols[h].append(float(v) if v != "" else float("nan"))
    return cols
