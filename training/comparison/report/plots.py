"""Figures of the comparison: success against noise, trajectory grids, layout grids."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from actuator_env.render.matplotlib_view import draw_scenario
from actuator_env.step.params import TASKS
from training.comparison.suite import FAMILY_ORDER

MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
OUTCOME_STYLE = {True: "-", False: ":"}  # success solid, failure dotted


def success_grid(rows: Sequence[dict[str, Any]], path: Path) -> None:
    """Success against noise: one panel per (task, family), a line per policy with its case-level 95%
    interval; one legend below the panels, covering no data."""
    tasks = [task for task in TASKS if any(r["task"] == task for r in rows)]
    families = sorted({r["family"] for r in rows}, key=lambda f: FAMILY_ORDER.get(f, 99))
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    fig, axes = plt.subplots(len(tasks), len(families), figsize=(3.2 * len(families), 2.8 * len(tasks) + 0.9),
                             squeeze=False, sharex=True, sharey=True)  # fmt: skip
    for i, task in enumerate(tasks):
        for j, family in enumerate(families):
            ax = axes[i, j]
            for k, policy in enumerate(policies):
                mine = sorted(
                    (r for r in rows if (r["task"], r["family"], r["policy"]) == (task, family, policy)),
                    key=lambda r: r["noise"],
                )
                if not mine:
                    continue
                x = np.array([r["noise"] for r in mine]) + 0.03 * (k - len(policies) / 2)  # spread the bars
                y = np.array([r["success_rate"] for r in mine])
                err = np.array(
                    [[r["success_rate"] - r["case_ci_low"], r["case_ci_high"] - r["success_rate"]] for r in mine]
                ).T
                err = np.maximum(err, 0.0)  # a percentile bound may sit a rounding error past the mean
                ax.errorbar(x, y, yerr=err, marker=MARKERS[k % len(MARKERS)], capsize=2, lw=1, ms=4, label=policy,
                            color=f"C{k}")  # fmt: skip
            ax.set_title(f"{task} - {family}", fontsize=9)
            ax.set_ylim(-0.03, 1.03)
            ax.grid(alpha=0.3)
            if i == len(tasks) - 1:
                ax.set_xlabel("noise level (1 = default)")
            if j == 0:
                ax.set_ylabel("success rate")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 8), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.9 / (2.8 * len(tasks) + 0.9), 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _drawn(episodes: Sequence[Any]) -> dict[tuple[str, str, str, int, float], list[Any]]:
    """The episodes a figure draws (a scripted policy's, a learned agent's seed 0) by (policy, family,
    task, index, noise), each list in the episodes' order: looked up per panel instead of scanned."""
    drawn: dict[tuple[str, str, str, int, float], list[Any]] = {}
    for e in episodes:
        if e.variant in ("", "s0"):
            drawn.setdefault((e.policy, e.family, e.task, e.index, e.noise), []).append(e)
    return drawn


def _draw_episodes(
    ax: Any,
    drawn: Mapping[tuple[str, str, str, int, float], Sequence[Any]],
    policies: Sequence[str],
    where: tuple[str, str, int, float],
) -> None:
    """Each policy's trajectory (seed 0 for learned agents; ``drawn``: :func:`_drawn`) on the case
    ``(family, task, index, noise)``: solid where it succeeded, dotted where it failed."""
    for k, policy in enumerate(policies):
        for e in drawn.get((policy, *where), ()):
            xy = np.asarray(e.trajectory).reshape(-1, 2)
            ax.plot(xy[:, 0], xy[:, 1], OUTCOME_STYLE[bool(e.success)], color=f"C{k}", lw=1.2)


def _trajectory_legend(policies: Sequence[str]) -> list[Line2D]:
    return [
        *(Line2D([], [], color=f"C{k}", lw=1.5, label=p) for k, p in enumerate(policies)),
        Line2D([], [], color="k", ls="-", label="success"),
        Line2D([], [], color="k", ls=":", label="failure"),
        Line2D([], [], color="tab:blue", marker="o", ls="", label="start"),
        Line2D([], [], color="tab:green", marker="*", ls="", ms=10, label="goal"),
    ]


