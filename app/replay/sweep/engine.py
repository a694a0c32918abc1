"""The runs on Dask distributed: a local cluster on every core, or an existing one (``--address``).

Each track's bytes travel once, as a task of their own (a lost worker's copy is recomputed
from the graph, where scattered data would be gone); each run is a task keyed by its run key,
on a worker with one thread (a replay is single-threaded NumPy and MuJoCo). Dask reschedules
the runs of a lost worker; a run whose workers die too often (Dask's ``allowed-failures``)
comes back as a row with an ``error`` that is not cached. Rows reach ``on_row`` as runs end.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
import warnings
from collections.abc import Callable, Iterator

from app.errors import AppError
from app.replay.sweep.run import Run, base_row, execute


class EngineError(AppError):
    """The cluster cannot be reached or started; the message says what to check."""


def _track_bytes(data: bytes) -> bytes:
    return data


@contextlib.contextmanager
def _workers_ignore_ctrl_c() -> Iterator[None]:
    """Worker processes started meanwhile ignore SIGINT (inherited): Ctrl-C in the terminal
    reaches the whole process group, and the sweep, not its workers, decides what stops."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


@contextlib.contextmanager
def _ctrl_c_sets(event: threading.Event) -> Iterator[None]:
    """SIGINT sets ``event`` meanwhile (on the main thread): a Ctrl-C that lands while the main
    thread runs a finalizer or a library's callback would otherwise be swallowed there."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, lambda *_: event.set())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


@contextlib.contextmanager
def cluster(address: str | None = None, workers: int | None = None) -> Iterator[tuple[object, str]]:
    """A Dask client, and a line that says what it runs on. Without ``address``: a local
    cluster of ``workers`` processes (default: every core) over TCP on 127.0.0.1."""
    from dask.distributed import Client, LocalCluster

    if address:
        try:
            client = Client(address, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise EngineError(
                f"no Dask scheduler at {address} ({exc}); start one with `dask scheduler` and workers with "
                f"`dask worker {address} --nthreads 1`, in the project's environment"
            ) from None
        with client:
            n = len(client.scheduler_info(n_workers=-1)["workers"])
            yield client, f"the Dask cluster at {address} ({n} workers now)"
        return
    n = workers or os.cpu_count() or 1
    with warnings.catch_warnings(), _workers_ignore_ctrl_c():
        warnings.filterwarnings("ignore", "Port .* is already in use", UserWarning)  # it takes a free port
        local = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
            silence_logs=logging.CRITICAL,  # a lost worker shows as the progress bar's worker count
        )  # fmt: skip
    with local, Client(local) as client:
        yield client, f"a local Dask cluster of {n} worker processes ({local.scheduler_address})"


def _row_of(future, run: Run) -> tuple[dict, bool]:
    """The row of a finished ``future`` and whether to keep it (False: the cluster failed it)."""
    from distributed.scheduler import KilledWorker

    try:
        row, keep = future.result(), True
    except KilledWorker as exc:
        row, keep = base_row(run) | {"error": f"the cluster lost every worker that ran it ({exc})"}, False
    except Exception as exc:  # cancelled, lost dependencies: the cluster's failure, not the run's
        row, keep = base_row(run) | {"error": f"{type(exc).__name__}: {exc} (the cluster)"}, False
    future.release()
    return row, keep


def run_all(client, runs: list[Run], tracks: dict[str, bytes], on_row: Callable[[dict, bool], None]) -> None:
    """Submit every run of ``runs`` (distinct keys) and call ``on_row(row, keep)`` as each
    ends; ``keep`` is False for a row the cluster failed (run it again next time).
    Ctrl-C (KeyboardInterrupt) cancels what is still queued and propagates."""
    from dask.distributed import as_completed

    data = {sha: client.submit(_track_bytes, b, key=f"biped-sweep-track-{sha}") for sha, b in tracks.items()}
    futures = {
        client.submit(execute, run, data[run.track_sha256], key=f"biped-sweep-run-{run.key}", retries=0): run
        for run in runs
    }
    interrupted, finished = threading.Event(), as_completed(futures)
    try:
        with _ctrl_c_sets(interrupted):
            while not finished.is_empty():
                if interrupted.wait(0.1):
                    raise KeyboardInterrupt
                for future in finished.next_batch(block=False):
                    on_row(*_row_of(future, futures.pop(future)))
    finally:
        if futures:
            client.cancel(list(futures))
        client.cancel(list(data.values()))
