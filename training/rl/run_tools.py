"""What a training run does around ``model.learn``: its threads, its progress bar, its final report."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.type_aliases import TrainFrequencyUnit
from tqdm.auto import tqdm

CURVE_FILE = "evaluations.npz"  # the periodic validation's curve, in the run folder


def set_threads(threads: int) -> tuple[int, int]:
    """Run torch and numba (the kernel's parallel loops) on ``threads`` CPU threads; numba's count is
    bounded by the pool it started with (``NUMBA_NUM_THREADS``). Returns ``(torch's, numba's)``.

    ``threads`` 0 leaves both at their defaults.
    """
    import numba
    import torch

    if threads > 0:
        torch.set_num_threads(threads)
        numba.set_num_threads(min(threads, int(numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    return torch.get_num_threads(), int(numba.get_num_threads())


def steps_run(model: BaseAlgorithm, total: int, start: int) -> int:
    """The step counter at which ``model.learn`` stops, from ``start``, asked for ``total``: SB3 runs
    whole rollouts (on-policy: ``n_steps`` in every env) and whole collections (off-policy: its
    ``train_freq`` in steps, in every env), so it stops at the first multiple past ``total``."""
    chunk = 0
    if isinstance(model, OnPolicyAlgorithm):
        chunk = model.n_steps * model.n_envs
    elif isinstance(model, OffPolicyAlgorithm) and model.train_freq.unit == TrainFrequencyUnit.STEP:  # type: ignore[union-attr]
        chunk = int(model.train_freq.frequency) * model.n_envs  # type: ignore[union-attr]
    if chunk <= 0 or total <= start:  # episodes are not counted ahead: the asked total
        return max(total, start)
    return start + math.ceil((total - start) / chunk) * chunk


class ProgressBar(BaseCallback):
    """A progress bar over the steps the run will really take (:func:`steps_run`), not the asked total
    (SB3's own bar read ``12,288/10,000`` for 10,000 steps of 64 envs x 64 steps)."""

    def __init__(self) -> None:
        super().__init__()
        self.bar: Any = None

    def _on_training_start(self) -> None:
        total = steps_run(self.model, int(self.locals["total_timesteps"]), self.num_timesteps)
        self.bar = tqdm(total=total - self.num_timesteps, unit="step")

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.refresh()
        self.bar.close()


def final_validation(run_dir: Path) -> dict[str, Any]:
    """The last validation of a run, for its ``summary.json``: success rate, its step, its episodes and
    the curve's file name (``validation_success`` ``None`` when no validation ran)."""
    path = run_dir / CURVE_FILE
    if not path.exists():
        return {"validation_success": None, "validation_curve": None}
    with np.load(path) as data:
        if "successes" not in data or not len(data["timesteps"]):
            return {"validation_success": None, "validation_curve": CURVE_FILE}
        last = np.asarray(data["successes"][-1], dtype=float)
        return {
            "validation_success": float(last.mean()),
            "validation_step": int(data["timesteps"][-1]),
            "validation_episodes": int(last.size),
            "validation_curve": CURVE_FILE,
        }


def validation_line(run_dir: Path, report: dict[str, Any]) -> str:
    """The terminal's line for :func:`final_validation`'s ``report``."""
    if report["validation_success"] is None:
        return "no validation ran (none was due: see --eval-freq)"
    return (
        f"validation success {report['validation_success']:.3f} at step {report['validation_step']:,} "
        f"({report['validation_episodes']} episodes; curve: {run_dir / report['validation_curve']})"
    )
