"""Matplotlib drawing of a scenario, shared by the paper figures and the comparison plots."""

from __future__ import annotations

from typing import Any

from actuator_env.scenarios.scenario import Scenario


def draw_scenario(ax: Any, scenario: Scenario, *, ticks: bool = False) -> None:
    """Obstacles (dark), actuators (squares), start (blue dot) and goal (green star) on ``ax``."""
    for poly in scenario.obstacles:
        ax.fill(poly[:, 0], poly[:, 1], color="0.15")
    ax.plot(*scenario.actuators.T, "s", color="goldenrod", mec="k", ms=8, zorder=5)
    ax.plot(*scenario.start, "o", color="tab:blue", ms=8, zorder=6)
    ax.plot(*scenario.goal, "*", color="tab:green", ms=13, zorder=6)
    xmin, ymin, xmax, ymax = scenario.bounds
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    if not ticks:
        ax.set_xticks([])
        ax.set_yticks([])
