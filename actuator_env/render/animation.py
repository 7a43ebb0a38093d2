"""An episode as an animated GIF: the field's heat map under the amplitudes of each step, the actuators
shaded by amplitude and the element's trail (matplotlib and its Pillow writer; optional, like all
drawing)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics.field import potential
from actuator_env.render.matplotlib_view import draw_scenario
from actuator_env.scenarios.scenario import Scenario

GRID = 90  # heat-map cells per side
FPS = 12  # frames per second of the GIF
FLOOR = 1e-2  # lowest shade of the logarithmic colour scale, as a fraction of the scale's top
TOP_QUANTILE = 0.98  # the scale's top: this quantile of the frame's potential (its maximum is at an actuator)


def animate_episode(
    path: Path,
    scenario: Scenario,
    positions: NDArray[np.float64],
    amplitudes: Sequence[NDArray[np.float64]],
    strength: float,
    title: str,
    every: int = 1,
    labels: Sequence[str] | None = None,
) -> Path:
    """Write ``path`` (a GIF): frame ``t`` shows the field of ``amplitudes[t]`` ``(n,)`` held over step
    ``t``, the trail ``positions[: t + 2]`` (``positions`` ``(T + 1, 2)``) and ``labels[t]`` (e.g. the
    planner's step kind) under ``title``; every ``every``-th step is drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.colors import LogNorm

    xmin, ymin, xmax, ymax = scenario.bounds
    xs, ys = np.meshgrid(np.linspace(xmin, xmax, GRID), np.linspace(ymin, ymax, GRID))
    grid = np.column_stack([xs.ravel(), ys.ravel()])
    frames = list(range(0, len(amplitudes), every))
    fig, ax = plt.subplots(figsize=(5, 5))
    heat = ax.imshow(
        np.full((GRID, GRID), FLOOR), origin="lower", extent=(xmin, xmax, ymin, ymax), cmap="YlOrRd",
        norm=LogNorm(vmin=FLOOR, vmax=1.0), alpha=0.85,
    )  # fmt: skip
    draw_scenario(ax, scenario)
    shades = ax.scatter(
        scenario.actuators[:, 0], scenario.actuators[:, 1], s=90, marker="s", c=np.zeros(scenario.num_actuators),
        cmap="Greys", vmin=0.0, vmax=1.0, edgecolors="goldenrod", linewidths=2, zorder=7,
    )  # fmt: skip
    (trail,) = ax.plot([], [], "-", color="tab:blue", lw=2, zorder=8)
    (element,) = ax.plot([], [], "o", color="tab:blue", mec="k", ms=7, zorder=9)
    caption = ax.set_title(title, fontsize=9)

    def draw(t: int) -> tuple[Any, ...]:
        a = np.asarray(amplitudes[t], dtype=np.float64)
        field = potential(grid, scenario.actuators, a, strength).reshape(GRID, GRID)
        top = float(np.quantile(field, TOP_QUANTILE))
        heat.set_data(np.clip(field / top, FLOOR, 1.0) if top > 0.0 else np.full_like(field, FLOOR))
        shades.set_array(np.abs(a))
        trail.set_data(positions[: t + 2, 0], positions[: t + 2, 1])
        element.set_data([positions[t + 1, 0]], [positions[t + 1, 1]])
        step = f"step {t + 1}" + (f": {labels[t]}" if labels is not None else "")
        caption.set_text(f"{title}\n{step}")
        return heat, shades, trail, element, caption

    animation = FuncAnimation(fig, draw, frames=frames, blit=False)
    animation.save(str(path), writer=PillowWriter(fps=FPS), dpi=80)
    plt.close(fig)
    return path
