"""Where independent model runs go: a local process pool, or a Dask distributed cluster.

``Executor(workers)`` runs tasks on a ``concurrent.futures.ProcessPoolExecutor`` of
``workers`` processes; ``Executor(scheduler=ADDRESS)`` on the Dask cluster whose scheduler
listens there (``dask.distributed.Client``). Both take the same path: ``submit`` a pure
function of its (picklable) arguments, wait for the first futures done, gather their
results. Nothing is shared between tasks; a worker may cache what it loads (the engine) as
long as the cache is a function of the task's inputs.

What a scheduler is trusted with: Dask moves tasks and results as pickles, so the
scheduler and every worker of its cluster run the code this process sends and send back
objects this process unpickles (code it runs): a cluster is as trusted as this process.
Use one of your own, reachable only by you; ``tls_security`` (``--tls-ca-file``,
``--tls-cert``, ``--tls-key``) makes the connection TLS with certificates on both sides
(``distributed.Security``), so that only a scheduler whose certificate the CA signed is
talked to, and the traffic is encrypted.

``imap(fn, items)`` keeps at most ``window`` tasks in flight and yields ``(index,
result)`` as they finish, so the caller can stream results out and its memory stays flat
in the number of tasks; ``map`` returns the results in order.
"""
import concurrent.futures
import multiprocessing

from vce_ros.engine.inputs import InputError, clip, read_text, shown

MAX_WORKERS = 256  # local worker processes
IN_FLIGHT_PER_WORKER = 4  # tasks submitted ahead per worker (keeps every worker busy)


class Executor:
    """Local process pool (``workers`` processes) or a Dask cluster (``scheduler`` address).

    ``security``: a ``distributed.Security`` for a ``tls://`` scheduler (``tls_security``).
    """

    def __init__(self, workers=1, scheduler=None, security=None):
        if scheduler is None and not (isinstance(workers, int) and 1 <= workers <= MAX_WORKERS):
            raise InputError(f"workers {shown(workers)}: a whole number 1..{MAX_WORKERS} is "
                             "required")
        self.scheduler = scheduler
        self._client = self._pool = None
        if scheduler is not None:
            from dask.distributed import Client  # only a cluster run needs dask
            try:
                self._client = Client(scheduler, timeout="20s", security=security)
            except (OSError, TimeoutError, ValueError, TypeError) as exc:
                raise InputError(f"scheduler {shown(scheduler)} cannot be reached: "
                                 f"{clip(exc)}") from None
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


def tls_security(ca_file=None, cert_file=None, key_file=None, scheduler=None):
    """``distributed.Security`` of a TLS connection to ``scheduler``, or None without files.

    ``ca_file``: the CA certificate (PEM) the scheduler's certificate must be signed by;
    ``cert_file``/``key_file``: this client's certificate and key (PEM; the key may be in
    ``cert_file``). Encryption is then required. InputError when only some are given, a file
    is not a readable regular file, or ``scheduler`` is not a ``tls://`` address.
    """
    files = {"--tls-ca-file": ca_file, "--tls-cert": cert_file}
    if not any((ca_file, cert_file, key_file)):
        return None
    missing = [name for name, path in files.items() if not path]
    if missing:
        raise InputError(f"TLS needs {' and '.join(missing)} too (with --tls-key if the "
                         "key is apart from the certificate)")
    for name, path in dict(files, **{"--tls-key": key_file}).items():
        if path:
            read_text(path, name)  # a readable regular text file (PEM), or InputError
    if scheduler is None or not str(scheduler).startswith("tls://"):
        raise InputError(f"--scheduler {shown(scheduler)}: a tls://HOST:PORT address is "
                         "required with the --tls-* certificates")
    from distributed import Security  # only a cluster run needs dask
    return Security(tls_ca_file=ca_file, tls_client_cert=cert_file,
                    tls_client_key=key_file or None, require_encryption=True)
