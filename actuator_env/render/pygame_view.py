"""Frames of the environment: the potential as a heat map, actuators, obstacles, element, trail, goal.

Drawn with pygame, as Gymnasium's classic-control environments are, so ``"rgb_array"`` works
headless and ``"human"`` opens a window. The heat map is the field kernel evaluated on a pixel grid.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled
from matplotlib import colormaps
from numpy.typing import NDArray

from actuator_env.physics.field import potential
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]

FRAME_SIZE = 480  # [pixels], square frames
HEAT_DOWNSAMPLE = 4  # the field is evaluated on a grid this many times coarser, then smoothed up
HEAT_PERCENTILE = 99.0  # colour scale saturates here, so the 1/d^2 peaks don't wash out the rest
ACTUATOR_PIXELS = 7  # half side of an actuator square at full amplitude
ELEMENT_PIXELS = 6
COLOURS: dict[str, tuple[int, int, int]] = {
    "obstacle": (40, 40, 40),
    "actuator_on": (255, 210, 0),
    "actuator_off": (120, 120, 120),
    "actuator_attract": (0, 170, 255),
    "outline": (255, 255, 255),
    "element": (230, 30, 30),
    "trail": (255, 120, 120),
    "goal": (40, 220, 90),
}


def heat_values(points: FloatArray, scenario: Scenario, amplitudes: FloatArray, strength: float) -> FloatArray:
    """Signed log-scaled potential at ``points (B, 2)``: ``sign(U) log(1 + |U| / U_ref)``.

    ``U_ref`` is the potential of a unit actuator at the workspace diagonal, so values are comparable
    across scenarios.
    """
    u = potential(points, scenario.actuators, amplitudes, strength)
    u_ref = strength / scenario.size**2
    u = np.nan_to_num(u, nan=0.0, posinf=np.finfo(np.float64).max, neginf=-np.finfo(np.float64).max)
    return np.asarray(np.sign(u) * np.log1p(np.abs(u) / u_ref))


class FieldRenderer:
    """Draws frames of one environment; keeps the pygame window for ``"human"``."""

    def __init__(self, render_mode: str, fps: int) -> None:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # no greeting on stdout from a library
        try:
            import pygame
        except ModuleNotFoundError:
            # Gymnasium's own error for a missing optional dependency, as its classic-control envs raise.
            raise DependencyNotInstalled(
                'rendering needs pygame: pip install "actuatornet[render]" (or pip install pygame)'
            ) from None

        self._pygame = pygame
        self.render_mode = render_mode
        self.fps = fps
        self._window: Any = None
        self._clock: Any = None

    def draw(
        self,
        scenario: Scenario,
        amplitudes: FloatArray,
        strength: float,
        trail: Sequence[FloatArray],
        goal_tolerance: float,
    ) -> NDArray[np.uint8] | None:
        """Draw one frame; return it as ``(H, W, 3)`` uint8 for ``"rgb_array"``."""
        pg = self._pygame
        xmin, ymin, xmax, ymax = scenario.bounds
        scale = FRAME_SIZE / max(xmax - xmin, ymax - ymin)
        width, height = round((xmax - xmin) * scale), round((ymax - ymin) * scale)

        def to_pixel(p: FloatArray) -> tuple[int, int]:
            return round((p[0] - xmin) * scale), round((ymax - p[1]) * scale)

        canvas = pg.Surface((width, height))
        canvas.blit(self._heat_map(scenario, amplitudes, strength, width, height), (0, 0))
        for poly in scenario.obstacles:
            pg.draw.polygon(canvas, COLOURS["obstacle"], [to_pixel(v) for v in poly])
        for pos, amp in zip(scenario.actuators, amplitudes, strict=True):
            half = max(2, round(ACTUATOR_PIXELS * (0.4 + 0.6 * min(abs(float(amp)), 1.0))))
            colour = (
                COLOURS["actuator_attract"]
                if amp < 0
                else COLOURS["actuator_on"]
                if amp > 0
                else COLOURS["actuator_off"]
            )
            cx, cy = to_pixel(pos)
            rect = pg.Rect(cx - half, cy - half, 2 * half, 2 * half)
            pg.draw.rect(canvas, colour, rect)
            pg.draw.rect(canvas, COLOURS["outline"], rect, width=1)
        goal_px = to_pixel(scenario.goal)
        pg.draw.circle(canvas, COLOURS["goal"], goal_px, max(3, round(goal_tolerance * scale)), width=2)
        if len(trail) >= 2:
            pg.draw.lines(canvas, COLOURS["trail"], False, [to_pixel(p) for p in trail], width=2)
        if trail:
            pg.draw.circle(canvas, COLOURS["element"], to_pixel(trail[-1]), ELEMENT_PIXELS)

        if self.render_mode == "human":
            if self._window is None:
                pg.display.init()  # only the display: pg.init() would also start audio (ALSA noise)
                self._window = pg.display.set_mode((width, height))
                self._clock = pg.time.Clock()
            self._window.blit(canvas, canvas.get_rect())
            pg.event.pump()
            pg.display.update()
            self._clock.tick(self.fps)
            return None
        return np.transpose(np.array(pg.surfarray.pixels3d(canvas)), axes=(1, 0, 2))

    def _heat_map(self, scenario: Scenario, amplitudes: FloatArray, strength: float, width: int, height: int) -> Any:
        pg = self._pygame
        xmin, ymin, xmax, ymax = scenario.bounds
        cols, rows = max(2, width // HEAT_DOWNSAMPLE), max(2, height // HEAT_DOWNSAMPLE)
        xs = np.linspace(xmin, xmax, cols)
        ys = np.linspace(ymax, ymin, rows)  # image rows run top to bottom
        grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        values = heat_values(grid, scenario, amplitudes, strength).reshape(rows, cols)
        top = float(np.percentile(np.abs(values), HEAT_PERCENTILE))
        if np.any(amplitudes < 0):
            level = 0.5 + 0.5 * values / top if top > 0 else np.full_like(values, 0.5)
            cmap = colormaps["coolwarm"]
        else:
            level = values / top if top > 0 else np.zeros_like(values)
            cmap = colormaps["magma"]
        rgb = (cmap(np.clip(level, 0.0, 1.0))[..., :3] * 255).astype(np.uint8)  # (rows, cols, 3)
        small = pg.surfarray.make_surface(np.ascontiguousarray(np.transpose(rgb, (1, 0, 2))))
        return pg.transform.smoothscale(small, (width, height))

    def close(self) -> None:
        """Close the window, if one was opened."""
        if self._window is not None:
            self._pygame.display.quit()
            self._pygame.quit()
            self._window = None
