"""The :class:`Scenario`: where the actuators, obstacles, start and goal are.

A scenario is data only: frozen, validated on construction, loadable from and savable to JSON. The
generators that make scenarios (the paper preset, the random family) live in
:mod:`actuator_env.scenarios.generators`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.errors import ScenarioError
from actuator_env.physics.geometry import points_in_polygon, polygon_edges, self_intersection, signed_area

FloatArray = NDArray[np.float64]

DEFAULT_BOUNDS: tuple[float, float, float, float] = (0.0, 0.0, 100.0, 100.0)
MAX_ACTUATORS = 100_000  # larger layouts are refused as absurd rather than exhausting memory
MAX_OBSTACLE_VERTICES = 100_000  # over all obstacles together
# Relative to the workspace size: closer actuators are duplicates, thinner hulls are collinear.
DUPLICATE_TOLERANCE = 1e-9
COLLINEAR_TOLERANCE = 1e-9
SCENARIO_KEYS = ("name", "actuators", "obstacles", "start", "goal", "bounds")


def _point_array(name: str, value: Any, shape: tuple[int | None, ...]) -> FloatArray:
    """Convert ``value`` to a finite float64 array of ``shape`` (``None`` = any length)."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{name} must be numbers of shape {_shape_text(shape)}, got {value!r}") from exc
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)):
        raise ScenarioError(f"{name} must have shape {_shape_text(shape)}, got shape {arr.shape}: {_short(value)}")
    bad = ~np.isfinite(arr)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ScenarioError(f"{name}{list(index)} must be finite, got {float(arr[index])}")
    arr.setflags(write=False)
    return arr


