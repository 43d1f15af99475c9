"""Independent jobs handed to an existing engine, dask.distributed (an optional dependency: the extra
`cluster`, pip install -e ".[cluster]"): the family's members' campaigns at once (verify/family.py
run_member), on an embedded LocalCluster of N worker processes on this machine (`--jobs N`), or on the
workers of a running dask scheduler (`--scheduler tcp://host:8786`: machines that have this checkout, the
report and cache folders at the same paths on a shared file system, and the same record key,
verify/cache.py record_key_file, else each machine recomputes the others' records).

A job is a top-level function of plain data, its result plain data that comes back to the caller, which
alone writes what sums the jobs up. A worker runs one job at a time (one thread): a campaign runs its own
threads and solid subprocesses, and its stop (verify/solid_process.py STOPPING) is its process's, so a
scheduler whose workers have more threads is refused. The embedded cluster's workers get this process's
environment as it is (not dask's one-thread settings of the BLAS, which the serial run does not have), so
that their results are the serial run's. Ctrl-C (or SIGTERM) in the caller stops the running jobs'
campaigns on their workers (solid_process.stop_all: what finished stays in the cache), cancels the others
and closes the embedded cluster: no worker process is left.
"""
from __future__ import annotations

import contextlib
import importlib.metadata
import logging
import os
import signal
import threading
import uuid

from . import solid_process
from .cache import library_versions

CONNECT_SECONDS = 10.0         # how long a --scheduler address is tried before it is refused
_RUNNING: set = set()          # in a worker process: the tokens of the jobs it runs (_job)


class EngineError(ValueError):
    """No engine for the jobs: dask.distributed is not installed, or the scheduler cannot be reached or used."""


class JobStopped(Exception):
    """A job whose campaign was stopped: its KeyboardInterrupt (solid_process.Stopped), which would end the
    dask worker that runs it, as an error of the job."""


def require():
    """The distributed module; EngineError saying what to install when it is not there."""
    try:
        import distributed
    except ImportError:
        numpy = importlib.metadata.version("numpy")
        raise EngineError(f"--jobs above 1 and --scheduler need dask.distributed, which is not installed: pip install "
                          f'"dask[distributed]" "numpy=={numpy}" (numpy held at its version; or the extra, '
                          f'pip install -e ".[cluster]")') from None
    return distributed


def _one_line(err: BaseException) -> str:
    return " ".join(f"{type(err).__name__}: {err}".split())


@contextlib.contextmanager
def engine(jobs: int, scheduler: str | None = None):
    """A distributed.Client on the scheduler at `scheduler`, or on an embedded LocalCluster of `jobs`
    worker processes of one thread each, closed on leaving; EngineError when there is none."""
    distributed = require()
    import dask
    environ, cluster = dict(os.environ), None
    try:
        if scheduler:
            try:
                client = distributed.Client(scheduler, timeout=CONNECT_SECONDS)
            except Exception as err:              # refused, timed out, not an address: all one answer
                raise EngineError(f"--scheduler {scheduler}: no dask scheduler could be used there "
                                  f"({_one_line(err)})") from None
        else:
            # the workers' environment is this one: dask would set OMP/MKL/OPENBLAS_NUM_THREADS and a fixed
            # PYTHONHASHSEED before spawning them (and in this process); "random" is Python's default
            with dask.config.set({"distributed.nanny.pre-spawn-environ":
                                  {"PYTHONHASHSEED": os.environ.get("PYTHONHASHSEED", "random")}}), _sigint_ignored():
                cluster = distributed.LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                                   host="127.0.0.1", dashboard_address=None,
                                                   silence_logs=logging.CRITICAL)
            # CRITICAL: a job's failure comes back through its future; a worker's ERROR lines are its shutdown's
            # (a heartbeat to a scheduler that Ctrl-C closed first), which made the interrupted command's one
            # line many on Debian 13
            client = distributed.Client(cluster)
        try:
            _check_workers(client, scheduler)
            client.register_worker_callbacks(setup=_prepare)      # on every worker, those that join later too
            yield client
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
        for key in set(os.environ) - set(environ):           # what dask set here (its parent pid, the seed)
            del os.environ[key]
        os.environ.update(environ)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the embedded cluster starts its workers, which inherit that (and Python keeps an
    ignored SIGINT ignored): a Ctrl-C on the terminal reaches its whole process group, and it is this
    process that stops the workers' campaigns (run_jobs), not each worker with a traceback of its own."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _check_workers(client, scheduler: str | None) -> None:
    workers = client.scheduler_info(n_workers=-1)["workers"]
    if not workers:
        raise EngineError(f"--scheduler {scheduler}: the scheduler has no workers; start them first, one thread "
                          f"each: dask worker {scheduler} --nthreads 1")
    threads = sorted({w.get("nthreads", 1) for w in workers.values()})
    if threads != [1]:
        raise EngineError(f"--scheduler {scheduler}: its workers have {', '.join(map(str, threads))} threads; a "
                          f"campaign needs a worker process of its own (one thread): dask worker {scheduler} "
                          "--nthreads 1")


def _prepare() -> None:
    """In a worker, on the thread of its event loop (its main thread), before any job: what a campaign
    reads first and only a main thread may do, importing gmsh (its version is part of every cache key,
    verify/cache.py library_versions; the import sets a signal handler), while the jobs run on another."""
    library_versions()


def where(client, scheduler: str | None) -> str:
    """Where the jobs run, for a progress line."""
    n = len(client.scheduler_info(n_workers=-1)["workers"])
    return f"on the scheduler {scheduler} ({n} workers)" if scheduler else f"on a LocalCluster of {n} worker processes"


def _job(token: str, function, *args):
    """function(*args) in a worker: one job at a time there, a stop of an earlier one forgotten."""
    solid_process.STOPPING.clear()
    _RUNNING.add(token)
    try:
        return function(*args)
    except KeyboardInterrupt as err:
        raise JobStopped(str(err) or "stopped") from None
    finally:
        _RUNNING.discard(token)


def _stop_jobs(tokens) -> bool:
    """In a worker: stop the campaign of a job of these (solid_process.stop_all); whether one ran there."""
    if _RUNNING & set(tokens):
        solid_process.stop_all()
        return True
    return False


def run_jobs(client, function, calls: dict, done) -> None:
    """function(*args) for each name -> args of calls, as independent jobs on the client's workers;
    done(name, result, lost) in this process as each ends, in the order they end (lost: why a job's worker
    was lost, result None then). An error of a job is raised here; on any exception (Ctrl-C among them)
    the running jobs are stopped and the others cancelled."""
    distributed = require()
    token = uuid.uuid4().hex
    futures = {client.submit(_job, f"{token}-{name}", function, *args, key=f"{function.__name__}-{name}-{token}",
                             pure=False): name for name, args in calls.items()}
    try:
        for future in distributed.as_completed(futures):
            try:
                result = future.result()
            except distributed.KilledWorker as err:
                done(futures[future], None, f"its worker process was lost ({_one_line(err)})")
                continue
            done(futures[future], result, None)
    except BaseException:
        with contextlib.suppress(Exception):
            client.run(_stop_jobs, [f"{token}-{name}" for name in calls], on_error="ignore")
        with contextlib.suppress(Exception):
            client.cancel(list(futures))
        raise
