"""Batch evaluation: run many independent jobs serially or on ``dask.distributed``.

    result = run_jobs(fn, jobs, scheduler=None, workers=2, retries=1)
    result.results[i]   # fn(jobs[i]), in job order; None where the job failed
    result.failures     # [JobFailure(index, job, error, attempts, traceback)]

``scheduler`` picks where ``fn(job)`` runs:

* ``None`` or ``'local'``: a ``distributed.LocalCluster`` of ``workers`` processes, one thread
  each, on 127.0.0.1 with a random scheduler port and no dashboard (two batches on one
  machine never collide); it is shut down at the end;
* ``'serial'``: in this process, one job after the other, without dask (dask need not be
  installed);
* anything else: the address of a running scheduler (``tcp://host:8786``); its workers must
  import this package and see the same files (scenario paths are passed, not contents).

A job that raises -- or whose worker process dies -- is reported on ``progress`` (which job,
the error) and resubmitted, up to ``retries`` more times; the other jobs' results are kept.
A job that still fails is a :class:`JobFailure` in ``BatchResult.failures`` and ``None`` in
``results``. On a LocalCluster the scheduler is told to give up on a task at the first dead
worker (``allowed_failures=0``) and to hand a worker only as many tasks as it has threads, so a
dead worker costs the job it was running one attempt (and, rarely, a job that finished on it
milliseconds before, whose result had not reached the client yet); an external scheduler
applies its own ``distributed.scheduler.allowed-failures`` (default 3 silent reruns) first.

Progress (``progress``, a text stream; ``None`` for silence) is one line per completed job,
retry or failure: ``[done/total] label: status | elapsed, ETA, failures``.

``fn`` and the jobs must pickle. A function of an importable module is pickled by reference
(the workers import it); one defined in ``__main__`` (a script) is pickled by value by
cloudpickle; ``by_value`` names further modules to ship by value (a bench script's helper
module that a remote worker could not import): ``fn`` is then pickled once, with those
modules by value, and every task carries those bytes (a few kB).

Nothing below ``usv_tools`` imports dask (SPEC §3); this module imports it only when a dask
scheduler is asked for.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import logging
import sys
import time
import traceback
import uuid
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, TextIO

SERIAL = 'serial'
LOCAL = 'local'


class BatchError(RuntimeError):
    """The batch cannot run at all (e.g. the scheduler cannot be reached)."""


@dataclass
class JobFailure:
    """A job that failed on every attempt."""

    index: int              #: its position in ``jobs``
    job: Any
    error: str              #: the last attempt's error, one line (``ValueError: ...``)
    attempts: int
    traceback: str = ''     #: the last attempt's traceback, as text


@dataclass
class BatchResult:
    results: list                                     #: fn(jobs[i]) or None, in job order
    failures: list[JobFailure] = field(default_factory=list)  #: sorted by job index
    wall_s: float = 0.0
    where: str = ''           #: 'serial', 'LocalCluster(2 worker processes, ...)', 'scheduler ...'

    @property
    def ok(self) -> bool:
        return not self.failures

    def succeeded(self) -> list[tuple[int, Any]]:
        """(index, result) of the jobs that succeeded, in job order."""
        failed = {f.index for f in self.failures}
        return [(i, r) for i, r in enumerate(self.results) if i not in failed]


def fmt_duration(seconds: float) -> str:
    """62.4 -> '1m02s'; 7.6 -> '8s'."""
    m, s = divmod(int(seconds + 0.5), 60)
    h, m = divmod(m, 60)
    if h:
        return f'{h}h{m:02d}m{s:02d}s'
    return f'{m}m{s:02d}s' if m else f'{s}s'


def error_line(exc: BaseException) -> str:
    """One line naming the error; a dead worker is said so."""
    name = type(exc).__name__
    if name == 'KilledWorker':
        worker = getattr(getattr(exc, 'last_worker', None), 'address', None)
        return f'KilledWorker: the worker process{" " + worker if worker else ""} died ' \
               'while running it'
    text = ' '.join(str(exc).split())
    if len(text) > 300:
        text = text[:297] + '...'
    return f'{name}: {text}' if text else name


class _Progress:
    def __init__(self, total: int, stream: TextIO | None, label: Callable[[Any], str],
                 describe: Callable[[Any], str] | None,
                 on_result: Callable[[int, Any], None] | None = None):
        self.total, self.stream, self.label, self.describe = total, stream, label, describe
        self.on_result = on_result
        self.done = self.failed = 0
        self.t0 = time.perf_counter()

    def _print(self, text: str) -> None:
        if self.stream is not None:
            print(text, file=self.stream, flush=True)

    def _clock(self) -> str:
        elapsed = time.perf_counter() - self.t0
        parts = [f'{fmt_duration(elapsed)} elapsed']
        if self.done < self.total:
            eta = elapsed / max(self.done, 1) * (self.total - self.done)
            parts.append(f'ETA {fmt_duration(eta)}')
        if self.failed:
            parts.append(f'{self.failed} failed')
        return ', '.join(parts)

    def start(self, where: str) -> None:
        self._print(f'batch: {self.total} jobs, {where}')

    def ok(self, index: int, job: Any, result: Any) -> None:
        if self.on_result is not None:
            self.on_result(index, result)
        self.done += 1
        status = self.describe(result) if self.describe else 'done'
        self._print(f'[{self.done}/{self.total}] {self.label(job)}: {status} | {self._clock()}')

    def retry(self, index: int, job: Any, attempt: int, attempts: int, error: str) -> None:
        self._print(f'[{self.done}/{self.total}] job {index} ({self.label(job)}) failed on '
                    f'attempt {attempt} of {attempts}: {error}; retrying')

    def fail(self, index: int, job: Any, attempts: int, error: str) -> None:
        self.done += 1
        self.failed += 1
        self._print(f'[{self.done}/{self.total}] job {index} ({self.label(job)}) FAILED after '
                    f'{attempts} attempt{"s" if attempts > 1 else ""}: {error} | '
                    f'{self._clock()}')

    def end(self, wall: float) -> None:
        ok = self.total - self.failed
        self._print(f'batch: {ok}/{self.total} jobs succeeded'
                    f'{f", {self.failed} FAILED" if self.failed else ""}; '
                    f'{fmt_duration(wall)} wall')


def _run_serial(fn, jobs, retries, prog) -> tuple[list, list[JobFailure]]:
    results: list = [None] * len(jobs)
    failures = []
    for i, job in enumerate(jobs):
        for attempt in range(1, retries + 2):
            try:
                results[i] = fn(job)
            except Exception as exc:  # a job's failure is data here
                err = error_line(exc)
                if attempt <= retries:
                    prog.retry(i, job, attempt, retries + 1, err)
                    continue
                failures.append(JobFailure(i, job, err, attempt, traceback.format_exc()))
                prog.fail(i, job, attempt, err)
            else:
                prog.ok(i, job, results[i])
            break
    return results, failures


def _run_dask(client, fn, jobs, retries, prog, name: str) -> tuple[list, list[JobFailure]]:
    from distributed import as_completed

    results: list = [None] * len(jobs)
    failures = []
    token = uuid.uuid4().hex[:8]
    name = name.strip('<>') or 'job'
    meta = {}
    pending = as_completed(loop=client.loop)

    def submit(i: int, attempt: int) -> None:
        fut = client.submit(fn, jobs[i], key=f'{name}-{token}-{i}-{attempt}', retries=0)
        meta[fut.key] = (i, attempt)
        pending.add(fut)

    for i in range(len(jobs)):
        submit(i, 1)
    for fut in pending:
        i, attempt = meta.pop(fut.key)
        try:
            results[i] = fut.result()
        except (Exception, asyncio.CancelledError) as exc:
            err = error_line(exc)
            if attempt <= retries:
                prog.retry(i, jobs[i], attempt, retries + 1, err)
                submit(i, attempt + 1)
            else:
                tb = ''.join(traceback.format_exception(type(exc), exc, exc.__traceback__))
                failures.append(JobFailure(i, jobs[i], err, attempt, tb))
                prog.fail(i, jobs[i], attempt, err)
        else:
            prog.ok(i, jobs[i], results[i])
        fut.release()
    failures.sort(key=lambda f: f.index)
    return results, failures


def _quiet_worker_log() -> None:
    """In a worker process: its 'Compute Failed' log entries say what run_jobs reports."""
    logging.getLogger('distributed.worker').setLevel(logging.CRITICAL)


def _quiet_worker_plugin():
    """A WorkerPlugin that runs :func:`_quiet_worker_log` on every worker, restarted ones too
    (defined here so that dask is imported only when used)."""
    from distributed import WorkerPlugin

    class QuietWorker(WorkerPlugin):
        def setup(self, worker):
            _quiet_worker_log()

    return QuietWorker()


@contextlib.contextmanager
def _quiet_local_log():
    """The scheduler's and client's entries about a failed task or a dead worker say what
    run_jobs reports (the nanny's, e.g. why it restarts a worker, stay)."""
    loggers = {logging.getLogger('distributed.scheduler'): logging.CRITICAL,
               logging.getLogger('distributed.client'): logging.ERROR}
    old = {lg: lg.level for lg in loggers}
    for lg, level in loggers.items():
        lg.setLevel(level)
    try:
        yield
    finally:
        for lg, level in old.items():
            lg.setLevel(level)


def local_cluster(workers: int = 2):
    """The LocalCluster that :func:`run_jobs` starts: ``workers`` processes with one thread
    each, on 127.0.0.1, random scheduler port, no dashboard; a task is given up at the first
    worker that dies running it and a worker holds only the task it runs. Use it as a context
    manager; ``.scheduler_address`` is what ``scheduler=`` takes (to share one cluster
    between batches)."""
    import dask
    from distributed import LocalCluster

    # worker-saturation 1.0: one task per worker thread (the default 1.1 lets a second task
    # wait on a worker and share its fate when that worker dies). dashboard_address=None
    # turns the dashboard off, but the scheduler still serves its HTTP routes (health,
    # metrics) on the config's :8787, on every interface: a random localhost port instead,
    # so two batches never race for 8787. The workers' statistical profiler (a stack sample
    # every 10 ms, for the dashboard) is off: it costs CPU and nothing here reads it.
    with dask.config.set({'distributed.scheduler.worker-saturation': 1.0,
                          'distributed.worker.profile.enabled': False}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            host='127.0.0.1', scheduler_port=0, dashboard_address=None,
                            silence_logs=logging.WARNING,
                            scheduler_kwargs={'allowed_failures': 0,
                                              'dashboard_address': '127.0.0.1:0'})


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int, n_jobs: int):
    """A ``distributed.Client``: on a new LocalCluster (``scheduler`` None or 'local') or on the
    scheduler at the address ``scheduler``; closed (and the cluster shut down) at exit."""
    try:
        from distributed import Client
    except ImportError as exc:
        raise BatchError(f'dask.distributed is not installed ({exc}): pip install -r '
                         'requirements.txt, or run with --scheduler serial') from exc

    if scheduler in (None, LOCAL):
        n = max(1, min(workers, n_jobs))
        with local_cluster(n) as cluster, _quiet_local_log(), \
                Client(cluster, set_as_default=False) as client:
            client.register_plugin(_quiet_worker_plugin(), name='usv-batch-quiet')
            yield client, f'LocalCluster({n} worker process{"es" if n > 1 else ""}, ' \
                          '1 thread each)'
    else:
        try:
            client = Client(scheduler, set_as_default=False)
        except Exception as exc:  # bad address, refused, timed out
            raise BatchError(f'--scheduler {scheduler}: cannot connect ({error_line(exc)})') \
                from exc
        with client:
            info = client.scheduler_info(n_workers=-1).get('workers', {})
            threads = sum(w.get('nthreads', 0) for w in info.values())
            yield client, (f'scheduler {scheduler} ({len(info)} workers, {threads} threads)'
                           if info else f'scheduler {scheduler} (no workers yet: the jobs '
                           'wait for one)')


