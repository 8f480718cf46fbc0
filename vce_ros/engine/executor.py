"""Where independent model runs go: a local process pool, or a Dask distributed cluster.

``Executor(workers)`` runs tasks on a ``concurrent.futures.ProcessPoolExecutor`` of
``workers`` processes; ``Executor(scheduler=ADDRESS)`` on the Dask cluster whose scheduler
listens there (``dask.distributed.Client``). Both take the same path: ``submit`` a pure
function of its (picklable) arguments, wait for the first futures done, gather their
results. Nothing is shared between tasks; a worker may cache what it loads (the engine) as
long as the cache is a function of the task's inputs.

``imap(fn, items)`` keeps at most ``window`` tasks in flight and yields ``(index,
result)`` as they finish, so the caller can stream results out and its memory stays flat
in the number of tasks; ``map`` returns the results in order.
"""
import concurrent.futures
import multiprocessing

from vce_ros.engine.inputs import InputError, shown

IN_FLIGHT_PER_WORKER = 4  # tasks submitted ahead per worker (keeps every worker busy)


class Executor:
    """Local process pool (``workers`` processes) or a Dask cluster (``scheduler`` address)."""

    def __init__(self, workers=1, scheduler=None):
        if scheduler is None and not (isinstance(workers, int) and workers >= 1):
            raise InputError(f"workers {shown(workers)}: a whole number >= 1 is required")
        self.scheduler = scheduler
        self._client = self._pool = None
        if scheduler is not None:
            from dask.distributed import Client  # only a cluster run needs dask
            try:
                self._client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"scheduler {shown(scheduler)} cannot be reached: "
                                 f"{exc}") from None
            self.workers = max(1, sum(self._client.nthreads().values()))
        else:
            self.workers = workers
            self._pool = concurrent.futures.ProcessPoolExecutor(
                workers, mp_context=multiprocessing.get_context())

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Shut the pool down (or disconnect from the cluster, which goes on)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        if self._client is not None:
            self._client.close()

    def _submit(self, fn, item):
        if self._client is not None:
            return self._client.submit(fn, item, pure=False)
        return self._pool.submit(fn, item)

    def _wait_first(self, pending):
        """(done, still pending) once at least one of ``pending`` is done."""
        if self._client is not None:
            from dask.distributed import wait
            done, rest = wait(list(pending), return_when="FIRST_COMPLETED")
            return done, set(rest)
        return concurrent.futures.wait(pending, return_when=concurrent.futures.FIRST_COMPLETED)

    def imap(self, fn, items, window=None):
        """Yield ``(index, fn(item))`` in completion order, at most ``window`` in flight.

        A task's exception is raised here (the remaining tasks are cancelled by ``close``).
        """
        window = window or IN_FLIGHT_PER_WORKER * self.workers
        todo = enumerate(items)
        index_of, pending = {}, set()
        while True:
            for i, item in todo:
                fut = self._submit(fn, item)
                index_of[fut] = i
                pending.add(fut)
                if len(pending) >= window:
                    break
            if not pending:
                return
            done, pending = self._wait_first(pending)
            for fut in sorted(done, key=index_of.get):
                yield index_of.pop(fut), fut.result()

    def map(self, fn, items):
        """``[fn(item) for item in items]``, run on the executor."""
        out = {}
        for i, result in self.imap(fn, items):
            out[i] = result
        return [out[i] for i in range(len(out))]
