"""Validation layouts and the periodic evaluation of a learner on them.

A learner is validated on layouts it never trains on: the family's generator drawn with seeds
:data:`VALIDATION_SEED` + i, apart from the small seeds training draws from and from the benchmark
suite's splits (2,000,000+ and 4,000,000+). All validation episodes run at once, as the rows of one
vector env, so an evaluation costs one batched forward pass per step rather than one per episode.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.callbacks import BaseCallback

from actuator_env.control.interface import Policy
from actuator_env.control.rollout import rollout_batch
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.errors import ConfigError
from actuator_env.scenarios.generators import ScenarioGenerator, resolve_scenario
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.observation import ObservationKind
from actuator_env.step.params import TASK_SPECS, TaskKind
from training.agents.entries import ModelPolicy
from training.atomic import atomic_write

VALIDATION_SEED = 3_000_000  # validation layouts: apart from training draws and the suite's splits


def validation_scenarios(scenario: str | ScenarioGenerator, task: TaskKind, cases: int) -> list[Scenario]:
    """``cases`` validation scenarios of ``scenario`` for ``task``: draws ``VALIDATION_SEED + i``.

    ``scenario``: a preset name (its goals drawn as the env draws them for ``task``) or a generator
    (used as it is).
    """
    if cases < 1:
        raise ConfigError(f"validation cases must be at least 1, got {cases}")
    source = resolve_scenario(scenario, TASK_SPECS[task].goal_rate)  # as the env resolves it
    return [source(np.random.default_rng(VALIDATION_SEED + i)) for i in range(cases)]


def validation_episodes(
    policy: Policy,
    scenarios: Sequence[Scenario],
    task: TaskKind,
    noise: float,
    observation: ObservationKind,
    env_kwargs: dict[str, Any] | None = None,
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Success and return ``(cases,)`` of ``policy`` on ``scenarios``, one episode each (reset seed
    ``VALIDATION_SEED + i``), all in one vector env."""
    env = ActuatorNetVectorEnv(
        len(scenarios),
        scenario=scenarios[0],
        noise=noise,
        task=task,
        observation=observation,
        max_obstacles=max(len(s.obstacles) for s in scenarios),
        **(env_kwargs or {}),
    )
    seeds = [VALIDATION_SEED + i for i in range(len(scenarios))]
    records = rollout_batch(env, policy, seed=seeds, options={"scenarios": list(scenarios)})
    env.close()
    successes = np.array([r.success for r in records], dtype=bool)
    return successes, np.array([r.total_reward for r in records])


def validation_successes(
    policy: Policy,
    scenarios: Sequence[Scenario],
    task: TaskKind,
    noise: float,
    observation: ObservationKind,
) -> NDArray[np.bool_]:
    """Success ``(cases,)`` of ``policy`` on ``scenarios`` (:func:`validation_episodes`)."""
    return validation_episodes(policy, scenarios, task, noise, observation)[0]


class ValidationCallback(BaseCallback):
    """Every ``every`` environment steps, the deterministic policy's success on the validation layouts.

    Writes ``evaluations.npz`` in ``folder`` after every evaluation (``timesteps (E,)``, ``successes
    (E, cases)``, ``results (E, cases)`` the returns: the layout of SB3's ``EvalCallback``, which
    :mod:`training.diagnostics.curves` and :mod:`training.ship` read) and logs ``eval/success_rate``. With several
    ``noise`` levels every evaluation runs the layouts at each, level after level (``cases`` is then
    layouts x levels, and ``noise_levels (cases,)`` in the file says each column's level). Evaluates
    once more when training ends, so the curve ends at the final model, and with ``at_start`` once
    before a fresh run's first step (a fine-tuning curve starts at its starting policy). ``env_kwargs``
    go to the validation env (the training env's ``amplitude_mode``, say); ``policy`` makes what is
    evaluated from the model (default :class:`~training.agents.policies.ModelPolicy`; a residual agent's
    :class:`~training.rl.residual.ResidualPolicy` runs its base too).
    """

    def __init__(
        self,
        every: int,
        folder: Path,
        scenarios: Sequence[Scenario],
        task: TaskKind,
        noise: float | Sequence[float],
        observation: ObservationKind,
        verbose: int = 0,
        at_start: bool = False,
        env_kwargs: dict[str, Any] | None = None,
        policy: Callable[[Any], Policy] | None = None,
    ) -> None:
        super().__init__(verbose)
        self.make_policy: Callable[[Any], Policy] = policy or ModelPolicy
        if every < 1:
            raise ConfigError(f"evaluation frequency must be at least 1 step, got {every}")
        self.every = every
        self.folder = folder
        self.scenarios = list(scenarios)
        self.task = task
        self.noise_levels = [float(noise)] if isinstance(noise, int | float) else [float(x) for x in noise]
        if not self.noise_levels:
            raise ConfigError("validation needs at least one noise level, got none")
        self.observation = observation
        self.at_start = at_start
        self.env_kwargs = dict(env_kwargs or {})
        self.timesteps: list[int] = []
        self.successes: list[NDArray[np.bool_]] = []
        self.returns: list[NDArray[np.float64]] = []
        self._next = every

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self.every + 1) * self.every
        previous = self.folder / "evaluations.npz"
        if previous.exists() and not self.timesteps:  # a resumed run continues its curve
            with np.load(previous) as data:
                kept = data["timesteps"] <= self.num_timesteps
                self.timesteps = [int(t) for t in data["timesteps"][kept]]
                self.successes = list(data["successes"][kept].astype(bool))
                self.returns = list(data["results"][kept])
        if self.at_start and self.num_timesteps == 0 and not self.timesteps:
            self.evaluate()

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next = (self.num_timesteps // self.every + 1) * self.every
            self.evaluate()
        return True

    def _on_training_end(self) -> None:
        if self.timesteps and self.timesteps[-1] == self.num_timesteps:
            # An evaluation at the last step ran before the last update (SB3 trains after a rollout's
            # final step): replace it with the final model's.
            for recorded in (self.timesteps, self.successes, self.returns):
                recorded.pop()
        self.evaluate()

    def evaluate(self) -> float:
        """Run the validation episodes now; record, log and return the success rate."""
        policy = self.make_policy(self.model)
        runs = [
            validation_episodes(policy, self.scenarios, self.task, level, self.observation, self.env_kwargs)
            for level in self.noise_levels
        ]
        success, returns = np.concatenate([r[0] for r in runs]), np.concatenate([r[1] for r in runs])
        self.timesteps.append(int(self.num_timesteps))
        self.successes.append(success)
        self.returns.append(returns)
        rate = float(success.mean())
        self.logger.record("eval/success_rate", rate)
        if len(self.noise_levels) > 1:
            for level, (level_success, _) in zip(self.noise_levels, runs, strict=True):
                self.logger.record(f"eval/success_rate_noise_{level:g}", float(level_success.mean()))
        if self.verbose:
            print(f"step {self.num_timesteps}: validation success {rate:.3f} ({len(success)} episodes)", flush=True)
        timesteps, successes, results = np.array(self.timesteps), np.stack(self.successes), np.stack(self.returns)
        levels = np.repeat(self.noise_levels, len(self.scenarios))
        atomic_write(
            self.folder / "evaluations.npz",
            lambda tmp: np.savez(tmp, timesteps=timesteps, successes=successes, results=results, noise_levels=levels),
            suffix=".partial.npz",
        )
        return rate
