"""A job folder's chunk files: encoded where the rows are made, the same bytes serially and on Dask, resumable."""

import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from drake_hyperik.errors import HyperIkError
from drake_hyperik.reach._engine import Chunk, run_chunks
from drake_hyperik.reach._files import chunk_file, encode_rows, read_chunks, write_chunk

TESTS = Path(__file__).resolve().parent
SCHEMA = pa.schema([("point", pa.int64()), ("q_rad", pa.list_(pa.float64())), ("reason", pa.string())])
CHUNKS = [Chunk(k, k + 1, k) for k in range(4)]


def rows_of(payload):
    """Deterministic rows of chunk ``payload``: ``payload + 1`` of them."""
    return [{"point": 10 * payload + i, "q_rad": [0.1 * i, -1.5], "reason": f"r{i}"} for i in range(payload + 1)]


def failing_on_one(payload):
    """``rows_of``, but chunk 1 raises on every attempt."""
    if payload == 1:
        raise ValueError("chunk one is bad")
    return rows_of(payload)


@pytest.fixture
def workers_import_this_module(monkeypatch):
    """Local cluster workers inherit the environment: put this folder on their PYTHONPATH."""
    old = os.environ.get("PYTHONPATH")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS)] + ([old] if old else [])))


def test_encoded_rows_read_back_as_the_rows_and_land_without_a_temporary_file(tmp_path):
    """A chunk's encoded bytes read back as its rows in the schema, and write_chunk leaves only the final file."""
    (tmp_path / "chunks").mkdir()
    write_chunk(tmp_path, 3, encode_rows(rows_of(3), SCHEMA))
    assert [p.name for p in (tmp_path / "chunks").iterdir()] == [chunk_file(tmp_path, 3).name]
    table = pq.read_table(chunk_file(tmp_path, 3))
    assert table.schema.equals(SCHEMA) and table.to_pylist() == rows_of(3)


def test_a_chunks_file_has_the_same_bytes_serially_and_on_a_dask_worker(tmp_path, workers_import_this_module):
    """Each chunk's Parquet file is byte for byte the same whether its rows were encoded here or on a worker."""
    for workers in (0, 1):
        out = tmp_path / f"w{workers}"
        s = run_chunks(
            CHUNKS, rows_of, out_dir=out, manifest={"job": 1}, schema=SCHEMA, workers=workers, progress=False
        )
        assert s.complete and s.rows_computed == 10
    for c in CHUNKS:
        assert chunk_file(tmp_path / "w0", c.index).read_bytes() == chunk_file(tmp_path / "w1", c.index).read_bytes()


def test_a_chunk_failing_every_retry_on_dask_is_named_and_a_rerun_resumes(tmp_path, workers_import_this_module):
    """On Dask, a chunk raising on every retry stops the job naming it and its cause; a re-run computes only the rest."""
    out = tmp_path / "map"
    with pytest.raises(HyperIkError, match=r"chunk 1 failed after 2 retries \(ValueError: chunk one is bad\)") as e:
        run_chunks(CHUNKS, failing_on_one, out_dir=out, manifest={"job": 1}, schema=SCHEMA, workers=1, progress=False)
    assert isinstance(e.value.__cause__, ValueError)
    on_disk = {c.index for c in CHUNKS if chunk_file(out, c.index).exists()}
    assert 1 not in on_disk
    s = run_chunks(CHUNKS, rows_of, out_dir=out, manifest={"job": 1}, schema=SCHEMA, workers=0, progress=False)
    assert (s.skipped, s.computed) == (len(on_disk), len(CHUNKS) - len(on_disk))
    assert read_chunks(out, SCHEMA).to_pylist() == [r for c in CHUNKS for r in rows_of(c.payload)]
