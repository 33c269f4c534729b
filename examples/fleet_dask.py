#!/usr/bin/env python3
"""Fleet characterisation on a Dask cluster: `fogkit batch`'s summary, made
by mapping the Python package over the manifest with dask.distributed.

    python examples/fleet_dask.py fleet.csv -o summary.parquet
    python examples/fleet_dask.py fleet.csv -o summary.parquet --scheduler tcp://host:8786

The manifest is `fogkit batch`'s (CSV with a header: `path` required,
relative to the manifest's folder; `id` optional, default the file name
without its extension; reading options as columns: `format`, `delimiter`,
`decimal_comma`, `column`, `time_column`, `time_unit`, `sample_rate`,
`missing`, and `unit`, `scale` for the figures in deg/h). Each recording is
one task: `fogkit.read` then `fogkit.characterise` on a worker, so the
recordings' samples never travel through the client. The summary has
`fogkit batch`'s columns in manifest order (`id, path, status, error,
unit, gaps, missing_values`, then `fogkit::fleet`'s figures) and is
written as Parquet with pyarrow. A recording that fails gets `status`
`error` and the message; the others go on.

Without `--scheduler` a `LocalCluster` with `--workers` worker processes
(default 2, one thread each) runs on this machine. The workers must have
the `fogkit` package installed and see the recordings at the same paths.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from typing import Any, Dict, List, Optional

OPTION_COLUMNS = [
    "format",
    "delimiter",
    "decimal_comma",
    "column",
    "time_column",
    "time_unit",
    "sample_rate",
    "unit",
    "scale",
    "missing",
]
LEAD = ["id", "path", "status", "error", "unit", "gaps", "missing_values"]
UNIT_LABELS = {"lsb": "LSB", "deg/s": "deg/s", "deg/h": "deg/h", "rad/s": "rad/s"}


def read_manifest(path: str) -> List[Dict[str, Any]]:
    """The manifest's rows as task descriptions (id, path, options), with
    the checks `fogkit batch` makes up front (unknown columns are an error;
    a duplicate id makes that row an error row)."""
    base = os.path.dirname(path) or "."
    with open(path, newline="", encoding="utf-8") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise SystemExit(f"error: {path}: no recordings: expected a header and at least one row")
    header = [h.strip().lower().replace("-", "_") for h in rows[0]]
    for h in header:
        if h not in ("path", "id") and h not in OPTION_COLUMNS:
            raise SystemExit(f"error: {path}:1: unknown column `{h}`")
    if "path" not in header:
        raise SystemExit(f"error: {path}:1: no `path` column")
    tasks = []
    seen: Dict[str, int] = {}
    for line, r in enumerate(rows[1:], start=2):
        cells = {h: v.strip() for h, v in zip(header, r)}
        p = cells["path"]
        rid = cells.get("id") or os.path.splitext(os.path.basename(p))[0]
        invalid = None
        if rid in seen:
            invalid = f"{path}:{line}: duplicate id `{rid}` (line {seen[rid]} has it): give each row its own id"
        else:
            seen[rid] = line
        opts = {k: v for k, v in cells.items() if k in OPTION_COLUMNS and v != ""}
        resolved = p if os.path.isabs(p) or base == "." else os.path.join(base, p)
        tasks.append({"id": rid, "path": p, "resolved": resolved, "options": opts, "invalid": invalid})
    return tasks


def characterise_one(task: Dict[str, Any], columns: List[str]) -> Dict[str, Any]:
    """One recording on a worker: its summary row (a dict)."""
    import fogkit  # on the worker

    row: Dict[str, Any] = {c: None for c in LEAD + columns}
    row.update(id=task["id"], path=task["path"], status="error", error="")
    if task["invalid"]:
        row["error"] = task["invalid"]
        return row
    o = dict(task["options"])
    unit = o.pop("unit", "lsb")
    scale = float(o["scale"]) if "scale" in o else None
    o.pop("scale", None)
    read_kw: Dict[str, Any] = {}
    for k, v in o.items():
        if k == "sample_rate":
            read_kw[k] = float(v)
        elif k == "decimal_comma":
            read_kw[k] = v.lower() in ("true", "yes", "1")
        else:
            read_kw[k] = v
    try:
        rec = fogkit.read(task["resolved"], **read_kw)
        fs = rec["sample_rate_hz"]
        if fs is None:
            raise ValueError(f"{rec['input']}: no sample rate: give a sample_rate column or a time column")
        figures = fogkit.characterise(rec["rate"], fs, unit=unit, scale=scale)
    except ValueError as e:
        row["error"] = str(e)
        return row
    rep = rec["input_report"]
    row.update(
        status="ok",
        unit=UNIT_LABELS.get(unit.lower(), unit),
        gaps=rep["gaps"],
        missing_values=rep["skipped"] + rep["interpolated"],
    )
    row.update(figures)
    return row


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("manifest")
    ap.add_argument("-o", "--output", required=True, help="the summary, Parquet")
    ap.add_argument("--scheduler", help="a running scheduler's address (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    args = ap.parse_args(argv)

    import pyarrow as pa
    import pyarrow.parquet as pq
    from dask.distributed import Client, LocalCluster

    tasks = read_manifest(args.manifest)
    # the figure columns, in order, from the package itself
    import fogkit
    import numpy as np

    columns = list(fogkit.characterise(np.zeros(64), 1.0).keys())
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True)
        client = Client(cluster)
    try:
        futures = client.map(characterise_one, tasks, columns=columns, pure=False)
        rows = client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    failed = sum(r["status"] != "ok" for r in rows)
    strings = {"id", "path", "status", "error", "unit"}
    counts = {"gaps", "missing_values", "samples", "outliers", "outliers_positive", "outliers_negative"}
    fields = []
    for c in LEAD + columns:
        t = pa.string() if c in strings else pa.int64() if c in counts else pa.float64()
        fields.append(pa.field(c, t))
    table = pa.table({f.name: pa.array([r[f.name] for r in rows], type=f.type) for f in fields})
    tmp = args.output + ".tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, args.output)
    print(
        f"fleet_dask: {len(rows)} recordings: {len(rows) - failed} ok, {failed} failed; wrote {args.output}",
        file=sys.stderr,
    )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