def trajectory_grid(
    suite: Sequence[Any], episodes: Sequence[Any], policies: Sequence[str], task: str, path: Path, index: int = 0
) -> None:
    """Trajectories of every policy on case ``index`` of each family (rows) at each noise level
    (columns) for ``task``: solid where the episode succeeded, dotted where it failed; start (blue
    dot) and goal (green star); one legend below."""
    families = [f for f in FAMILY_ORDER if any(c.family == f and c.task == task for c in suite)]
    noises = sorted({e.noise for e in episodes if e.task == task})
    fig, axes = plt.subplots(len(families), len(noises), figsize=(2.9 * len(noises), 2.9 * len(families) + 0.8),
                             squeeze=False)  # fmt: skip
    drawn = _drawn(episodes)
    for i, family in enumerate(families):
        case = next(c for c in suite if c.family == family and c.task == task and c.index == index)
        for j, noise in enumerate(noises):
            ax = axes[i, j]
            draw_scenario(ax, case.scenario)
            _draw_episodes(ax, drawn, policies, (family, task, index, noise))
            if i == 0:
                ax.set_title(f"noise {noise:g}", fontsize=9)
            if j == 0:
                ax.set_ylabel(family, fontsize=9)
    handles = _trajectory_legend(policies)
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 7), fontsize=8, frameon=False)
    fig.suptitle(f"{task} task: case {index} of each family (learned agents: seed 0)", fontsize=10)
    fig.tight_layout(rect=(0, 0.8 / (2.9 * len(families) + 0.8), 1, 0.97))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def layouts_grid(
    suite: Sequence[Any],
    episodes: Sequence[Any],
    policies: Sequence[str],
    family: str,
    noise: float,
    indices: Sequence[int],
    path: Path,
) -> None:
    """Trajectories of ``policies`` on the same cases of ``family`` at ``noise``: one row per task,
    one column per case index (solid: success, dotted: failure; learned agents: seed 0)."""
    tasks = [t for t in TASKS if any(c.family == family and c.task == t for c in suite)]
    fig, axes = plt.subplots(len(tasks), len(indices), figsize=(2.9 * len(indices), 3.1 * len(tasks) + 0.6),
                             squeeze=False, layout="constrained")  # fmt: skip
    drawn = _drawn(episodes)
    for i, task in enumerate(tasks):
        for j, index in enumerate(indices):
            ax = axes[i, j]
            case = next(c for c in suite if (c.family, c.task, c.index) == (family, task, index))
            draw_scenario(ax, case.scenario)
            _draw_episodes(ax, drawn, policies, (family, task, index, noise))
            ax.set_title(f"{task}, case {index}", fontsize=9)
    handles = _trajectory_legend(policies)
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 7), fontsize=8, frameon=False)
    fig.suptitle(f"{family} layouts never trained on, noise {noise:g}", fontsize=10)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def pooled_success(
    rows: Sequence[dict[str, Any]],
    policies: Sequence[str],
    path: Path,
    extra: dict[str, dict[str, list[tuple[float, float]]]] | None = None,
) -> None:
    """Success against noise pooled over the families: one panel per task, a line per policy.

    ``rows`` are aggregate rows (:func:`~training.comparison.analysis.aggregate_rows`: the
    policy's and the reference's success over the cases both ran); ``extra`` adds lines measured
    elsewhere, ``{label: {task: [(noise, success), ...]}}`` (dashed).
    """
    tasks = [task for task in TASKS if any(r["task"] == task for r in rows)]
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.6 * len(tasks), 3.6), squeeze=False, sharey=True)
    for ax, task in zip(axes[0], tasks, strict=True):
        for k, policy in enumerate(policies):
            mine = sorted((r for r in rows if r["task"] == task and r["policy"] == policy), key=lambda r: r["noise"])
            if policy == (rows[0]["reference"] if rows else None):  # the reference over the most cases
                widest: dict[float, dict[str, Any]] = {}
                for r in rows:
                    if r["task"] == task and r["cases"] > widest.get(r["noise"], {"cases": -1})["cases"]:
                        widest[r["noise"]] = r
                points = sorted((noise, r["reference_success"]) for noise, r in widest.items())
            else:
                points = [(r["noise"], r["policy_success"]) for r in mine]
            if points:
                x, y = zip(*points, strict=True)
                ax.plot(x, y, marker=MARKERS[k % len(MARKERS)], color=f"C{k}", label=policy, lw=1.5)
        for j, (label, lines) in enumerate((extra or {}).items()):
            if lines.get(task):
                x, y = zip(*sorted(lines[task]), strict=True)
                ax.plot(x, y, ls="--", marker="x", color=f"C{len(policies) + j}", label=label, lw=1.2)
        ax.set_title(task)
        ax.set_xlabel("noise level (1 = default)")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("success rate, pooled over the families")
    legend: dict[str, Any] = {}  # every panel's lines (a policy may run one task only), once each
    for ax in axes[0]:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    fig.legend(list(legend.values()), list(legend), loc="lower center", ncol=min(len(legend), 3), fontsize=8,
               frameon=False)  # fmt: skip
    fig.tight_layout(rect=(0, 0.16, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
