"""Where the tasks of a sweep run: a local process pool, a Ray cluster, or Slurm (submitit).

Every backend is a function
``backend(tasks, *, work, workers, poll, address, local, log_dir, options)`` that runs ``work``
(:func:`~landmark_rl.experiments.worker.execute_task`, passed in by the sweep driver so that
this module imports neither the driver nor the worker) on every task, calls ``poll()``
regularly (the progress display reads the store), raises the first task failure as an error and
lets ``KeyboardInterrupt`` through after stopping its workers. Workers write to the store; the store
is the only channel back, so the backends differ only in how they start work.

The ``ray`` and ``slurm`` backends need the results directory on a filesystem every worker sees.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from landmark_rl.errors import LandmarkRLError

BACKENDS = ("local", "ray", "slurm")
_POLL_SECONDS = 0.5
# One BLAS thread per worker: the workers already fill the cores.
_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class TaskFailed(LandmarkRLError):
    """A worker raised; the message names the task's first run and the error."""


def get_backend(name: str) -> Callable[..., None]:
    """The backend function for a name in :data:`BACKENDS`."""
    table = {"local": run_local, "ray": run_ray, "slurm": run_slurm}
    if name not in table:
        raise LandmarkRLError(
            f"--backend: unknown backend {name!r}; expected one of {', '.join(BACKENDS)}"
        )
    return table[name]


def check_options(backend: str, address: str | None, local: bool) -> None:
    """Reject options that the chosen backend does not take (before any work starts)."""
    get_backend(backend)
    if address and backend != "ray":
        raise LandmarkRLError(f"--address is for the ray backend; the {backend} backend takes none")
    if local and backend != "slurm":
        raise LandmarkRLError(f"--local is for the slurm backend; the {backend} backend takes none")


def _describe(task: Any) -> str:
    first = task.addresses[0]
    return f"{first.domain}/{first.algorithm} runs {first.run}..{task.addresses[-1].run}"


def _fail(task: Any, error: BaseException) -> TaskFailed:
    message = str(error).splitlines()[0] if str(error) else ""
    # A LandmarkRLError is already a sentence for the user (a plug-in's bad output, say); any
    # other exception is named by its type.
    kind = "" if isinstance(error, LandmarkRLError) else f"{type(error).__name__}: "
    return TaskFailed(f"task {_describe(task)} failed: {kind}{message}")


# ----------------------------------------------------------------------------- local


def run_local(
    tasks: Sequence[Any],
    *,
    work: Callable[[Any], int],
    workers: int,
    poll: Callable[[], None],
    address: str | None = None,
    local: bool = False,
    log_dir: Path | None = None,
    options: dict[str, Any] | None = None,
) -> None:
    """A process pool (spawn start method) over ``workers`` processes."""
    check_options("local", address, local)
    for key, value in _THREAD_ENV.items():
        os.environ.setdefault(key, value)
    _quiet_resource_tracker()
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(tasks)) or 1,
        mp_context=context,
        initializer=_ignore_interrupts,
    )
    futures: dict[Future, Any] = {}
    try:
        futures = {pool.submit(work, task): task for task in tasks}
        order = {future: i for i, future in enumerate(futures)}
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=_POLL_SECONDS, return_when=FIRST_COMPLETED)
            poll()
            for future in sorted(finished, key=order.__getitem__):  # report the first task's error
                error = future.exception()
                if isinstance(error, KeyboardInterrupt):
                    raise KeyboardInterrupt  # Ctrl-C reached the worker before this process
                if error is not None:
                    raise _fail(futures[future], error)
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def _ignore_interrupts() -> None:
    """Pool workers leave Ctrl-C to the driver, which stops them (see :func:`_stop_pool`).

    A terminal sends SIGINT to the whole process group; a worker interrupted in the middle of
    writing to the pool's pipes would make the executor's threads print tracebacks.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the driver's terminate() must still stop us
    _exit_with_parent()


#: The resource tracker's warning after a driver killed outright: the tracker then removes the
#: pool's semaphores itself, as it should; the warning says only that the driver could not.
_TRACKER_WARNING = "ignore:resource_tracker:UserWarning"


def _quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker (if not running) without its leak warning.

    The tracker is a separate process started with this interpreter's ``-W`` options; after a
    SIGKILLed driver it cleans up the pool's semaphores and would print "There appear to be N
    leaked semaphore objects", which is noise: nothing is left behind.
    """
    if _TRACKER_WARNING not in sys.warnoptions:
        sys.warnoptions.append(_TRACKER_WARNING)
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()


