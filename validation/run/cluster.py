"""Suites on a Dask cluster: a local one of N worker processes, or an existing scheduler.

``decorval run SUITE --workers N`` starts a :class:`distributed.LocalCluster` of N worker processes
(each with ``--threads`` drjit threads, 1 by default); ``--scheduler ADDRESS`` connects to a running
``dask scheduler`` instead. Without either a run stays serial, in-process.

What the projects' trackers say, and what is done about it here:

- fork-based worker processes break drjit's backends (drjit#116): workers are *spawned*
  (``distributed.worker.multiprocessing-method: spawn``);
- Mitsuba's variant and Python plugins are per process (mitsuba3#133, #457, #1542): every worker sets the
  variant and registers decorval's plugins when it starts (:class:`WorkerSetup`, a Dask ``WorkerPlugin``);
- Mitsuba objects do not pickle: what travels is plain data (the parsed suite, a case's index, the GT
  cache's path) and what comes back is a case's JSON record (:mod:`.tasks`).

Who can get in: a Dask scheduler runs whatever its clients send. The local cluster listens on the
loopback interface only (scheduler, nannies and workers; no dashboard), and a remote scheduler is reached
with Dask's TLS (:class:`distributed.security.Security`) when ``--tls-ca``, ``--tls-cert`` and
``--tls-key`` name the certificates; without them the address must be a ``tcp://`` one the user trusts.
"""
from __future__ import annotations

import logging
import os
from concurrent.futures import CancelledError
from pathlib import Path

from ..config.bounds import GT_VARIANT_ENV, MAX_THREADS, MAX_WORKERS
from ..io.errors import InputError

#: The only interface a local cluster listens on.
LOOPBACK = "127.0.0.1"


class ClusterLost(RuntimeError):
    """The scheduler went away mid-run: the journal holds every case that came back; rerunning resumes."""


try:
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPlugin
except ImportError:  # pragma: no cover - distributed is a dependency; the CLI says so if it is missing
    _WorkerPlugin = object


class WorkerSetup(_WorkerPlugin):
    """Runs in every worker process as it starts: drjit's thread count, the Mitsuba variant and decorval's
    plugins (:func:`validation.gt.plugins.register`), which are per process."""

    name = "decorval-setup"

    def __init__(self, threads: int = 1, variant: str | None = None):
        from ..gt.variant import VARIANT
        self.threads = int(threads)
        self.variant = variant or VARIANT

    def setup(self, worker=None):
        from ..gt.variant import ENV_VAR
        os.environ[ENV_VAR] = self.variant  # before this process first loads Mitsuba
        from realtime_model._dr import dr
        from ..gt import plugins
        from ..gt.variant import VARIANT
        if VARIANT != self.variant:
            raise RuntimeError(f"this worker renders GT with {VARIANT}, the run asks for {self.variant}: start it anew")
        dr.set_thread_count(self.threads)
        plugins.register()


def _security(tls: dict | None):
    if not tls:
        return None
    from distributed.security import Security
    for key, path in tls.items():
        if not Path(path).is_file():
            raise InputError(f"--tls-{key}: {path}: {'not a file' if Path(path).exists() else 'no such file'} (a PEM "
                             f"certificate or key)")
    return Security(tls_ca_file=str(tls["ca"]), tls_client_cert=str(tls["cert"]), tls_client_key=str(tls["key"]),
                    require_encryption=True)


def local_cluster(workers: int, threads: int = 1):
    """A :class:`distributed.LocalCluster` of ``workers`` spawned processes on the loopback interface only."""
    import dask
    from distributed import LocalCluster
    if not 1 <= workers <= MAX_WORKERS or not 1 <= threads <= MAX_THREADS:
        raise InputError(f"--workers {workers} --threads {threads}: allowed are 1-{MAX_WORKERS} workers of "
                         f"1-{MAX_THREADS} threads")
    with dask.config.set({"distributed.worker.multiprocessing-method": "spawn",
                          "distributed.worker.daemon": True,
                          "distributed.scheduler.allowed-failures": 3}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host=LOOPBACK,
                            dashboard_address=None, worker_dashboard_address=None, silence_logs=logging.ERROR,
                            env={k: os.environ[k] for k in ("DECORVAL_BACKEND", GT_VARIANT_ENV) if k in os.environ})


