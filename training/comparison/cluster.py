"""The comparison's batches on a running Ray cluster (``python -m training.comparison --address ...``).

Each batch, the work unit of the local process pool (one policy on the cases of one family and task
at one noise level), becomes one Ray task of one CPU; the episodes are the pool's, since a batch
runs the same code on the same cases and seeds wherever it runs. Ray core is enough (the ``ray``
extra brings it); every node needs this package installed at the same version, and the agents'
files at the same paths (the shipped ones are the checkout's ``agents/``, the others ``--agents``
folders): a task opens the path the driver names.
"""

from __future__ import annotations

import contextlib
import socket
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

from actuator_env.errors import ConfigError

T = TypeVar("T")
R = TypeVar("R")
TASK_CPUS = 1  # a batch is one process's work: the local pool's workers run one thread each too
CONNECT_SECONDS = 10.0  # how long check_address waits for a HOST:PORT to answer [s]


def import_ray(address: str) -> Any:
    """Ray, or a :class:`ConfigError` naming ``--address`` and how to install it."""
    try:
        import ray
    except ModuleNotFoundError as error:
        missing = f"{error.name} is not installed"
    else:
        if hasattr(ray, "init"):
            return ray
        missing = f"the ray found on the path, {list(ray.__path__)}, is a folder, not the package"
    raise ConfigError(
        f"--address {address}: running on a Ray cluster needs Ray ({missing}): "
        "pip install 'actuatornet[ray]' (or, in a checkout, pip install -e '.[train,ray]'); "
        "without --address the comparison runs on local processes (--jobs)"
    )


def check_address(address: str) -> None:
    """Check ``--address`` before any work: Ray is installed, and ``address`` is ``auto`` or a
    ``HOST:PORT`` that accepts a connection (Ray itself would retry an unreachable one for minutes).

    Raises:
        ConfigError: naming ``--address`` and its value.
    """
    host, _, port = address.rpartition(":")
    if address != "auto" and (not host or not port.isdigit()):
        raise ConfigError(f"--address {address}: expected auto or HOST:PORT (the head's GCS port, 6379 by default)")
    import_ray(address)
    if address == "auto":
        return  # Ray finds the cluster (RAY_ADDRESS, or the one ray start started here) or says none is there
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_SECONDS).close()
    except OSError as error:
        raise ConfigError(
            f"--address {address}: nothing answers there ({error}); is `ray start --head` running on {host}?"
        ) from None


class RayCluster:
    """A connected Ray cluster that maps a function over items as Ray tasks (see :func:`ray_cluster`)."""

    def __init__(self, ray: Any, address: str) -> None:
        self._ray = ray
        self.address = address
        self._pending: list[Any] = []

    def cpus(self) -> int:
        """The cluster's CPUs (as Ray counts them, over all its nodes)."""
        return int(self._ray.cluster_resources().get("CPU", 0))

    def description(self) -> str:
        """``the Ray cluster at auto (8 CPUs)``: where the batches ran, for the report's header."""
        return f"the Ray cluster at {self.address} ({self.cpus()} CPUs)"

    def imap_unordered(self, function: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        """``function(item)`` for every item, each a Ray task of :data:`TASK_CPUS` CPU, yielded as they
        finish (like ``multiprocessing.Pool.imap_unordered``). ``function`` must be importable by
        its module's name on the workers (it is pickled by reference). A task's exception is raised
        here, with the worker's traceback."""
        remote = self._ray.remote(num_cpus=TASK_CPUS)(function)
        self._pending = [remote.remote(item) for item in items]
        while self._pending:
            done, self._pending = self._ray.wait(self._pending, num_returns=1)
            yield self._ray.get(done[0])

    def cancel(self) -> None:
        """Cancel the tasks not finished yet (after a stop signal or an error)."""
        for ref in self._pending:
            self._ray.cancel(ref, force=True)
        self._pending = []


@contextlib.contextmanager
def ray_cluster(address: str) -> Iterator[RayCluster]:
    """Connect to the running Ray cluster at ``address`` (``auto``: the one ``ray start`` started on this
    machine; else ``HOST:PORT``); on leaving, cancel the tasks still pending and disconnect (the
    cluster itself keeps running: ``ray stop`` ends it).

    Raises:
        ConfigError: Ray is not installed, or no cluster answers at ``address``.
    """
    ray = import_ray(address)
    try:
        ray.init(address=address, log_to_driver=False)
    except ConnectionError as error:
        raise ConfigError(
            f"--address {address}: no Ray cluster there ({error}); start one with `ray start --head` "
            "(then --address auto on that machine)"
        ) from None
    cluster = RayCluster(ray, address)
    try:
        yield cluster
    finally:
        try:
            cluster.cancel()
        finally:
            ray.shutdown()
