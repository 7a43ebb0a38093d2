"""The comparison's batches (one policy variant on the cases of one family and task at one noise
level): the order they are handed out in (:func:`dispatch_order`, :func:`dispatch_units`), and
running them (:func:`run_batches`, each in its worker: :func:`_run`, the threads limited to one,
an agent checked against the cases' spaces) on local worker processes or on a running Ray cluster
(``python -m training.comparison --address ...``).

On Ray, each batch becomes one Ray task of one CPU; the episodes are the pool's, since a batch runs
the same code on the same cases and seeds wherever it runs. Ray core is enough (the ``ray`` extra
brings it); every node needs this package installed at the same version, and the agents' files at
the same paths (the shipped ones are the checkout's ``agents/``, the others ``--agents`` folders): a
task opens the path the driver names.
"""

from __future__ import annotations

import contextlib
import socket
from collections.abc import Callable, Iterable, Iterator, Sequence
from multiprocessing import get_context
from typing import Any, TypeVar

from actuator_env.cli import progress, stop_signals
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.errors import ConfigError, ModelFileError
from actuator_env.step.params import TaskKind
from baselines.registry import SCRIPTED_SPECS
from training.agents.policies import SCRIPTED_OBSERVATIONS, AgentEntry, make_policy
from training.comparison.evaluation import Episode, run_cases
from training.comparison.suite import Case, SplitName, build_suite

__all__ = [
    "PLANNING_GROUPS", "Job", "LocalPool", "RayCluster", "Workers", "check_address", "dispatch_order",
    "dispatch_units", "ray_cluster", "run_batches", "run_on", "suite_on", "workers",
]  # fmt: skip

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


Job = tuple[str, AgentEntry | None, tuple[Case, ...], float]


def _run(job: Job) -> list[Episode] | None:
    """A batch's episodes; ``None`` for an agent trained for other spaces than these cases' (:func:`_fits`,
    checked here in the worker: the model it loads is the one the batch runs, loaded once a process)."""
    name, agent, cases, noise = job
    if agent is not None and not _fits(agent, cases):
        return None
    variant = "" if agent is None else f"s{agent.seed}"
    observation = SCRIPTED_OBSERVATIONS.get(name, "vector") if agent is None else agent.observation
    return run_cases(name, lambda env: make_policy(name, env, agent), cases, noise, variant, observation)


def _run_numbered(item: tuple[int, Job]) -> tuple[int, list[Episode] | None]:
    """A numbered batch's episodes, with its number: the episodes are put back in the jobs' order."""
    number, job = item
    return number, _run(job)


def _run_unit(unit: list[tuple[int, Job]]) -> list[tuple[int, list[Episode] | None]]:
    """The numbered batches of one unit of :func:`dispatch_units`, one after another in this worker."""
    return [_run_numbered(item) for item in unit]


def _run_numbered_on_ray(item: tuple[int, Job]) -> tuple[int, list[Episode] | None]:
    """:func:`_run_numbered` as a Ray task: the worker's threads limited as the pool's are first."""
    _init_worker()
    return _run_numbered(item)


def _init_worker() -> None:
    import numba
    import torch
    from threadpoolctl import threadpool_limits

    # One process per core: torch's, BLAS's and the threaded transition's own threads would
    # oversubscribe the cores (their threads spin while they wait), costing more than they bring.
    torch.set_num_threads(1)
    numba.set_num_threads(1)
    threadpool_limits(1, user_api="blas")


def _fits(agent: AgentEntry, cases: tuple[Case, ...]) -> bool:
    """Whether ``agent`` was trained for these cases' spaces (actuator count, obstacle slots)."""
    if not agent.runs_on(cases[0].task):
        return False
    probe = ActuatorNetVectorEnv(
        1, scenario=cases[0].scenario, max_obstacles=max(len(c.scenario.obstacles) for c in cases),
        observation=agent.observation,
    )  # fmt: skip
    try:
        make_policy(agent.name, probe, agent)  # checks a residual agent against its residual spaces
    except ModelFileError as error:
        if "was trained with" in str(error):
            return False
        raise
    return True


# Scripted policies of these groups plan (PCS, its ablations, the roadmap, MPC): their batches, and a
# residual agent's around one of them, are the long ones.
PLANNING_GROUPS = ("pcs", "ablation", "roadmap", "mpc")


def _plans(name: str | None) -> bool:
    spec = SCRIPTED_SPECS.get(name or "")
    return spec is not None and spec.group in PLANNING_GROUPS


def dispatch_order(jobs: Sequence[Job]) -> list[int]:
    """The jobs' numbers in the order they are handed to the workers (not the order of the results:
    :func:`run_batches` puts those back in the jobs' order). The batches that plan come first, so no
    long one is left to run alone at the end: a scripted planner's and an agent's around one (a
    residual agent), one (family, task) after another, so that a worker meets a layout's other
    batches (other noise levels, seeds, policies) while its cache of plans still holds the layout
    (:meth:`baselines.pcs.PCSController.planned`). Then the rest, in the jobs' order."""
    groups = list(dict.fromkeys((cases[0].family, cases[0].task) for _, _, cases, _ in jobs))

    def key(number: int) -> tuple[int, int, int]:
        name, agent, cases, _ = jobs[number]
        if _plans(name if agent is None else agent.base):
            return (0, groups.index((cases[0].family, cases[0].task)), number)
        return (1, 0, number)

    return sorted(range(len(jobs)), key=key)


