"""Scenario generators, kept apart from the dynamics, and the scenario families (:data:`FAMILY_SPECS`).

A generator is a callable ``generator(rng) -> Scenario``. The environment calls it with its own
``np_random`` at every reset, so episodes are reproducible from the reset seed.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay

from actuator_env.blas_threads import one_blas_thread
from actuator_env.config import check_fields, require_finite
from actuator_env.errors import ConfigError, ScenarioError
from actuator_env.physics.dynamics import PAPER_STRENGTH
from actuator_env.physics.geometry import points_in_any_polygon
from actuator_env.physics.holdability import holdability
from actuator_env.scenarios.path_distance import PathDistance
from actuator_env.scenarios.scenario import DEFAULT_BOUNDS, Scenario

ScenarioGenerator = Callable[[np.random.Generator], Scenario]

# Laid out like the paper's Fig. 6: eight actuators in the 100 x 100 grid, a rectangular obstacle in
# the middle, start top left and goal bottom right. Delaunay gives ten triangles, three of which
# touch the obstacle, so the path goes around it through five triangles (four PCS cycles).
PAPER_ACTUATORS = (
    (4.0, 94.0), (62.0, 97.0), (97.0, 97.0), (39.0, 57.0),
    (81.0, 70.0), (8.0, 15.0), (63.0, 7.0), (96.0, 3.0),
)  # fmt: skip
PAPER_OBSTACLE = ((30.0, 38.0), (62.0, 38.0), (62.0, 50.0), (30.0, 50.0))
PAPER_START = (15.0, 85.0)
PAPER_GOAL = (85.0, 15.0)


def paper_scenario() -> Scenario:
    """The fixed preset modelled on the paper's eight-actuator simulation (Fig. 6)."""
    return Scenario(
        name="paper",
        actuators=np.array(PAPER_ACTUATORS),
        obstacles=(np.array(PAPER_OBSTACLE),),
        start=np.array(PAPER_START),
        goal=np.array(PAPER_GOAL),
        bounds=DEFAULT_BOUNDS,
    )


