"""A training run's checkpoints, written atomically (with the replay buffer of off-policy algorithms)."""

from __future__ import annotations

from pathlib import Path

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from training.atomic import atomic_write


def replay_buffer_path(checkpoint: Path) -> Path:
    """Where the replay buffer of ``checkpoint`` is kept (``CheckpointCallback``'s naming)."""
    stem = checkpoint.stem
    name = stem.replace("model", "replay_buffer") if "model" in stem else f"{stem}_replay_buffer"
    return checkpoint.with_name(name + ".pkl")


def save_checkpoint(model: BaseAlgorithm, path: Path) -> Path:
    """Save ``model`` to ``path.zip`` atomically (and its replay buffer, for off-policy algorithms)."""
    target = path.with_suffix(".zip")
    if isinstance(model, OffPolicyAlgorithm):
        buffer = replay_buffer_path(target)
        atomic_write(buffer, lambda tmp: model.save_replay_buffer(tmp), suffix=".partial.pkl")
    atomic_write(target, lambda tmp: model.save(tmp), suffix=".partial.zip")
    return target


class AtomicCheckpoints(BaseCallback):
    """Save a checkpoint every ``every`` environment steps, atomically (SB3's own writes in place).

    Files: ``model_<steps>_steps.zip`` (and ``replay_buffer_<steps>_steps.pkl`` for off-policy
    algorithms) in ``folder``.
    """

    def __init__(self, every: int, folder: Path) -> None:
        super().__init__()
        self.every = every
        self.folder = folder
        self._next = every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next = (self.num_timesteps // self.every + 1) * self.every
            save_checkpoint(self.model, self.folder / f"model_{self.num_timesteps}_steps")
        return True