def _shape_text(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("m" if s is None else str(s) for s in shape) + ")"


def _short(value: Any, limit: int = 120) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


@dataclass(frozen=True, eq=False)
class Scenario:
    """One deployment: actuator layout, obstacles, start and goal in a rectangular workspace.

    Attributes:
        actuators: Actuator positions ``(n, 2)`` [units], n >= 3, distinct, not all collinear.
        obstacles: Polygons, each ``(m, 2)`` [units] with m >= 3 vertices, simple, non-degenerate.
        start: Initial element position ``(2,)`` [units], inside the bounds and outside obstacles.
        goal: Desired final position ``(2,)`` [units], inside the bounds and outside obstacles.
        bounds: Workspace ``(xmin, ymin, xmax, ymax)`` [units]; defaults to the paper's 100 x 100.
        name: Free-form label.

    Raises:
        ScenarioError: on construction, naming the invalid field and its value.
    """

    actuators: FloatArray
    start: FloatArray
    goal: FloatArray
    obstacles: tuple[FloatArray, ...] = ()
    bounds: tuple[float, float, float, float] = DEFAULT_BOUNDS
    name: str = field(default="")

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ScenarioError(f"name must be a string, got {self.name!r}")
        bounds = _point_array("bounds", self.bounds, (4,))
        xmin, ymin, xmax, ymax = (float(v) for v in bounds)
        if not (xmax > xmin and ymax > ymin):
            raise ScenarioError(f"bounds must satisfy xmin < xmax and ymin < ymax, got {tuple(bounds)}")
        object.__setattr__(self, "bounds", (xmin, ymin, xmax, ymax))

        actuators = _point_array("actuators", self.actuators, (None, 2))
        n = actuators.shape[0]
        if n < 3:
            raise ScenarioError(f"actuators must hold at least 3 positions, got {n}")
        if n > MAX_ACTUATORS:
            raise ScenarioError(f"actuators holds {n} positions, more than the limit {MAX_ACTUATORS}")
        object.__setattr__(self, "actuators", actuators)
        self._check_inside("actuators", actuators)
        self._check_distinct(actuators)
        self._check_not_collinear(actuators)

        obstacles_value: object = self.obstacles
        if isinstance(obstacles_value, np.ndarray | str | bytes) or not isinstance(obstacles_value, Sequence):
            raise ScenarioError(
                f"obstacles must be a list of polygons, got {type(self.obstacles).__name__} {_short(self.obstacles)}"
            )
        obstacles = tuple(_point_array(f"obstacles[{k}]", poly, (None, 2)) for k, poly in enumerate(self.obstacles))
        total = sum(p.shape[0] for p in obstacles)
        if total > MAX_OBSTACLE_VERTICES:
            raise ScenarioError(f"obstacles hold {total} vertices, more than the limit {MAX_OBSTACLE_VERTICES}")
        for k, poly in enumerate(obstacles):
            self._check_polygon(k, poly)
            inside = points_in_polygon(actuators, poly)
            if inside.any():
                i = int(np.argmax(inside))
                raise ScenarioError(
                    f"actuators[{i}] {actuators[i].tolist()} lies inside obstacles[{k}] (or on its boundary)"
                )
        object.__setattr__(self, "obstacles", obstacles)

        for name in ("start", "goal"):
            point = _point_array(name, getattr(self, name), (2,))
            object.__setattr__(self, name, point)
            self._check_inside(name, point[None, :])
            for k, poly in enumerate(obstacles):
                if points_in_polygon(point[None, :], poly)[0]:
                    raise ScenarioError(f"{name} {point.tolist()} lies inside obstacles[{k}] (or on its boundary)")

    # --- validation helpers -------------------------------------------------------------------
    @property
    def size(self) -> float:
        """Workspace diagonal [units]: the length scale for tolerances and normalization."""
        xmin, ymin, xmax, ymax = self.bounds
        return math.hypot(xmax - xmin, ymax - ymin)

    def _check_inside(self, name: str, points: FloatArray) -> None:
        xmin, ymin, xmax, ymax = self.bounds
        outside = (points[:, 0] < xmin) | (points[:, 0] > xmax) | (points[:, 1] < ymin) | (points[:, 1] > ymax)
        if outside.any():
            i = int(np.argmax(outside))
            where = f"{name}[{i}]" if points.shape[0] > 1 or name == "actuators" else name
            raise ScenarioError(f"{where} {points[i].tolist()} lies outside bounds {self.bounds}")

    def _check_distinct(self, actuators: FloatArray) -> None:
        order = np.lexsort((actuators[:, 1], actuators[:, 0]))
        sorted_pts = actuators[order]
        gaps = np.linalg.norm(np.diff(sorted_pts, axis=0), axis=1)
        close = np.flatnonzero(gaps <= DUPLICATE_TOLERANCE * self.size)
        if close.size:
            i, j = sorted((int(order[close[0]]), int(order[close[0] + 1])))
            raise ScenarioError(f"actuators[{i}] and actuators[{j}] coincide at {actuators[i].tolist()}")

    def _check_not_collinear(self, actuators: FloatArray) -> None:
        centred = actuators - actuators.mean(axis=0)
        singular = np.linalg.svd(centred, compute_uv=False)
        if singular[-1] <= COLLINEAR_TOLERANCE * self.size * math.sqrt(actuators.shape[0]):
            raise ScenarioError(
                f"actuators are all collinear (no triangle can be formed): {_short(actuators.tolist())}"
            )

    def _check_polygon(self, k: int, poly: FloatArray) -> None:
        name = f"obstacles[{k}]"
        if poly.shape[0] < 3:
            raise ScenarioError(f"{name} must have at least 3 vertices, got {poly.shape[0]}: {poly.tolist()}")
        self._check_inside(name, poly)
        crossing = self_intersection(poly)
        if crossing is not None:
            i, j = crossing
            raise ScenarioError(f"{name} is not a simple polygon: edge {i} crosses edge {j}: {poly.tolist()}")
        if abs(signed_area(poly)) <= DUPLICATE_TOLERANCE * self.size**2:
            raise ScenarioError(f"{name} is degenerate (zero area): {poly.tolist()}")

    # --- derived values -------------------------------------------------------------------------
    @cached_property
    def edges(self) -> tuple[FloatArray, FloatArray]:
        """Every obstacle edge as ``(starts (E, 2), ends (E, 2))`` [units], read-only; computed once
        (look-aheads step the same layout many times)."""
        starts, ends = polygon_edges(self.obstacles)
        starts.setflags(write=False)
        ends.setflags(write=False)
        return starts, ends

    @property
    def num_actuators(self) -> int:
        """Number of actuators ``n``."""
        return int(self.actuators.shape[0])

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed, validated again."""
        values = {key: getattr(self, key) for key in SCENARIO_KEYS}
        values.update(changes)
        return Scenario(**values)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(json.dumps(self.to_dict(), sort_keys=True))

    # --- serialization ------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (lists and floats), the JSON schema of scenario files."""
        return {
            "name": self.name,
            "bounds": list(self.bounds),
            "actuators": self.actuators.tolist(),
            "obstacles": [poly.tolist() for poly in self.obstacles],
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "scenario") -> Scenario:
        """Build a scenario from plain data; an unknown or missing key is an error.

        Args:
            data: Mapping with keys ``actuators``, ``start``, ``goal`` and optional ``obstacles``,
                ``bounds``, ``name``.
            source: Where the data came from, named in error messages.
        """
        if not isinstance(data, Mapping):
            raise ScenarioError(f"{source}: expected a JSON object, got {type(data).__name__}")
        unknown = sorted(set(data) - set(SCENARIO_KEYS))
        if unknown:
            raise ScenarioError(f"{source}: unknown key(s) {unknown}; valid keys are {list(SCENARIO_KEYS)}")
        missing = [key for key in ("actuators", "start", "goal") if key not in data]
        if missing:
            raise ScenarioError(f"{source}: missing required key(s) {missing}")
        kwargs = dict(data)
        if "bounds" in kwargs:
            kwargs["bounds"] = tuple(_point_array("bounds", kwargs["bounds"], (4,)).tolist())
        try:
            return cls(**kwargs)
        except ScenarioError as exc:
            raise ScenarioError(f"{source}: {exc}") from None

    def to_json(self, path: str | Path | None = None) -> str:
        """Serialize to JSON text; also write it to ``path`` when given."""
        text = json.dumps(self.to_dict(), indent=2)
        if path is not None:
            Path(path).write_text(text + "\n", encoding="utf-8")
        return text

    @classmethod
    def from_json(cls, source: str | Path) -> Scenario:
        """Load a scenario from JSON text (what :meth:`to_json` returns: a string starting with ``{``)
        or from a scenario file (a path), parsed as data only.

        Raises:
            ScenarioError: the file is missing, the text is not valid JSON, or it describes an invalid
                scenario; the message names the file (or says the text was given directly).
        """
        if isinstance(source, str) and source.lstrip().startswith("{"):
            text, where = source, "scenario JSON text"
        else:
            file = Path(source)
            where = f"scenario file {str(file)!r}"
            try:
                text = file.read_text(encoding="utf-8")
            except OSError as exc:
                raise ScenarioError(f"{where} cannot be read: {exc.strerror}") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ScenarioError(
                f"{where} is not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
            ) from None
        return cls.from_dict(data, source=where)
