"""Fleet characterisation: `fogkit.characterise` against `fogkit batch`'s
rows, and `examples/fleet_dask.py` on a real dask.distributed LocalCluster
(2 worker processes) against `fogkit batch` on the same 20 recordings."""

import csv
import math
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest

import fogkit

from conftest import ROOT


def batch_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def same(a, b):
    """A summary cell (text) and a value (None, int, float) are the same
    number to the bit, or both empty."""
    if a == "":
        return b is None or (isinstance(b, float) and math.isnan(b))
    if b is None:
        return False
    return float(a) == float(b) and math.copysign(1, float(a)) == math.copysign(1, float(b))


@pytest.fixture(scope="module")
def fleet(tmp_path_factory, fogkit_bin):
    """20 simulated recordings (CSV with time, f64le without, two units),
    a missing file and a duplicate id; the manifest and `fogkit batch`'s
    summary."""
    d = tmp_path_factory.mktemp("fleet")
    lines = ["id,path,scale,unit,sample_rate,format"]
    for i in range(20):
        name = f"g{i:02d}"
        args = [str(fogkit_bin), "simulate", "--preset", "paper", "--duration", "400",
                "--seed", str(i + 1), "-q"]
        if i % 4 == 3:
            # a binary log without time: the rate comes from the manifest
            subprocess.run(args + ["--output-format", "f64le", "-o", str(d / f"{name}.f64")],
                           check=True)
            lines.append(f"{name},{name}.f64,34000,,100,f64le")
        elif i % 5 == 4:
            subprocess.run(args + ["-o", str(d / f"{name}.csv")], check=True)
            lines.append(f"{name},{name}.csv,,,,")  # no scale: physical columns empty
        else:
            subprocess.run(args + ["-o", str(d / f"{name}.csv")], check=True)
            lines.append(f"{name},{name}.csv,34000,lsb,,")
    lines.append("gone,missing.csv,34000,,,")
    lines.append("g01,g02.csv,34000,,,")
    (d / "m.csv").write_text("\n".join(lines) + "\n")
    p = subprocess.run([str(fogkit_bin), "batch", str(d / "m.csv"), "-o", str(d / "s.csv"), "-q"],
                       capture_output=True, text=True)
    assert p.returncode == 1, p.stderr  # two rows fail
    return d, batch_rows(d / "s.csv")


def test_characterise_is_the_batch_row(fleet):
    d, rows = fleet
    row = rows[0]
    rec = fogkit.read(str(d / "g00.csv"))
    f = fogkit.characterise(rec["rate"], rec["sample_rate_hz"], scale=34000.0)
    assert list(f) == list(rows[0])[7:], "the figure columns, in the summary's order"
    for k, v in f.items():
        assert same(row[k], v), (k, row[k], v)
    assert isinstance(f["outliers"], int) and f["samples"] == 40_000


def test_characterise_errors():
    with pytest.raises(ValueError, match="--sample-rate"):
        fogkit.characterise(np.ones(100), 0.0)
    with pytest.raises(ValueError, match="--detrend"):
        fogkit.characterise(np.ones(100), 1.0, detrend="spline")
    with pytest.raises(ValueError, match="one-dimensional"):
        fogkit.characterise(np.ones((10, 10)), 1.0)


def test_dask_example_equals_fogkit_batch(fleet, tmp_path):
    d, rows = fleet
    out = tmp_path / "summary.parquet"
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "fleet_dask.py"), str(d / "m.csv"),
         "-o", str(out), "--workers", "2"],
        capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 1, p.stderr  # the same two rows fail
    assert "22 recordings: 20 ok, 2 failed" in p.stderr, p.stderr
    table = pq.read_table(out).to_pylist()
    assert [r["id"] for r in table] == [r["id"] for r in rows]
    assert [r["path"] for r in table] == [r["path"] for r in rows]
    assert [r["status"] for r in table] == [r["status"] for r in rows]
    assert list(table[0]) == list(rows[0]), "the same columns, in the same order"
    for got, want in zip(table, rows):
        if want["status"] != "ok":
            assert got["error"], got
            continue
        for k, v in want.items():
            if k in ("id", "path", "status", "error", "unit"):
                assert got[k] == v, (want["id"], k, got[k], v)
            else:
                assert same(v, got[k]), (want["id"], k, v, got[k])
    assert "duplicate id `g01`" in table[-1]["error"]
    assert "missing.csv" in table[-2]["error"]
