"""Figures of the comparison: success against noise, and trajectories side by side."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from actuator_env import Scenario
from actuator_env.render.matplotlib_view import draw_scenario


def success_vs_noise(rows: Sequence[dict[str, Any]], path: Path) -> None:
    """Success rate (95% CI) of each policy against the noise level."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for policy in dict.fromkeys(r["policy"] for r in rows):
        mine = sorted((r for r in rows if r["policy"] == policy), key=lambda r: r["noise"])
        x = [r["noise"] for r in mine]
        y = np.array([r["success_rate"] for r in mine])
        err = np.array([[yy - r["success_ci_low"], r["success_ci_high"] - yy] for yy, r in zip(y, mine, strict=True)]).T
        ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=policy)
    ax.set_xlabel("noise level (1 = default)")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def trajectories(
    scenarios: Sequence[Scenario],
    tracks: Mapping[str, Sequence[tuple[list[list[float]], bool]]],
    path: Path,
) -> None:
    """A grid: one row per scenario, one column per policy, each with its trajectory."""
    policies = list(tracks)
    fig, axes = plt.subplots(
        len(scenarios), len(policies), figsize=(2.6 * len(policies), 2.6 * len(scenarios)), squeeze=False
    )
    for row, scenario in enumerate(scenarios):
        for col, policy in enumerate(policies):
            ax = axes[row, col]
            draw_scenario(ax, scenario)
            track, success = tracks[policy][row]
            xy = np.asarray(track).reshape(-1, 2)  # empty for an episode that crashed
            ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:red" if not success else "tab:purple", lw=1.2)
            if row == 0:
                ax.set_title(policy, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def training_curves(curves: Mapping[str, Sequence[tuple[Any, Any]]], path: Path) -> None:
    """Periodic-evaluation success rate against training steps, one panel per algorithm.

    Args:
        curves: For each algorithm, one ``(timesteps (E,), success_rate (E,))`` pair per seed.
        path: The PNG to write.
    """
    fig, axes = plt.subplots(1, len(curves), figsize=(5 * len(curves), 3.6), squeeze=False)
    for ax, (algo, runs) in zip(axes[0], curves.items(), strict=True):
        for seed, (steps, success) in enumerate(runs):
            ax.plot(np.asarray(steps), np.asarray(success), marker=".", label=f"seed {seed}")
        ax.set_title(algo.upper())
        ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))  # 1e5-scale steps stay readable
        ax.set_xlabel("training steps")
        ax.set_ylabel("evaluation success rate")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
