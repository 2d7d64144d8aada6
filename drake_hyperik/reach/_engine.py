"""Chunks of work on Dask (or serially), streamed to Parquet files, resumable.

The engine behind ``hyperik reach`` and ``hyperik sweep``.  A job is a list
of ``Chunk`` s -- small picklable payloads (paths, text, numbers; never Drake
objects) -- and a top-level function that turns one payload into rows.  The
rows of chunk *k* are encoded as a Parquet file where they are made (on the
worker: a task returns the file's bytes, ``encoded_chunk``) and written to
``<out>/chunks/chunk-0000k.parquet`` as soon as the chunk finishes
(atomically: a hidden temporary file, then a rename; ``reach._files``),
so ``pandas.read_parquet("<out>/chunks")``, polars, DuckDB or Spark read a
map while it grows.  ``<out>/manifest.json`` records the job's arguments:
running the same job again skips the chunks already on disk (resume);
running a different job into the same folder is refused.

Where the chunks run:

* ``workers=0``: in this process, one after another (no Dask);
* ``scheduler`` (or the environment variable ``DASK_SCHEDULER_ADDRESS``): an
  existing Dask cluster, used unchanged (its workers must import
  ``drake_hyperik``);
* otherwise a ``LocalCluster(n_workers=workers, threads_per_worker=1,
  processes=True)`` started for the job (its workers import the job's
  module before the clock starts; their statistical profiler is off) and
  closed after it.  Worker processes inherit ``os.environ`` (so ``PYTHONPATH``).

A job may give a ``prepare`` function (the first chunk's payload -> None):
it builds a process's models once, on every worker (and in this process
when serial), before the clock starts; its time is reported apart
(``RunSummary.prepare_s``), as the cluster's start is.

Every chunk is submitted with ``retries=2``: a chunk whose worker dies (or
raises) is computed again, from the same payload, so gives the same rows.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa

from drake_hyperik.errors import HyperIkError, InputError
from drake_hyperik.reach._files import check_manifest, chunk_file, encode_rows, write_chunk

SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
RETRIES = 2
CONNECT_TIMEOUT_S = 10
# A local cluster's settings (its scheduler, client and workers; an existing cluster is used unchanged).
# The workers' statistical profiler (a thread sampling the task's stack every 10 ms, for the dashboard's
# profile page) is off: it takes the GIL from the points it would describe.  The periodic callbacks
# that only feed the dashboard or warnings run less often: the event loops' health tick (20 ms by
# default), the system monitor (500 ms) and the workers' memory check (100 ms) -- idle, they cost a
# 1-worker cluster ~0.085 CPU s a second on this machine, ~0.016 so (measured 2026-12-17), taken
# from the points on shared CPUs.
LOCAL_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


@dataclasses.dataclass(frozen=True)
class Chunk:
    """One unit of work.

    Attributes:
        index: Its number (names its file ``chunk-<index>.parquet``).
        size: Rows it will give (for the progress line).
        payload: The picklable argument of the job's function.
    """

    index: int
    size: int
    payload: Any


@dataclasses.dataclass
class RunSummary:
    """What a ``run_chunks`` call did.

    Attributes:
        chunks: Chunks of the job.
        skipped: Chunks already on disk (resumed), not recomputed.
        computed: Chunks computed by this call.
        rows_computed: Rows of the computed chunks.
        elapsed_s: Wall time of the computation (cluster start excluded).
        cluster_start_s: Time to start (or connect to) the cluster -- for a local
            cluster, its workers' import of the job's module included; 0 when serial.
        where: ``serial``, ``local cluster of N workers`` or the scheduler address.
        prepare_s: Time of the job's ``prepare`` (the models built once per
            process, on every worker at once; 0 without one), apart from ``elapsed_s``.
    """

    chunks: int
    skipped: int
    computed: int
    rows_computed: int
    elapsed_s: float
    cluster_start_s: float
    where: str
    prepare_s: float = 0.0

    @property
    def complete(self) -> bool:
        return self.skipped + self.computed == self.chunks

    @property
    def rows_per_s(self) -> float:
        return self.rows_computed / self.elapsed_s if self.elapsed_s > 0 else float("nan")


class _Progress:
    """One line on stderr: a bar on a terminal, a line every few seconds otherwise."""

    def __init__(self, label: str, chunks: int, rows: int, done_chunks: int, done_rows: int, enabled: bool):
        self.label, self.chunks, self.rows = label, chunks, rows
        self.done_chunks, self.done_rows, self.new_rows = done_chunks, done_rows, 0
        self.enabled = enabled
        self.tty = enabled and sys.stderr.isatty()
        self.t0 = self.last = time.perf_counter()
        self.show(force=True)

    def start_clock(self):
        """Rates from now on (the cluster's start and the models' build are not the rows')."""
        self.t0 = time.perf_counter()

    def step(self, rows: int):
        self.done_chunks += 1
        self.done_rows += rows
        self.new_rows += rows
        self.show(force=self.done_chunks == self.chunks)

    def show(self, force: bool = False):
        if not self.enabled:
            return
        now = time.perf_counter()
        if not (self.tty or force or now - self.last >= 5.0):
            return
        self.last = now
        dt = now - self.t0
        rate = self.new_rows / dt if dt > 0 and self.new_rows else 0.0
        left = self.rows - self.done_rows
        eta = f", {left / rate:.0f} s left" if rate > 0 and left > 0 else ""
        filled = int(30 * self.done_rows / self.rows) if self.rows else 30
        bar = "#" * filled + "." * (30 - filled)
        line = (
            f"{self.label} [{bar}] {self.done_chunks}/{self.chunks} chunks, "
            f"{self.done_rows}/{self.rows} rows, {rate:.1f} rows/s{eta}"
        )
        sys.stderr.write(("\r" + line) if self.tty else (line + "\n"))
        sys.stderr.flush()

    def close(self):
        if self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()


def import_module(name: str) -> None:
    """Import ``name`` (run on every worker of a new local cluster, so its start includes the imports)."""
    importlib.import_module(name)


def _client(workers: int | None, scheduler: str | None):
    """(client, cluster or None, description): the Dask client of the job."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT_S), None, scheduler
        except (OSError, TimeoutError, ValueError) as e:
            raise InputError(
                "--scheduler", scheduler, f"cannot be reached in {CONNECT_TIMEOUT_S} s ({type(e).__name__}: {e})"
            ) from None
    import dask

    with dask.config.set(LOCAL_CONFIG):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
    return client, cluster, f"local cluster of {workers} worker(s)"


def resolve_where(workers: int | None, scheduler: str | None) -> tuple[int | None, str | None]:
    """The (workers, scheduler address) a job will use; refuses a contradictory pair.

    ``scheduler`` falls back to ``$DASK_SCHEDULER_ADDRESS``; ``workers``
    defaults to the number of CPUs for a local cluster; ``0`` means serial.
    """
    scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
    if scheduler and workers is not None:
        src = "--scheduler" if not os.environ.get(SCHEDULER_ENV) else f"--scheduler or ${SCHEDULER_ENV}"
        raise InputError(
            "--workers",
            workers,
            f"cannot be combined with {src} (an existing cluster is used unchanged: its size is its own)",
        )
    if workers is not None and workers < 0:
        raise InputError("--workers", workers, "must be >= 0 (0: serial, in this process, without Dask)")
    if scheduler is None and workers is None:
        workers = os.cpu_count() or 1
    return workers, scheduler


def _say_interrupted(out_dir: Path, chunks: Sequence[Chunk]) -> None:
    on_disk = sum(chunk_file(out_dir, c.index).exists() for c in chunks)
    sys.stderr.write(
        f"\ninterrupted: {on_disk} of {len(chunks)} chunks are on disk in {out_dir}; "
        "the same command resumes from them\n"
    )


def _prepare(prepare: Callable[[Any], None], payload) -> None:
    """``prepare(payload)``; one that raises is passed over (the chunks build their models and report)."""
    try:
        prepare(payload)
    except Exception:  # noqa: BLE001 -- the first chunk meets the same error, retried and reported
        pass


def encoded_chunk(solve: Callable[[Any], list[dict]], schema: pa.Schema, payload) -> tuple[int, bytes]:
    """One chunk's row count and Parquet file (the function a Dask task runs; also the serial loop's).

    Encoding where the rows are made leaves the client one small message and a file write per chunk,
    and keeps the worker's event loop from pickling and sizing the rows one by one.
    """
    rows = solve(payload)
    return len(rows), encode_rows(rows, schema)


def _run_serial(pending, solve, *, out_dir: Path, chunks, schema, bar, prepare) -> tuple[int, float, float]:
    """The pending chunks in this process, one after another; ``(rows, elapsed_s, prepare_s)``."""
    rows_done = 0
    t0 = time.perf_counter()
    if prepare is not None:
        _prepare(prepare, pending[0].payload)
    prepare_s = time.perf_counter() - t0
    bar.start_clock()
    t0 = time.perf_counter()
    try:
        for c in pending:
            n, data = encoded_chunk(solve, schema, c.payload)
            write_chunk(out_dir, c.index, data)
            rows_done += n
            bar.step(n)
    except KeyboardInterrupt:
        _say_interrupted(out_dir, chunks)
        raise
    return rows_done, time.perf_counter() - t0, prepare_s


def _run_dask(pending, solve, *, out_dir: Path, chunks, schema, bar, workers, scheduler, prepare):
    """The pending chunks on Dask, each written as it finishes.

    Returns:
        ``(rows, elapsed_s, cluster_start_s, where, prepare_s)``.
    """
    from distributed import as_completed

    rows_done = 0
    t_start = time.perf_counter()
    client, cluster, where = _client(workers, scheduler)
    try:
        if cluster is not None:  # a cluster of our own: started, and the job's module imported
            client.wait_for_workers(workers)
            client.run(import_module, solve.__module__)
        start_s = time.perf_counter() - t_start
        t0 = time.perf_counter()
        if prepare is not None:  # every worker builds its models at once, before the clock
            client.run(_prepare, prepare, pending[0].payload)
        prepare_s = time.perf_counter() - t0
        bar.start_clock()
        t0 = time.perf_counter()
        # One message for every chunk (``map``), each task retried alone; a task returns its file's bytes.
        task = functools.partial(encoded_chunk, solve, schema)
        futures = dict(zip(client.map(task, [c.payload for c in pending], retries=RETRIES, pure=False), pending))
        # The client's event loop fetches each result as its task finishes (``with_results``), so this
        # thread only writes files.
        for fut, result in as_completed(futures, with_results=True, raise_errors=False):
            c = futures[fut]
            if fut.status != "finished":  # a chunk that failed every retry (or whose workers all died)
                try:
                    fut.result()
                    e: BaseException = RuntimeError(f"task {fut.status}")
                except Exception as raised:  # noqa: BLE001 -- reported below, naming the chunk
                    e = raised
                raise HyperIkError(
                    f"chunk {c.index} failed after {RETRIES} retries ({type(e).__name__}: "
                    f"{e}); the finished chunks are on disk in {out_dir}, a re-run resumes "
                    "from them"
                ) from e
            n, data = result
            write_chunk(out_dir, c.index, data)
            rows_done += n
            bar.step(n)
        elapsed = time.perf_counter() - t0
    except KeyboardInterrupt:
        _say_interrupted(out_dir, chunks)
        raise
    finally:
        try:
            client.close()
            if cluster is not None:
                cluster.close()
        except BaseException:  # noqa: BLE001 -- shutting down after an interrupt: the interrupt wins
            pass
    return rows_done, elapsed, start_s, where, prepare_s


def run_chunks(
    chunks: Sequence[Chunk],
    solve: Callable[[Any], list[dict]],
    *,
    out_dir: str | Path,
    manifest: dict,
    schema: pa.Schema,
    prepare: Callable[[Any], None] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    max_chunks: int | None = None,
    progress: bool = True,
    label: str = "hyperik",
) -> RunSummary:
    """Compute the chunks not yet on disk; write each one as it finishes.

    Args:
        chunks: The job, in order.
        solve: A module-level function (importable by the workers):
            payload -> rows (dicts of ``schema``'s columns).
        out_dir: The results folder (``manifest.json``, ``chunks/``).
        manifest: The job's arguments (JSON-ready); see ``check_manifest``.
        schema: The rows' Arrow schema.
        prepare: Optional module-level function of a payload, run once per
            process (each worker, or this process when serial) before the clock
            starts: builds the models the chunks share.  A chunk must not need
            it (a worker that joins later builds them in its first chunk).
        workers: Local worker processes (default: CPUs); 0: serial, no Dask.
        scheduler: Address of an existing Dask scheduler (``tcp://host:8786``).
        max_chunks: Compute at most this many chunks now (the rest on a re-run).
        progress: Print the progress line on stderr.
        label: The progress line's prefix.
    """
    out_dir = Path(out_dir)
    if max_chunks is not None and max_chunks < 0:
        raise InputError("--max-chunks", max_chunks, "must be >= 0")
    workers, scheduler = resolve_where(workers, scheduler)
    check_manifest(out_dir, manifest)
    pending = [c for c in chunks if not chunk_file(out_dir, c.index).exists()]
    skipped = len(chunks) - len(pending)
    if max_chunks is not None:
        pending = pending[:max_chunks]
    on_disk = sum(c.size for c in chunks if chunk_file(out_dir, c.index).exists())
    bar = _Progress(label, len(chunks), sum(c.size for c in chunks), skipped, on_disk, progress)
    rows_done, elapsed, start_s, where, prepare_s = 0, 0.0, 0.0, "serial", 0.0
    if pending and workers == 0 and not scheduler:
        rows_done, elapsed, prepare_s = _run_serial(
            pending, solve, out_dir=out_dir, chunks=chunks, schema=schema, bar=bar, prepare=prepare
        )
    elif pending:
        rows_done, elapsed, start_s, where, prepare_s = _run_dask(
            pending,
            solve,
            out_dir=out_dir,
            chunks=chunks,
            schema=schema,
            bar=bar,
            workers=workers,
            scheduler=scheduler,
            prepare=prepare,
        )
    bar.close()
    return RunSummary(
        chunks=len(chunks),
        skipped=skipped,
        computed=len(pending),
        rows_computed=rows_done,
        elapsed_s=elapsed,
        cluster_start_s=start_s,
        where=where,
        prepare_s=prepare_s,
    )