@dataclass(frozen=True)
class RandomScenarioGenerator:
    """Random layouts for training and evaluation, reproducible from the ``rng`` passed in.

    Actuators are spread by rejection sampling with a minimum spacing; obstacles are rotated
    rectangles kept clear of the actuators; start and goal are sampled inside the actuators' convex
    hull, outside obstacles, away from actuators, and connected around the obstacles.

    Attributes:
        num_actuators: Actuators per layout ``n`` (>= 3).
        num_obstacles: Obstacles per layout.
        bounds: Workspace ``(xmin, ymin, xmax, ymax)`` [units].
        margin: Distance [units] kept between actuators and the bounds.
        min_spacing: Minimum distance [units] between two actuators.
        obstacle_size: ``(min, max)`` side length [units] of an obstacle rectangle.
        clearance: Distance [units] kept between obstacles and actuators, start and goal.
        min_start_goal_distance: Minimum straight distance [units] between start and goal.
        min_goal_rate: When > 0, goals are drawn only where non-negative amplitudes of the layout's
            actuators make a minimum with at least this rate [1/time]
            (:func:`~actuator_env.physics.holdability.holdability`, the paper's assumption that the goal
            is feasible). 0 (default): any goal.
        strength: Field constant ``k`` [units^4/time] the rate is computed with.
        max_attempts: Rejection-sampling attempts before giving up with an error.
    """

    num_actuators: int = 8
    num_obstacles: int = 1
    bounds: tuple[float, float, float, float] = DEFAULT_BOUNDS
    margin: float = 3.0
    min_spacing: float = 18.0
    obstacle_size: tuple[float, float] = (6.0, 30.0)
    clearance: float = 4.0
    min_start_goal_distance: float = 40.0
    min_goal_rate: float = 0.0
    strength: float = PAPER_STRENGTH
    max_attempts: int = 10_000

    def __post_init__(self) -> None:
        check_fields(
            self,
            "generator",
            positive=("min_spacing", "strength"),
            nonneg=("margin", "clearance", "min_start_goal_distance", "min_goal_rate"),
            integers={"num_actuators": 3, "num_obstacles": 0, "max_attempts": 1},
        )
        lo, hi = self.obstacle_size
        require_finite("generator.obstacle_size[0]", lo, positive=True)
        require_finite("generator.obstacle_size[1]", hi, positive=True)
        if lo > hi:
            raise ConfigError(f"generator.obstacle_size must be (min, max) with min <= max, got {self.obstacle_size}")
        xmin, ymin, xmax, ymax = self.bounds
        area = (xmax - xmin - 2 * self.margin) * (ymax - ymin - 2 * self.margin)
        # Random sequential packing of discs stalls near 55% coverage; ask for at most half of that.
        packing = self.num_actuators * math.pi * (self.min_spacing / 2) ** 2
        if area <= 0 or packing > 0.27 * area:
            raise ConfigError(
                f"generator: {self.num_actuators} actuators with min_spacing {self.min_spacing} do not fit in "
                f"bounds {self.bounds} with margin {self.margin}; lower min_spacing or num_actuators"
            )

    def __call__(self, rng: np.random.Generator) -> Scenario:
        """Draw one scenario.

        Raises:
            ScenarioError: no valid scenario was found within ``max_attempts``.
        """
        for _ in range(self.max_attempts):
            scenario = self._attempt(rng)
            if scenario is not None:
                return scenario
        raise ScenarioError(
            f"generator: no valid scenario in {self.max_attempts} attempts; relax obstacle_size, "
            f"clearance or min_start_goal_distance"
        )

    def _actuators(self, rng: np.random.Generator) -> np.ndarray | None:
        xmin, ymin, xmax, ymax = self.bounds
        lo = np.array([xmin + self.margin, ymin + self.margin])
        hi = np.array([xmax - self.margin, ymax - self.margin])
        points = np.empty((self.num_actuators, 2))
        count = 0
        for _ in range(100 * self.num_actuators):
            candidate = rng.uniform(lo, hi)
            if count == 0 or np.min(np.linalg.norm(points[:count] - candidate, axis=1)) >= self.min_spacing:
                points[count] = candidate
                count += 1
                if count == self.num_actuators:
                    return points
        return None

    def _obstacle(self, rng: np.random.Generator, actuators: np.ndarray) -> np.ndarray | None:
        xmin, ymin, xmax, ymax = self.bounds
        width, height = rng.uniform(*self.obstacle_size, size=2)
        angle = rng.uniform(0.0, math.pi)
        centre = rng.uniform([xmin, ymin], [xmax, ymax])
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [width / 2, height / 2]
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        poly: np.ndarray = centre + corners @ rot.T
        inside = (poly[:, 0] >= xmin) & (poly[:, 0] <= xmax) & (poly[:, 1] >= ymin) & (poly[:, 1] <= ymax)
        if not inside.all():
            return None
        if _distance_to_polygon(actuators, poly).min() < self.clearance:
            return None
        return poly

    def _attempt(self, rng: np.random.Generator) -> Scenario | None:
        actuators = self._actuators(rng)
        if actuators is None:
            return None
        obstacles: list[np.ndarray] = []
        for _ in range(self.num_obstacles):
            poly = self._obstacle(rng, actuators)
            if poly is None:
                return None
            obstacles.append(poly)
        endpoints = sample_endpoints(
            rng, actuators, obstacles, self.clearance, self.min_start_goal_distance,
            goal_rate=(self.min_goal_rate, self.strength),
        )  # fmt: skip
        if endpoints is None:
            return None
        start, goal = endpoints
        try:
            scenario = Scenario(
                name="random", actuators=actuators, obstacles=tuple(obstacles), start=start, goal=goal,
                bounds=self.bounds,
            )  # fmt: skip
        except ScenarioError:
            return None
        if not math.isfinite(float(PathDistance(scenario)(start[None])[0])):
            return None
        return scenario


ENDPOINT_CANDIDATES = 64  # points drawn per attempt when sampling a start and a goal
GOAL_CHECKS = 8  # goal candidates whose holdability an attempt checks (one LP each)