class Cluster:
    """A Dask client for a run (:mod:`validation.run.runner` submits to :attr:`client`), its local cluster if it
    started one; a context manager that closes what it started."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None, threads: int = 1,
                 tls: dict | None = None):
        if (workers is None) == (scheduler is None):
            raise InputError("give either --workers N (a local cluster) or --scheduler ADDRESS, not both")
        self.workers, self.scheduler, self.threads, self.tls = workers, scheduler, int(threads), tls
        self.cluster = self.client = None

    def __enter__(self) -> "Cluster":
        from distributed import Client
        self._quiet_logs()
        security = _security(self.tls)
        try:
            if self.scheduler is None:
                self.cluster = local_cluster(int(self.workers), self.threads)
                self.client = Client(self.cluster)
            else:
                import dask
                self.client = Client(self.scheduler, security=security,
                                     timeout=dask.config.get("distributed.comm.timeouts.connect"))
        except (OSError, TimeoutError, ValueError) as exc:
            self.close()
            where = self.scheduler or "a local cluster"
            raise InputError(f"--scheduler {where}: cannot connect ({' '.join(str(exc).split())[:300]})"
                             if self.scheduler else f"cannot start {where}: {exc}") from None
        self.client.register_plugin(WorkerSetup(self.threads))
        self._quiet_logs()
        return self

    def _quiet_logs(self) -> None:
        """distributed logs a lost connection's retries with tracebacks: the run says what happened in one line."""
        self._log_levels = getattr(self, "_log_levels", {})
        for name in ["distributed", *logging.root.manager.loggerDict]:
            if name == "distributed" or name.startswith("distributed."):
                log = logging.getLogger(name)
                self._log_levels.setdefault(name, log.level)
                log.setLevel(logging.CRITICAL)

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        for thing in (self.client, self.cluster):
            if thing is not None:
                try:
                    thing.close()
                except Exception:  # noqa: BLE001  (a scheduler already gone: nothing left to close)
                    pass
        self.client = self.cluster = None
        for name, level in getattr(self, "_log_levels", {}).items():
            logging.getLogger(name).setLevel(level)

    def describe(self) -> str:
        n = len(self.client.scheduler_info().get("workers", {})) if self.client is not None else 0
        return (f"{n} Dask worker{'s' if n != 1 else ''} ({self.threads} thread{'s' if self.threads != 1 else ''} each)"
                f" at {self.scheduler or 'a local cluster on ' + LOOPBACK}")


def _lost(cluster: Cluster, exc: BaseException) -> ClusterLost:
    where = cluster.scheduler or "the local cluster"
    return ClusterLost(f"lost the Dask scheduler at {where} ({type(exc).__name__}: {' '.join(str(exc).split())[:200]}); "
                       f"the finished cases are in the run's journal: run the same command again to resume")


def submit(cluster: Cluster, kind: str, suite, indices: list, gt_cache, signature: str, out_dir) -> list:
    """Send :mod:`.tasks`' work for the suite's angle cases (``kind`` ``"angle"``) or image cases (``"image"``)
    ``indices`` to the workers; their futures, for :func:`collect`."""
    from distributed.comm.core import CommClosedError
    from .tasks import angle_chunks, angle_records, image_task
    if not indices:
        return []
    client = cluster.client
    root = None if gt_cache is None else str(gt_cache.root)
    # an angle task takes a chunk of cases (one map and material: its GT worlds loaded once), an image task one
    task, extra, work = ((angle_records, (), angle_chunks(suite, indices)) if kind == "angle"
                         else (image_task, (str(out_dir),), indices))
    try:
        shipped = client.scatter(suite, broadcast=True, hash=False)
        return [client.submit(task, shipped, w, root, signature, *extra,
                              key=f"decorval-{kind}-{signature[:16]}-{w[0] if isinstance(w, list) else w}",
                              retries=0) for w in work]
    except (CommClosedError, OSError, TimeoutError, CancelledError) as exc:
        raise _lost(cluster, exc) from None


def collect(cluster: Cluster, futures: list):
    """Yield each case of :func:`submit`'s results, ``(index, record, cache, kernels)``, as its worker finishes
    its task (a worker that dies has its tasks rerun by the scheduler; a task that kills workers
    ``distributed.scheduler.allowed-failures`` times in turn is an error). A task's cache counts and kernels
    come with its first case; its other cases have none (``(0, 0, 0)`` and None)."""
    from distributed import as_completed
    from distributed.comm.core import CommClosedError
    from distributed.scheduler import KilledWorker
    if not futures:
        return
    try:
        for future in as_completed(futures):
            if future.status == "error":
                error = future.exception()
                if isinstance(error, KilledWorker):
                    raise ClusterLost(f"a task killed its Dask worker in every try ({error}); see the workers' logs")
                raise error  # the case's own error, as a serial run raises it
            records, cache, kernels = future.result()
            future.release()
            for k, (index, record) in enumerate(records):
                yield (index, record, cache, kernels) if k == 0 else (index, record, (0, 0, 0), None)
    except (CommClosedError, OSError, TimeoutError, CancelledError) as exc:
        raise _lost(cluster, exc) from None
