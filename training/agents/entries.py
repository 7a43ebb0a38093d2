"""The shipped agents' folder, an agent's entry as the harness reads it (:class:`AgentEntry`) and
a model on the policy boundary (:class:`ModelPolicy`): what the recipes, validation and the
comparison share, below the recipe registry (:mod:`training.agents.policies` reads the manifest
into these, its recipes checked)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import actuator_env
from actuator_env.control.interface import EnvView
from actuator_env.step.actions import AmplitudeMode, in_mode
from actuator_env.step.observation import ObservationKind

__all__ = ["AGENTS_DIR", "AgentEntry", "ModelPolicy"]

AGENTS_DIR = Path(__file__).resolve().parents[2] / "agents"


@dataclass(frozen=True)
class AgentEntry:
    """One shipped model: its algorithm, seed, file and how it was made.

    Attributes:
        algo: The SB3 algorithm of the file (``ppo``, ``sac``, ``td3``).
        seed: The training seed.
        file: Path of the model file.
        record: The manifest entry as written.
        name: The policy name in the comparison (default: ``algo``).
        task: The only task the comparison runs it on (manifest ``"tasks": [task]``), or ``None``
            for every task.
        observation: The observation kind it reads (``"vector"`` or ``"set"``).
        amplitude_mode: The amplitude mode it was trained in: its actions are that mode's, and
            :class:`ModelPolicy` converts them for an env in another mode.
        recipe: The recipe that made it, which loads it (manifest ``"recipe"``, :mod:`training.recipes`).
        recipe_params: What makes it within its recipe (manifest ``"recipe_params"``): a residual
            agent's ``base`` and ``scale``, a student's ``teacher``, ...
        package_version: The ``actuator_env`` version it was trained under (manifest
            ``package_version``): a 0.x development snapshot had other env rules (the env card's
            version history), so its training returns are not this release's.
    """

    algo: str
    seed: int
    file: str
    record: dict[str, Any]
    name: str = ""
    task: str | None = None
    observation: ObservationKind = "vector"
    amplitude_mode: AmplitudeMode = "repulsive"
    recipe: str = "rl"
    recipe_params: dict[str, Any] = field(default_factory=dict)
    package_version: str = actuator_env.__version__

    @property
    def base(self) -> str | None:
        """A residual agent's scripted base (:mod:`training.rl.residual`), or ``None``."""
        return self.recipe_params.get("base") if self.recipe == "residual" else None

    @property
    def residual_scale(self) -> float:
        """A residual agent's correction bound (action units; 0 for other agents)."""
        return float(self.recipe_params.get("scale", 0.0)) if self.recipe == "residual" else 0.0

    @property
    def from_snapshot(self) -> bool:
        """Whether it was trained under a development snapshot (0.x) rather than a release."""
        return self.package_version.split(".")[0] == "0"

    def runs_on(self, task: str) -> bool:
        """Whether the comparison runs this agent on ``task``'s cases."""
        return self.task is None or self.task == task


class ModelPolicy:
    """An SB3 model, deterministic, on the policy boundary: it reads the observation only.

    ``amplitude_mode``: the mode the model's actions are in (``None``: the env's); in an env of
    another mode they are converted to the same amplitudes (``"log"`` agents in the comparison's
    repulsive envs).
    """

    def __init__(self, model: Any, amplitude_mode: AmplitudeMode | None = None) -> None:
        self.model = model
        self.amplitude_mode = amplitude_mode

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """The model's deterministic actions ``(B, n)`` for the observation batch."""
        from training.agents.model_files import deterministic_actions  # SB3 and torch: not at this module's import

        actions = deterministic_actions(self.model, observation).astype(np.float32).reshape(view.batch, -1)
        return in_mode(actions, self.amplitude_mode or view.params.amplitude_mode, view.params.amplitude_mode)