def sample_endpoints(
    rng: np.random.Generator,
    actuators: np.ndarray,
    obstacles: Sequence[np.ndarray],
    clearance: float,
    min_distance: float,
    hull: Delaunay | None = None,
    goal_rate: tuple[float, float] = (0.0, PAPER_STRENGTH),
) -> tuple[np.ndarray, np.ndarray] | None:
    """A start and a goal inside the actuators' convex hull, ``clearance`` away from actuators and
    obstacles and at least ``min_distance`` apart; ``None`` if this attempt found none.

    The start is the first valid candidate point, the goal the first later one far enough from it
    (and, when ``goal_rate = (rate, k)`` has ``rate > 0``, holdable with at least that rate; up to
    :data:`GOAL_CHECKS` candidates are checked). ``hull`` is the actuators' Delaunay triangulation,
    when the caller has it already.
    """
    lo, hi = actuators.min(axis=0), actuators.max(axis=0)
    samples = rng.uniform(lo, hi, size=(ENDPOINT_CANDIDATES, 2))
    with one_blas_thread():  # the hull's first find computes its transforms (actuator_env.blas_threads)
        hull = Delaunay(actuators) if hull is None else hull
        ok = hull.find_simplex(samples) >= 0
    ok &= ~points_in_any_polygon(samples, obstacles)
    ok &= np.min(np.linalg.norm(samples[:, None] - actuators[None], axis=2), axis=1) >= clearance
    for poly in obstacles:
        ok &= _distance_to_polygon(samples, poly) >= clearance
    candidates = samples[ok]
    if candidates.shape[0] < 2:
        return None
    far = np.flatnonzero(np.linalg.norm(candidates[1:] - candidates[0], axis=1) >= min_distance)
    min_rate, strength = goal_rate
    if min_rate <= 0.0:
        return (candidates[0], candidates[1 + far[0]]) if far.size else None
    for index in far[:GOAL_CHECKS]:
        goal = candidates[1 + index]
        if holdability(goal, actuators, strength).rate >= min_rate:
            return candidates[0], goal
    return None


@dataclass(frozen=True)
class RandomEndpointsGenerator:
    """A fixed layout (actuators, obstacles) with a random start and goal at every reset.

    Attributes:
        layout: Supplies actuators, obstacles and bounds.
        clearance: Distance [units] kept between start/goal and actuators and obstacles.
        min_start_goal_distance: Minimum straight distance [units] between start and goal.
        min_goal_rate, strength: As in :class:`RandomScenarioGenerator`: goals only where a minimum
            with at least this rate [1/time] exists (0: any goal).
        max_attempts: Rejection-sampling attempts before giving up with an error.
    """

    layout: Scenario
    clearance: float = 4.0
    min_start_goal_distance: float = 40.0
    min_goal_rate: float = 0.0
    strength: float = PAPER_STRENGTH
    max_attempts: int = 1_000

    @functools.cached_property
    def hull(self) -> Delaunay:
        """Delaunay triangulation of the layout's actuators (its convex hull holds start and goal)."""
        return Delaunay(self.layout.actuators)

    def __call__(self, rng: np.random.Generator) -> Scenario:
        """Draw a start and a goal for the layout."""
        for _ in range(self.max_attempts):
            endpoints = sample_endpoints(
                rng, self.layout.actuators, self.layout.obstacles, self.clearance, self.min_start_goal_distance,
                self.hull, (self.min_goal_rate, self.strength),
            )  # fmt: skip
            if endpoints is None:
                continue
            scenario = self.layout.replace(start=endpoints[0], goal=endpoints[1])
            if math.isfinite(float(PathDistance(scenario)(scenario.start[None])[0])):
                return scenario
        raise ScenarioError(
            f"generator: no valid start and goal for {self.layout.name!r} in {self.max_attempts} attempts"
        )


