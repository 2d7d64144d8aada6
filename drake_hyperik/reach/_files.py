"""A job's folder: its manifest and its chunks' Parquet files (encoded, written atomically, read back).

``<out>/manifest.json`` records the job's arguments (``check_manifest``);
``<out>/chunks/chunk-<k>.parquet`` holds the rows of chunk *k*.  A chunk's
file is encoded once, where its rows are made (``encode_rows``: on the Dask
worker, or in this process when serial), and lands by ``write_chunk``: a
hidden temporary file, then a rename, so readers never see half a file.
The bytes depend only on the rows and the schema, so a chunk's file is the
same whichever process encoded it.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from drake_hyperik.errors import InputError


def chunk_file(out_dir: Path, index: int) -> Path:
    """The Parquet file of chunk ``index``."""
    return Path(out_dir) / "chunks" / f"chunk-{index:05d}.parquet"


def encode_rows(rows: list[dict], schema: pa.Schema) -> bytes:
    """The Parquet file of ``rows`` (dicts of ``schema``'s columns), as bytes."""
    sink = pa.BufferOutputStream()
    pq.write_table(pa.Table.from_pylist(rows, schema=schema), sink)
    return sink.getvalue().to_pybytes()


def write_chunk(out_dir: Path, index: int, data: bytes) -> None:
    """Put chunk ``index``'s encoded file in place (a hidden temporary file, then a rename)."""
    final = chunk_file(out_dir, index)
    tmp = final.with_name(f".{final.name}.tmp")  # hidden: Parquet readers skip dot files
    tmp.write_bytes(data)
    os.replace(tmp, final)


def read_chunks(out_dir: str | Path, schema: pa.Schema | None = None) -> pa.Table:
    """Every finished chunk of ``out_dir``, concatenated in chunk order."""
    files = sorted((Path(out_dir) / "chunks").glob("chunk-*.parquet"))
    if not files:
        if schema is None:
            raise InputError(None, None, "holds no finished chunks", file=str(out_dir))
        return schema.empty_table()
    return pa.concat_tables([pq.read_table(f, schema=schema) for f in files])


def read_points(out_dir: str | Path, schema: pa.Schema) -> pa.Table:
    """The finished rows of a map folder (reach or capability), in point order."""
    table = read_chunks(out_dir, schema)
    return table.take(np.argsort(table.column("point").to_numpy(), kind="stable"))


def status_lines(table: pa.Table, meanings: dict[str, str]) -> list[str]:
    """A map's first summary lines: its point count, then each status's count, share and meaning."""
    n = table.num_rows
    counts = Counter(table.column("status").to_pylist())
    lines = [f"{n} points:"]
    for status, meaning in meanings.items():
        if counts.get(status):
            lines.append(f"  {status:<11} {counts[status]:>7} ({100 * counts[status] / n:5.1f}%)  {meaning}")
    return lines


def check_manifest(out_dir: Path, manifest: dict) -> bool:
    """Write ``manifest`` into a new ``out_dir``, or check it against the one there.

    Returns:
        True when the folder already held this job (a resume).

    Raises:
        InputError: The folder holds another job's results (names the first
            differing arguments), or an unreadable manifest.
    """
    path = Path(out_dir) / "manifest.json"
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise InputError(
                None,
                None,
                f"is not a readable manifest ({e}); delete the folder or choose another --out",
                file=str(path),
            ) from None
        if old == manifest:
            return True
        keys = [k for k in list(manifest) + [k for k in old if k not in manifest] if old.get(k) != manifest.get(k)]
        diff = "; ".join(f"{k}: {old.get(k)!r} there, {manifest.get(k)!r} now" for k in keys[:3])
        raise InputError(
            "--out",
            str(out_dir),
            f"holds results made with other arguments ({diff}); "
            "re-run with the same arguments to resume, or choose another folder",
        )
    (Path(out_dir) / "chunks").mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(".manifest.json.tmp")
    tmp.write_text(json.dumps(manifest, indent=2))
    os.replace(tmp, path)
    return False