def _die_with_parent() -> None:
    """Linux: have the kernel send SIGTERM to this worker when its driver dies (immediately,
    even while a compiled kernel holds the GIL and no Python thread can run)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, int(signal.SIGTERM), 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _exit_with_parent() -> None:
    """A worker whose driver died (SIGKILL) exits at once (Linux) or within 0.1 s, instead of
    running on."""
    driver = multiprocessing.parent_process()
    parent = driver.pid if driver is not None and driver.pid is not None else os.getppid()
    _die_with_parent()
    if os.getppid() != parent:  # the driver died before the request was made
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(0.1)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="landmark-rl-parent-watch", daemon=True).start()


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    # Terminating the workers is safe because every result file is written atomically. Kill them
    # first, then shut down and wait: the executor then sees a broken pool and tears its queues
    # and threads down in order (shutting down without waiting first races its feeder thread
    # against the closing pipes, which prints "Bad file descriptor" tracebacks at exit).
    processes = list(getattr(pool, "_processes", {}).values())
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5)
    pool.shutdown(wait=True, cancel_futures=True)


# ----------------------------------------------------------------------------- ray


def run_ray(
    tasks: Sequence[Any],
    *,
    work: Callable[[Any], int],
    workers: int,
    poll: Callable[[], None],
    address: str | None = None,
    local: bool = False,
    log_dir: Path | None = None,
    options: dict[str, Any] | None = None,
) -> None:
    """Ray tasks (one CPU each) on the cluster at ``address``, or on a local Ray instance.

    An already initialised Ray (``ray.init`` called by the caller) is used as it is.
    """
    try:  # an optional extra, imported only when this backend runs
        import ray
    except ImportError:
        raise LandmarkRLError("the ray backend needs ray: pip install 'landmark-rl[ray]'") from None
    check_options("ray", address, local)
    started_here = False
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        started_here = True
    remote = ray.remote(num_cpus=1, max_retries=0)(work)
    refs: dict[Any, Any] = {}
    try:
        refs = {remote.remote(task): task for task in tasks}
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1, timeout=_POLL_SECONDS)
            poll()
            for ref in ready:
                try:
                    ray.get(ref)
                except Exception as error:  # a RayTaskError wraps the worker's exception
                    raise _fail(refs[ref], getattr(error, "cause", None) or error) from None
    except BaseException:
        for ref in refs:
            try:
                ray.cancel(ref, force=True)
            except Exception:
                pass
        raise
    finally:
        if started_here:
            ray.shutdown()


# ----------------------------------------------------------------------------- slurm


def run_slurm(
    tasks: Sequence[Any],
    *,
    work: Callable[[Any], int],
    workers: int,
    poll: Callable[[], None],
    address: str | None = None,
    local: bool = False,
    log_dir: Path | None = None,
    options: dict[str, Any] | None = None,
) -> None:
    """A Slurm job array via submitit (one task per array element, ``workers`` at a time).

    With ``local=True`` submitit's LocalExecutor runs the jobs as local processes instead (for
    testing), at most ``workers`` at a time. ``options`` go to ``update_parameters`` (e.g.
    ``slurm_partition``, ``timeout_min``).
    """
    try:  # an optional extra, imported only when this backend runs
        import submitit
    except ImportError:
        raise LandmarkRLError(
            "the slurm backend needs submitit: pip install 'landmark-rl[slurm]'"
        ) from None
    check_options("slurm", address, local)
    folder = Path(log_dir or ".submitit") / "%j"
    parameters = {"timeout_min": 240, "cpus_per_task": 1}
    parameters.update(options or {})
    executor: submitit.Executor
    if local:
        # LocalExecutor starts every submitted job at once; keep at most ``workers`` running.
        executor = submitit.LocalExecutor(folder=folder)
        executor.update_parameters(timeout_min=parameters["timeout_min"])
    else:
        executor = submitit.AutoExecutor(folder=folder, cluster="slurm")
        executor.update_parameters(slurm_array_parallelism=workers, **parameters)
    queue = list(tasks)
    running: list[tuple[Any, Any]] = []
    jobs: list[Any] = []
    try:
        if not local:
            jobs = executor.map_array(work, queue)
            running, queue = list(zip(jobs, queue, strict=True)), []
        while queue or running:
            while local and queue and len(running) < workers:
                task = queue.pop(0)
                job = executor.submit(work, task)
                jobs.append(job)
                running.append((job, task))
            time.sleep(_POLL_SECONDS)
            poll()
            running = _collect_finished(running)
    except BaseException:
        for job in jobs:
            try:
                if not job.done():
                    job.cancel(check=False)
            except Exception:
                pass
        raise


def _collect_finished(running: list[tuple[Any, Any]]) -> list[tuple[Any, Any]]:
    """The jobs still running; raises TaskFailed for the first job that failed."""
    still = []
    for job, task in running:
        if not job.done():
            still.append((job, task))
            continue
        try:
            job.result()
        except Exception as error:  # submitit's FailedJobError carries the worker traceback
            raise _fail(task, error) from None
    return still
