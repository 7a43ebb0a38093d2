"""Figures in the style of the paper (PNG, matplotlib): feasible and capture regions, and PCS runs.

Usage::

    python -m baselines.figures --out figures

- ``regions.png`` (paper Fig. 3): for two triangles, the feasible region of goals (where a
  three-actuator cage holds a minimum, ``lambda_min(M) > 1/4``) and the capture regions of several
  feasible goals.
- ``paper_pcs.png`` (paper Figs. 5-6): the paper preset with its triangulation, the triangles the
  obstacle blocks, the capture regions of the incenters along the path, and the noise-free PCS
  trajectory with its Push / Cage / Squeeze / final steps labelled.
- ``holdability.png``: the paper layout's holdability map — where non-negative amplitudes of all
  eight actuators make a point a strict minimum, and how fast it restores the element (the LP of
  :func:`actuator_env.physics.holdability.holdability`) — beside the points a single triangle's
  three-actuator cage can hold.
- ``roadmap.png``: the roadmap of the unmonitored element (:mod:`baselines.roadmap`) on a random
  10-actuator layout without obstacles: nodes (the minima of static fields), edges shaded by their estimated
  probability, the maximum-probability plan, and one blind episode at noise 1 (the policy never saw
  the element's position).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import matplotlib

from actuator_env.cli import HelpFormatter, run_cli

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm
from numpy.typing import NDArray

from actuator_env import DynamicsParams, paper_scenario
from actuator_env.control.rollout import rollout
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.physics.holdability import holdability_map
from actuator_env.render.animation import animate_episode
from actuator_env.render.matplotlib_view import draw_scenario
from actuator_env.scenarios.generators import family
from baselines.amplitudes import cage_amplitudes, minimum_margin
from baselines.capture import CaptureMap
from baselines.pcs import PCSController, PCSPolicy, PCSSettings
from baselines.pcs.settings import PUSH_KINDS
from baselines.triangulation import Triangulation, incenters

FloatArray = NDArray[np.float64]
REGION_TRIANGLES = (
    np.array([[10.0, 10.0], [90.0, 15.0], [45.0, 85.0]]),  # well shaped
    np.array([[5.0, 30.0], [95.0, 20.0], [60.0, 55.0]]),  # thin
)
GOAL_COLOURS = ("tab:red", "tab:blue", "tab:orange", "tab:purple")
HOLD_MAP_SPACING = 1.5  # [units]
FIGURE_STEPS = 2_000  # budget of the noise-free run drawn
ROADMAP_SEED = 7  # the layout (and episode) of the roadmap figure
STEP_LETTERS = {
    "push": "P", "cage": "C", "squeeze": "S", "final": "F", "search_push": "P*", "pair_push": "P2",
    "lp_final": "F*", "stand_in": "F~", "convey": "V", "flyby": "Y", "correct": "R", "hold": "H",
}  # fmt: skip
STEP_COLOURS = (
    {"cage": "tab:orange", "squeeze": "tab:green"}
    | dict.fromkeys(PUSH_KINDS, "tab:red")
    | dict.fromkeys(("final", "lp_final", "stand_in"), "tab:purple")
)


def _outline(ax: Any, corners: FloatArray, **style: Any) -> None:
    closed = np.vstack([corners, corners[:1]])
    ax.plot(closed[:, 0], closed[:, 1], **style)


def _region(ax: Any, cmap: CaptureMap, colour: str, alpha: float) -> None:
    ax.contourf(cmap.xs, cmap.ys, cmap.captured.astype(float), levels=[0.5, 1.5], colors=[colour], alpha=alpha)


def regions_figure(path: Path, strength: float) -> None:
    """Feasible region and capture regions of several goals in two triangles (paper Fig. 3)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    for ax, corners in zip(axes, REGION_TRIANGLES, strict=True):
        xs = np.linspace(corners[:, 0].min(), corners[:, 0].max(), 300)
        ys = np.linspace(corners[:, 1].min(), corners[:, 1].max(), 300)
        grid = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
        feasible = (minimum_margin(corners, grid) > 0).reshape(ys.size, xs.size)
        ax.contourf(xs, ys, feasible.astype(float), levels=[0.5, 1.5], colors=["0.8"])
        centre = incenters(corners[None])[0]
        goals = [centre]
        rng = np.random.default_rng(0)
        while len(goals) < len(GOAL_COLOURS):
            candidate = rng.dirichlet(np.ones(3)) @ corners
            if minimum_margin(corners, candidate[None])[0] > 0.02:
                goals.append(candidate)
        for goal, colour in zip(goals, GOAL_COLOURS, strict=True):
            cmap = CaptureMap.build(corners, cage_amplitudes(corners, goal), goal, strength, spacing=0.5)
            ax.contour(cmap.xs, cmap.ys, cmap.captured.astype(float), levels=[0.5], colors=[colour], linewidths=1.5)
            ax.plot(*goal, "o", color=colour, ms=6)
        _outline(ax, corners, color="k", lw=1)
        ax.plot(*corners.T, "s", color="goldenrod", mec="k", ms=8)
        ax.set_aspect("equal")
        ax.set_title("grey: feasible goals; lines: capture regions of the dots\n(red dot: incenter)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def paper_figure(path: Path, dynamics: DynamicsParams) -> None:
    """The paper preset: triangulation, blocked triangles, capture regions and the run of the paper's
    method (``PCSSettings.paper()``: no extension)."""
    scenario = paper_scenario()
    tri = Triangulation.of(scenario)
    controller = PCSController(scenario, dynamics, PCSSettings.paper())
    fig, ax = plt.subplots(figsize=(7, 7))
    for t in range(tri.num_triangles):
        style = {"color": "0.55", "lw": 0.8} if not tri.blocked[t] else {"color": "tab:red", "lw": 0.8, "ls": "--"}
        _outline(ax, tri.corners[t], **style)
    for t in controller.path:
        _region(ax, controller.capture_map(t), "tab:cyan", 0.25)
        ax.plot(*tri.incenters[t], "+", color="tab:blue", ms=9)
    env = ActuatorNetEnv(scenario=scenario, noise=0.0, dynamics=dynamics)
    policy = PCSPolicy(settings=PCSSettings.paper())
    record = rollout(env, policy, seed=0, max_steps=FIGURE_STEPS)
    labels: list[tuple[str, FloatArray]] = []
    previous = ""
    for (kind, _, _, _), x, nxt in zip(policy.traces[0], record.positions[:-1], record.positions[1:], strict=True):
        colour = STEP_COLOURS.get(kind, "k")
        ax.plot([x[0], nxt[0]], [x[1], nxt[1]], "-", color=colour, lw=2)
        if kind != previous:
            labels.append((STEP_LETTERS[kind], x.copy()))
            previous = kind
    for letter, where in labels:
        ax.annotate(
            letter,
            (float(where[0]), float(where[1])),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=9,
            weight="bold",
        )
    draw_scenario(ax, scenario, ticks=True)
    ax.set_title(
        "paper preset, the paper's method alone: red dashed = blocked triangles, cyan = capture regions on the path;\n"
        "trajectory: P push (red), C cage (orange), S squeeze (green), F final squeeze (purple)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def holdability_figure(path: Path, strength: float, spacing: float = HOLD_MAP_SPACING) -> None:
    """The paper layout's holdability map: the largest minimum rate non-negative amplitudes of all
    eight actuators give each point (white: no minimum), beside the points a single triangle's
    three-actuator cage can hold (lambda_min(M) > 1/4)."""
    scenario = paper_scenario()
    xs, ys, rates = holdability_map(scenario.actuators, strength, scenario.bounds, spacing)
    tri = Triangulation.of(scenario)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    triangle = tri.find(grid)
    three = np.zeros(grid.shape[0], dtype=bool)
    for t in range(tri.num_triangles):
        inside = triangle == t
        if inside.any():
            three[inside] = minimum_margin(tri.corners[t], grid[inside]) > 0.0
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    shown = np.ma.masked_less_equal(rates, 0.0)
    image = axes[0].pcolormesh(xs, ys, shown, cmap="viridis", norm=LogNorm(vmin=1e-4, vmax=shown.max()), shading="auto")
    fig.colorbar(image, ax=axes[0], label="largest minimum rate [1/time]")
    held = float((rates > 0).mean())
    axes[0].set_title(f"all 8 actuators (LP): {held:.0%} of the grid holdable", fontsize=9)
    axes[1].pcolormesh(xs, ys, three.reshape(ys.size, xs.size), cmap="Greys", vmin=0, vmax=1.5, shading="auto")
    axes[1].set_title(f"one triangle's three actuators: {three.mean():.0%} of the grid", fontsize=9)
    for ax in axes:
        for t in range(tri.num_triangles):
            _outline(ax, tri.corners[t], color="0.6", lw=0.6)
        draw_scenario(ax, scenario, ticks=True)
    fig.suptitle(f"Where the paper layout can hold the element (grid spacing {spacing:g} units)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def roadmap_figure(path: Path) -> None:
    """A roadmap on a random 10-actuator layout without obstacles (the follow-up paper's setting), its
    plan and one blind episode (noise 1, hold task)."""
    from baselines.roadmap import RoadmapPolicy, build_roadmap, plan_roadmap

    scenario = family("hull-10")(np.random.default_rng(ROADMAP_SEED))
    roadmap = build_roadmap(scenario)
    plan = plan_roadmap(roadmap)
    env = ActuatorNetEnv(scenario=scenario, task="hold", observation="blind", max_obstacles=0)
    record = rollout(env, RoadmapPolicy(), seed=ROADMAP_SEED)
    points = roadmap.points
    fig, ax = plt.subplots(figsize=(7, 7))
    for edge in roadmap.edges.values():
        (x0, y0), (x1, y1) = points[edge.source], points[edge.target]
        ax.plot([x0, x1], [y0, y1], "-", color="tab:blue", lw=0.6, alpha=0.05 + 0.45 * edge.probability)
    ax.scatter(
        points[:, 0], points[:, 1], s=8 + 40 * np.sqrt([n.rate for n in roadmap.nodes]), color="tab:blue", zorder=3
    )
    legs = [scenario.start] + [points[j] for j in plan.nodes if j >= 0]
    ax.plot(
        *np.array(legs).T, "-o", color="tab:orange", lw=2, ms=4, zorder=4, label=f"plan (p = {plan.probability:.2f})"
    )
    ax.plot(*record.positions.T, "-", color="k", lw=1, zorder=5, label=f"blind episode ({record.ending})")
    draw_scenario(ax, scenario, ticks=True)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(
        f"roadmap: {len(roadmap.nodes)} static fields, {len(roadmap.edges)} switches (built in "
        f"{roadmap.build_seconds:.1f} s);\nedges darker = likelier; the blind policy never sees the element",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def pcs_animation(path: Path, dynamics: DynamicsParams) -> Path:
    """PCS (with this project's extensions) on the paper preset at the default noise, episode seed 0,
    as a GIF: the field of every step and the element's trail."""
    scenario = paper_scenario()
    env = ActuatorNetEnv(scenario=scenario, dynamics=dynamics)
    policy = PCSPolicy()
    record = rollout(env, policy, seed=0, max_steps=FIGURE_STEPS)
    kinds = [str(kind).replace("_", " ") for kind, *_ in policy.traces[0]]
    title = f"PCS on the paper preset, noise 1: {record.ending} after {record.steps} steps"
    amplitudes = [info["amplitudes"] for info in record.infos]
    return animate_episode(path, scenario, record.positions, amplitudes, dynamics.strength, title, 2, kinds)


def main(argv: list[str] | None = None) -> None:
    """Write the figures."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("figures"), help="folder of the figures")
    parser.add_argument("--animate", action="store_true", help="write the animation pcs_paper.gif only")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.animate:
        print(f"wrote {pcs_animation(args.out / 'pcs_paper.gif', DynamicsParams())}")
        return
    dynamics = DynamicsParams()
    regions_figure(args.out / "regions.png", dynamics.strength)
    paper_figure(args.out / "paper_pcs.png", dynamics)
    holdability_figure(args.out / "holdability.png", dynamics.strength)
    roadmap_figure(args.out / "roadmap.png")
    names = ("regions.png", "paper_pcs.png", "holdability.png", "roadmap.png")
    print("wrote " + ", ".join(str(args.out / name) for name in names))


if __name__ == "__main__":
    run_cli(main)