def dispatch_units(jobs: Sequence[Job]) -> list[list[int]]:
    """:func:`dispatch_order` in units, each handed to one worker: the batches that plan on one
    (family, task) together, so that one process plans its layouts and solves their squeezes'
    linear programs once for all of them (the caches of :meth:`baselines.pcs.PCSController.planned`
    and :func:`baselines.pcs.fields.stiffest_squeeze` are a process's: split over two workers, the
    same batches solved 1.7 times as many), then every other batch alone."""
    units: list[list[int]] = []
    together: dict[tuple[str, str], list[int]] = {}
    for number in dispatch_order(jobs):
        name, agent, cases, _ = jobs[number]
        if not _plans(name if agent is None else agent.base):
            units.append([number])
            continue
        group = (cases[0].family, cases[0].task)
        if group not in together:
            together[group] = []
            units.append(together[group])
        together[group].append(number)
    return units


class LocalPool:
    """The local worker processes (``multiprocessing``'s spawn pool), each one thread
    (:func:`_init_worker`); see :func:`workers`."""

    def __init__(self, pool: Any, processes: int) -> None:
        self._pool = pool
        self.processes = processes

    def description(self) -> str:
        """``2 processes``: where the batches ran, for the report's header."""
        return f"{self.processes} process{'es' if self.processes > 1 else ''}"

    def imap_unordered(self, function: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        """``function(item)`` for every item on the workers, yielded as they finish."""
        results: Iterator[R] = self._pool.imap_unordered(function, items)
        return results

    def map(self, function: Callable[[T], R], items: Iterable[T]) -> list[R]:
        """``function(item)`` for every item on the workers, in the items' order."""
        return list(self._pool.map(function, items))


Workers = LocalPool | RayCluster


@contextlib.contextmanager
def workers(processes: int, address: str | None) -> Iterator[Workers]:
    """The workers the batches run on, started now: ``processes`` local processes, or with an
    ``address`` the Ray cluster there (:func:`ray_cluster`).

    Inside, SIGTERM or SIGINT (whatever disposition was inherited) leaves the run as
    :class:`~actuator_env.cli.Stopped`, so the pool's exit terminates its workers instead of leaving
    them to die on a broken pipe, and a cluster's pending tasks are cancelled."""
    with stop_signals():
        if address is None:
            with get_context("spawn").Pool(processes, initializer=_init_worker) as pool:
                yield LocalPool(pool, processes)
        else:
            with ray_cluster(address) as cluster:
                yield cluster


def _suite_group(item: tuple[int, SplitName, str, TaskKind]) -> list[Case]:
    cases, split, family, task = item
    return build_suite(cases, tasks=[task], families=[family], split=split)


def suite_on(
    runner: Workers, cases: int, tasks: Sequence[TaskKind], families: Sequence[str], split: SplitName
) -> list[Case]:
    """:func:`~training.comparison.suite.build_suite`'s cases, in its order: on a local pool each
    (family, task) drawn by a worker (a case's draw depends on its seed alone), while the other
    workers draw theirs; on a Ray cluster here."""
    if not isinstance(runner, LocalPool):
        return build_suite(cases, tasks=tasks, families=families, split=split)
    groups = [(cases, split, family, task) for family in families for task in tasks]
    return [case for group in runner.map(_suite_group, groups) for case in group]


def run_on(runner: Workers, jobs: Sequence[Job]) -> tuple[list[Episode], list[Job]]:
    """Every batch's episodes on ``runner``, put back in the order of ``jobs``, and the agents' jobs
    that did not run, their cases being of other spaces than the agent was trained for
    (:func:`_fits`). A local pool takes them in :func:`dispatch_units`; a Ray cluster, each batch a
    task, in :func:`dispatch_order`."""
    results: Iterator[tuple[int, list[Episode] | None]]
    if isinstance(runner, LocalPool):
        units = [[(number, jobs[number]) for number in unit] for unit in dispatch_units(jobs)]
        results = (done for unit in runner.imap_unordered(_run_unit, units) for done in unit)
    else:
        numbered = [(number, jobs[number]) for number in dispatch_order(jobs)]
        results = runner.imap_unordered(_run_numbered_on_ray, numbered)
    batches: dict[int, list[Episode] | None] = {}
    for number, batch in progress(results, len(jobs), "batches"):
        batches[number] = batch
    episodes = [e for number in range(len(jobs)) for e in batches[number] or ()]
    return episodes, [jobs[number] for number in range(len(jobs)) if batches[number] is None]


def run_batches(jobs: Sequence[Job], processes: int, address: str | None) -> tuple[list[Episode], str, list[Job]]:
    """:func:`run_on` on :func:`workers` started for these ``jobs`` alone, and where they ran (for the
    report's header)."""
    with workers(processes, address) as runner:
        episodes, unfit = run_on(runner, jobs)
        return episodes, runner.description(), unfit
