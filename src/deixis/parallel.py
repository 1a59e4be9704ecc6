"""Independent pieces of work as Ray tasks, on a local cluster or on one started with ``ray start``: the training
runs of ``deixis train --seeds`` / ``deixis tune`` (``deixis.multirun``) and the per-policy rollouts of
``deixis evaluate --ray``. Results come back in the order the work was given, so a parallel run writes what a
serial one writes.

Ray is an optional extra (``pip install 'deixis[cluster]'``); ``ray_module`` says whether it is there.
"""

from __future__ import annotations

import socket
from contextlib import contextmanager
from typing import Any, Callable, Iterator, Sequence

from deixis.errors import DeixisError


def ray_module():
    """Ray, or None when it is not installed (``pip install 'deixis[cluster]'``)."""
    try:
        import ray
    except ImportError:
        return None
    return ray


def check_reachable(address: str, timeout: float = 5.0) -> None:
    """Refuse a ``HOST:PORT`` (or ``ray://HOST:PORT``) cluster address nothing answers at, before Ray would
    retry it for minutes; other forms (``auto``) are Ray's to resolve."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        return
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as err:
        raise DeixisError(f"--ray {address}: nothing answers there ({err.strerror or err}); start the cluster with "
                          "`ray start --head` and give the address it prints") from None


@contextmanager
def connected(ray, address: str | None) -> Iterator[None]:
    """A Ray cluster to submit to: the one this process is connected to, else a local one started here (or the
    one at ``address`` joined here), left again at the end."""
    if address:
        check_reachable(address)
    started_here = not ray.is_initialized()
    if started_here:
        try:
            ray.init(address=address or None, include_dashboard=False, logging_level="ERROR", log_to_driver=False)
        except (ConnectionError, RuntimeError, ValueError) as err:
            where = f"--ray {address}" if address else "a local Ray cluster"
            raise DeixisError(f"{where}: cannot connect or start ({str(err).splitlines()[0]}); "
                              "check the address printed by `ray start --head`") from None
    try:
        yield
    finally:
        if started_here:
            ray.shutdown()


def ray_map(fn: Callable, items: Sequence, cpus: Sequence[float], address: str | None = None, bar=None,
            result: Callable[[Any, Any, Any], Any] | None = None, retries: int = 0) -> list:
    """``[fn(item) for item in items]`` as Ray tasks (item i on ``cpus[i]`` CPUs, retried ``retries`` times when
    its worker dies), in the items' order. ``result(ray, ref, item)`` fetches a finished task's value (default
    ``ray.get``; where a failure gets its message); ``bar`` (tqdm) advances per finished item. On an error or
    Ctrl-C the unfinished tasks are cancelled."""
    ray = ray_module()
    if ray is None:
        raise DeixisError(f"--ray {address or ''}: Ray is not installed; pip install 'deixis[cluster]' (or ray)")
    fetch = result or (lambda ray_, ref, item: ray_.get(ref))
    with connected(ray, address):
        task = ray.remote(max_retries=retries)(fn)
        pending = {task.options(num_cpus=cpu).remote(item): i for i, (item, cpu) in enumerate(zip(items, cpus))}
        results: list = [None] * len(items)
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    i = pending.pop(ref)
                    results[i] = fetch(ray, ref, items[i])
                    if bar is not None:
                        bar.update(1)
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
    return results


def task_error(ray, ref, what: str) -> Any:
    """``ray.get(ref)``, with a task's failure as one DeixisError naming ``what`` (a user's error as it was)."""
    from ray.exceptions import RayTaskError

    try:
        return ray.get(ref)
    except RayTaskError as err:
        cause = err.cause if isinstance(getattr(err, "cause", None), Exception) else None
        if isinstance(cause, DeixisError):
            raise DeixisError(str(cause)) from None
        raise DeixisError(f"{what} failed on its worker ({type(cause or err).__name__}: "
                          f"{str(cause or err).splitlines()[-1] if str(cause or err) else ''})") from None


def _one_thread(call: tuple[Callable, Any, str]) -> Any:
    """``fn(item)`` of ``call = (fn, item, label)`` with torch on one thread, as evaluation runs here: a worker's
    default would use its machine's cores, beside the other tasks' MuJoCo."""
    import torch

    fn, item, _ = call
    torch.set_num_threads(1)
    return fn(item)


def each(fn: Callable, items: Sequence, ray_address: str | None = None, what: str = "item",
         names: Sequence[str] | None = None) -> list:
    """``[fn(item) for item in items]``: here, one after another (``ray_address`` None), or as one-CPU Ray tasks
    on a local cluster (``""``) or the cluster at ``ray_address``. Deterministic work gives the same results
    either way: each item runs the code it runs here, on one MuJoCo and one torch thread."""
    if ray_address is None:
        return [fn(item) for item in items]
    labels = list(names) if names is not None else [str(i + 1) for i in range(len(items))]
    calls = [(fn, item, label) for item, label in zip(items, labels)]
    return ray_map(_one_thread, calls, [1] * len(calls), ray_address or None,
                   result=lambda ray, ref, call: task_error(ray, ref, f"{what} {call[2]}"))


def check_ray_flag(address: str | None, without: str) -> None:
    """Refuse ``--ray [ADDRESS]`` before any work when Ray is missing or nothing answers at ADDRESS; ``without``
    says how to do the work without it."""
    if address is None:
        return
    if ray_module() is None:
        raise DeixisError(f"--ray {address}".rstrip() + f": Ray is not installed; pip install 'deixis[cluster]' "
                          f"(or ray), or {without}")
    if address:
        check_reachable(address)


def add_ray_flag(parser, what: str) -> None:
    """``--ray [ADDRESS]`` on a command whose independent pieces can run as Ray tasks (``what``: how)."""
    parser.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                        help=f"{what}: on a local cluster (--ray) or the one at ADDRESS (see "
                             "`ray start --head`); the results are those of a run without it (needs pip install "
                             "'deixis[cluster]')")