def _pickle_by_value(fn: Callable, modules: list[ModuleType]) -> bytes:
    """``fn`` pickled by cloudpickle with ``modules`` by value. (dask pickles a task by
    reference whenever plain pickle can, so registering the modules alone is not enough.)"""
    import cloudpickle

    for m in modules:
        cloudpickle.register_pickle_by_value(m)
    try:
        return cloudpickle.dumps(fn)
    finally:
        for m in modules:
            cloudpickle.unregister_pickle_by_value(m)


@functools.lru_cache(maxsize=4)
def _load_shipped(blob: bytes) -> Callable:
    import cloudpickle

    return cloudpickle.loads(blob)


def _call_shipped(blob: bytes, job: Any) -> Any:
    """In a worker: the function :func:`_pickle_by_value` shipped, called on ``job``."""
    return _load_shipped(blob)(job)


def run_jobs(fn: Callable[[Any], Any], jobs: Sequence, *, scheduler: str | None = None,
             workers: int = 2, retries: int = 1, progress: TextIO | None = sys.stderr,
             label: Callable[[Any], str] = repr, describe: Callable[[Any], str] | None = None,
             on_result: Callable[[int, Any], None] | None = None,
             by_value: Iterable[ModuleType] = ()) -> BatchResult:
    """``fn(job)`` for every job, on ``scheduler`` (see the module doc); results in job order.

    ``label(job)`` names a job in progress lines, ``describe(result)`` says how it went;
    ``on_result(index, result)`` is called as each job succeeds, in completion order (to save
    results as they come).
    """
    jobs = list(jobs)
    if workers < 1:
        raise ValueError(f'workers {workers}: must be >= 1')
    if retries < 0:
        raise ValueError(f'retries {retries}: must be >= 0')
    prog = _Progress(len(jobs), progress, label, describe, on_result)
    t0 = time.perf_counter()
    if scheduler == SERIAL or not jobs:
        where = 'serial'
        prog.start('serially in this process')
        results, failures = _run_serial(fn, jobs, retries, prog)
    else:
        task = fn
        modules = [m for m in by_value if m.__name__ != '__main__']
        if modules:
            task = functools.partial(_call_shipped, _pickle_by_value(fn, modules))
        with dask_client(scheduler, workers, len(jobs)) as (client, where):
            prog.start(f'on a {where}' if where.startswith('Local') else f'on {where}')
            results, failures = _run_dask(client, task, jobs, retries, prog,
                                          name=getattr(fn, '__name__', 'job'))
    wall = time.perf_counter() - t0
    prog.end(wall)
    return BatchResult(results, failures, wall, where)


def add_arguments(parser, workers: int = 2) -> None:
    """The batch options of a command: --scheduler, --workers, --retries."""
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS|local|serial',
                        help="where the runs go: 'local' (default: a dask LocalCluster of "
                             "--workers processes), 'serial' (in this process, no dask) or a "
                             "running dask scheduler's address (tcp://host:8786)")
    parser.add_argument('--workers', type=int, default=workers, metavar='N',
                        help=f'worker processes of the LocalCluster (default {workers})')
    parser.add_argument('--retries', type=int, default=1, metavar='N',
                        help='resubmissions of a run that raised or whose worker died '
                             '(default 1)')


def check_arguments(args) -> str | None:
    """The error in the batch options, or None."""
    if args.workers < 1:
        return f'--workers {args.workers}: must be >= 1'
    if args.retries < 0:
        return f'--retries {args.retries}: must be >= 0'
    return None
