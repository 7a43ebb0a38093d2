"""The figure of training curves: validation success against training steps, with seed bands."""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

TITLE_WIDTH = 48  # characters per line of a panel title
PANELS_PER_ROW = 3  # more groups wrap onto further rows


def training_curves(curves: Mapping[str, Sequence[tuple[Any, Any]]], path: Path) -> None:
    """Periodic-evaluation success rate against training steps, one panel per group of runs: each
    seed's curve, and where there are several, their mean with the band between the lowest and the
    highest seed (on the steps every seed was evaluated at).

    Args:
        curves: For each group (an algorithm, a task), one ``(timesteps (E,), success_rate (E,))``
            pair per seed.
        path: The PNG to write.
    """
    columns = min(len(curves), PANELS_PER_ROW)
    rows = -(-len(curves) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(5 * columns, 3.6 * rows), squeeze=False)
    for ax in axes.flat[len(curves) :]:
        ax.set_visible(False)
    for ax, (algo, runs) in zip(axes.flat, curves.items(), strict=False):
        for seed, (steps, success) in enumerate(runs):
            ax.plot(np.asarray(steps), np.asarray(success), lw=0.8, alpha=0.6, label=f"seed {seed}")
        if len(runs) > 1:
            common = np.asarray(runs[0][0])
            for steps, _ in runs[1:]:
                common = np.intersect1d(common, np.asarray(steps))
            if common.size:
                rates = np.stack([np.interp(common, np.asarray(s), np.asarray(r)) for s, r in runs])
                ax.fill_between(
                    common, rates.min(axis=0), rates.max(axis=0), color="0.5", alpha=0.25, label="seed range"
                )
                ax.plot(common, rates.mean(axis=0), color="k", lw=2, label=f"mean of {len(runs)} seeds")
        ax.set_title(textwrap.fill(algo, TITLE_WIDTH), fontsize=9)  # long group names wrap
        ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))  # 1e5-scale steps stay readable
        ax.set_xlabel("training steps")
        ax.set_ylabel("evaluation success rate")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