def _distance_to_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance ``(B,)`` from each point to the polygon's boundary (0 inside it)."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a  # (m, 2)
    ap = points[:, None, :] - a[None]  # (B, m, 2)
    t = np.clip(np.einsum("bmj,mj->bm", ap, ab) / np.einsum("mj,mj->m", ab, ab), 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    dist = np.linalg.norm(points[:, None, :] - closest, axis=2).min(axis=1)
    return np.where(points_in_any_polygon(points, [polygon]), 0.0, dist)


@dataclass(frozen=True)
class FixedScenario:
    """A generator that returns the same ``scenario`` object at every reset (its derived data is reused).

    A class rather than a closure, so environments built on it pickle (RLlib, subprocess vector envs).
    """

    scenario: Scenario

    def __call__(self, rng: np.random.Generator) -> Scenario:
        """The fixed scenario; ``rng`` is not used."""
        return self.scenario


def fixed_scenario(scenario: Scenario) -> ScenarioGenerator:
    """A :class:`FixedScenario` generator for ``scenario``."""
    return FixedScenario(scenario)


LARGE_ACTUATORS = 20
LARGE_OBSTACLES = 3
LARGE_OBSTACLE_SIZE = (5.0, 15.0)  # [units] sides: three obstacles fit between 20 actuators
LARGE_SPACING = 10.0  # [units] between actuators: 20 of them fill 18% of the workspace, quick to draw
TWELVE_ACTUATORS = 12
TWELVE_SPACING = 15.0  # [units]: 18, the 8-actuator spacing, does not fit 12 actuators
HULL_ACTUATORS = 10
HULL_SPACING = 15.0  # [units]: as for 12 actuators (18 does not fit 10 either)
HULL_GOAL_RATE = 0.02  # [1/time]: hull-10's goals are holdable (so inside the hull), for both tasks


@dataclass(frozen=True)
class FamilySpec:
    """One scenario family of :data:`FAMILY_SPECS`: an environment preset (``scenario=name``) and what
    the benchmark suite's families draw from.

    Attributes:
        name: The preset's name.
        make: ``make(min_goal_rate) -> generator``: the family's generator, its goals holdable with at
            least ``min_goal_rate`` [1/time] (0: any); a module-level callable, so presets pickle.
        actuators, obstacles: What every layout of the family has.
        description: What the family is, in a phrase (the env card's table of presets).
    """

    name: str
    make: Callable[[float], ScenarioGenerator]
    actuators: int
    obstacles: int
    description: str


def _paper(min_goal_rate: float) -> ScenarioGenerator:
    return FixedScenario(paper_scenario())  # its own goal whatever the rate


def _paper_random(min_goal_rate: float) -> ScenarioGenerator:
    return RandomEndpointsGenerator(paper_scenario(), min_goal_rate=min_goal_rate)


def _random(min_goal_rate: float) -> ScenarioGenerator:
    return RandomScenarioGenerator(num_actuators=8, num_obstacles=1, min_goal_rate=min_goal_rate)


def _large(min_goal_rate: float) -> ScenarioGenerator:
    return RandomScenarioGenerator(
        num_actuators=LARGE_ACTUATORS, num_obstacles=LARGE_OBSTACLES, min_spacing=LARGE_SPACING,
        obstacle_size=LARGE_OBSTACLE_SIZE, min_goal_rate=min_goal_rate,
    )  # fmt: skip


def _random_12(min_goal_rate: float) -> ScenarioGenerator:
    return RandomScenarioGenerator(
        num_actuators=TWELVE_ACTUATORS, num_obstacles=1, min_spacing=TWELVE_SPACING, min_goal_rate=min_goal_rate
    )


def _hull_10(min_goal_rate: float) -> ScenarioGenerator:
    return RandomScenarioGenerator(
        num_actuators=HULL_ACTUATORS, num_obstacles=0, min_spacing=HULL_SPACING,
        min_goal_rate=max(min_goal_rate, HULL_GOAL_RATE),
    )  # fmt: skip


# The scenario families, one row each: every one is an env preset (so it trains) and may be a suite
# family (training/comparison/suite.py:SUITE_FAMILIES, which gives it its seeds).
FAMILY_SPECS: dict[str, FamilySpec] = {
    spec.name: spec
    for spec in (
        FamilySpec("paper", _paper, 8, 1, "the paper's layout (Fig. 6) with its own start and goal"),
        FamilySpec("paper-random", _paper_random, 8, 1, "the paper's layout, a random start and goal"),
        FamilySpec("random", _random, 8, 1, "random layouts, a rotated rectangular obstacle"),
        FamilySpec("large", _large, LARGE_ACTUATORS, LARGE_OBSTACLES, "random layouts, smaller obstacles"),
        FamilySpec("random-12", _random_12, TWELVE_ACTUATORS, 1, "random layouts, closer actuators"),
        FamilySpec("hull-10", _hull_10, HULL_ACTUATORS, 0, "random layouts, holdable goals (inside the hull)"),
    )
}
FAMILY_NAMES = tuple(FAMILY_SPECS)


def family(name: str, min_goal_rate: float = 0.0) -> ScenarioGenerator:
    """The generator of the scenario family ``name`` (a row of :data:`FAMILY_SPECS`; :data:`PRESETS`
    names them for the environments), its goals holdable with at least ``min_goal_rate`` [1/time]
    (0: any; ``paper`` keeps its own goal, ``hull-10``'s goals are holdable at any rate).

    Raises:
        ScenarioError: an unknown name, listing the known ones.
    """
    spec = FAMILY_SPECS.get(name)
    if spec is None:
        raise ScenarioError(f"unknown scenario family {name!r}; known: {sorted(FAMILY_NAMES)}")
    return spec.make(min_goal_rate)


# Joins family names into one mixture: "random+paper-random" (see family_mixture).
MIXTURE_SEPARATOR = "+"


@dataclass(frozen=True)
class FamilyMixture:
    """Several families as one source: each episode's scenario comes from one of ``generators``,
    picked uniformly with the episode's own ``rng`` (so an episode is still reproducible from its
    reset seed), and named for its family (``scenario.name``: ``"paper-random"``, where the family
    alone names its scenarios ``"paper"``), so an episode says which family it drew. For training one
    agent on several families; they share an actuator count and an obstacle count, since an
    environment's observation has one shape.

    Attributes:
        names: The families' names, in order.
        generators: Their generators, one per name.
    """

    names: tuple[str, ...]
    generators: tuple[ScenarioGenerator, ...]

    def __call__(self, rng: np.random.Generator) -> Scenario:
        """A scenario of the family ``rng`` picks, named for that family."""
        pick = int(rng.integers(len(self.generators)))
        return replace(self.generators[pick](rng), name=self.names[pick])


def family_mixture(spec: str, min_goal_rate: float = 0.0) -> FamilyMixture:
    """The mixture ``"a+b[+...]"`` of the families named (each as :func:`family` makes it).

    Raises:
        ScenarioError: an empty, unknown or repeated family, or families whose actuator or obstacle
            counts differ (naming each family's counts).
    """
    names = tuple(part.strip() for part in spec.split(MIXTURE_SEPARATOR))
    if "" in names:
        raise ScenarioError(f"scenario {spec!r}: an empty family name; join presets as 'random+paper-random'")
    unknown = [name for name in names if name not in FAMILY_SPECS]
    if unknown:
        raise ScenarioError(f"scenario {spec!r}: unknown family {unknown[0]!r}; known: {sorted(FAMILY_NAMES)}")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise ScenarioError(f"scenario {spec!r}: {repeated[0]!r} is named twice; a mixture's families differ")
    counts = {name: (FAMILY_SPECS[name].actuators, FAMILY_SPECS[name].obstacles) for name in names}
    if len(set(counts.values())) > 1:
        listed = ", ".join(
            f"{name}: {a} actuators, {o} obstacle{'' if o == 1 else 's'}" for name, (a, o) in counts.items()
        )
        raise ScenarioError(f"scenario {spec!r}: a mixture's families must have one shape ({listed})")
    return FamilyMixture(names, tuple(family(name, min_goal_rate) for name in names))


# Preset names the environments accept: every family (with the task's goal rate, resolve_scenario).
PRESETS: dict[str, Callable[[], ScenarioGenerator]] = {name: functools.partial(family, name) for name in FAMILY_NAMES}


def resolve_scenario(source: object, goal_rate: float = 0.0) -> ScenarioGenerator:
    """A generator from a ``Scenario``, a preset name, presets joined by ``+`` (a
    :class:`FamilyMixture`: ``"random+paper-random"``), a JSON path, JSON text (what
    :meth:`Scenario.to_json` returns) or a generator callable; a preset draws its goals holdable
    with at least ``goal_rate`` [1/time] (the hold task's rule; 0: any).

    Raises:
        ScenarioError: an unknown preset name, a mixture of families of different shapes, or a
            path that does not hold a valid scenario.
    """
    if isinstance(source, Scenario):
        return fixed_scenario(source)
    if isinstance(source, str) and source in PRESETS:
        return family(source, goal_rate)
    if isinstance(source, str) and source.lstrip().startswith("{"):
        return fixed_scenario(Scenario.from_json(source))
    # "a+b" is a mixture, unless it names a file (one that exists, or any .json: read below).
    if (
        isinstance(source, str)
        and MIXTURE_SEPARATOR in source
        and Path(source).suffix.lower() != ".json"
        and not Path(source).exists()
    ):
        return family_mixture(source, goal_rate)
    if isinstance(source, str | Path):
        path = Path(source)
        if path.suffix.lower() == ".json" or path.exists():
            return fixed_scenario(Scenario.from_json(path))
        raise ScenarioError(f"scenario {str(source)!r} is neither a preset {sorted(PRESETS)} nor a JSON file")
    if callable(source):
        return source
    raise ScenarioError(
        f"scenario must be a Scenario, a preset name {sorted(PRESETS)}, a JSON path or a generator, "
        f"got {type(source).__name__} {source!r}"
    )


__all__ = [
    "FAMILY_NAMES",
    "FAMILY_SPECS",
    "PRESETS",
    "FamilySpec",
    "FixedScenario",
    "RandomEndpointsGenerator",
    "RandomScenarioGenerator",
    "ScenarioGenerator",
    "family",
    "fixed_scenario",
    "paper_scenario",
    "resolve_scenario",
]
