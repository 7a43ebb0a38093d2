"""Policies that treat the actuators as a set, for the ``observation="set"`` environments.

The observation is ``(n + 1, F)`` rows: row 0 the element's, rows ``1..n`` one per actuator with the
same ``F`` columns (:class:`actuator_env.step.observation.ObservationLayout`). :class:`ActuatorSetNetwork`
embeds every actuator row together with the element row by one shared network, pools the embeddings
(mean and max) into a context, and mixes each embedding with the context. Each actuator's action
comes from its own mixed embedding through one shared head, so permuting the actuators permutes the
actions (permutation equivariance, tested), and no weight depends on ``n``: a model trained on 8
actuators runs on 12 (load it with the new env's spaces, :func:`training.agents.model_files.load_agent`).

- :class:`SetActorCriticPolicy`: for PPO (and A2C). Shared scalar log-std (a per-index one would
  tie the policy to ``n`` and to the actuators' order).
- :class:`SetSACPolicy`: for SAC; actor and twin critics are set networks, the critic reads each
  actuator's action in that actuator's row.

Both are usable by name through :data:`POLICY_KWARGS`-style ``policy_kwargs`` (``hidden``) and by
class, e.g. ``PPO(SetActorCriticPolicy, env)``; ``rl_zoo3`` takes them by their import path once
:mod:`training.networks.set_policy` registers them as ``"SetPolicy"`` (see :func:`register_aliases`).
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3 import A2C, PPO, SAC
from stable_baselines3.common.distributions import DiagGaussianDistribution, Distribution
from stable_baselines3.common.policies import ActorCriticPolicy, BaseModel
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, Actor, SACPolicy
from torch import nn

from actuator_env.step.actions import LOG_DECADES
from actuator_env.step.observation import SET_FEATURES
from training.networks.set_networks import (
    ACTION_GAIN,
    DEFAULT_HIDDEN,
    GATE_HIDDEN,
    GATE_INIT_BIAS,
    GATE_PREFIX,
    SQUEEZE_HEAD_PREFIXES,
    ActuatorSetNetwork,
    ExponentialHead,
    GatedSqueezeHead,
    PerActuatorHead,
)

__all__ = [  # the networks are training.networks.set_networks', re-exported: the policies' names are this module's
    "ACTION_GAIN", "GATE_HIDDEN", "GATE_INIT_BIAS", "GATE_PREFIX", "POLICY_ALIAS", "SQUEEZE_HEAD_PREFIXES",
    "ActuatorSetNetwork", "ExponentialHead", "GatedSqueezeHead", "PerActuatorHead", "SetActorCriticPolicy",
    "SetSACPolicy", "check_set_space", "register_aliases",
]  # fmt: skip

POLICY_ALIAS = "SetPolicy"


def check_set_space(space: spaces.Space[Any], extra_columns: int = 0) -> None:
    """Raise ``ValueError`` unless ``space`` is the set observation's ``Box (n + 1, F)`` (``F +
    extra_columns`` columns: a residual agent's rows carry its base's action, :mod:`training.rl.residual`)."""
    width = SET_FEATURES + extra_columns
    if not isinstance(space, spaces.Box) or len(space.shape) != 2 or space.shape[1] != width:
        raise ValueError(
            f"set policies need the environment's observation='set' (a Box of shape (n + 1, {width})), got {space}"
        )


class SetExtractor(nn.Module):
    """The actor's and the critic's set networks in SB3's ``mlp_extractor`` slot.

    ``latent_dim_pi`` is the per-actuator width (the policy latent is ``(B, n, hidden)``, read by a
    :class:`PerActuatorHead`; with ``rows`` ``(B, n, hidden + 2 F)``, each actuator's row and the
    element's appended for a :class:`GatedSqueezeHead`); ``latent_dim_vf`` the context width (read
    by SB3's value layer).
    """

    def __init__(self, hidden: int, rows: bool = False, features: int = SET_FEATURES) -> None:
        super().__init__()
        self.actor = ActuatorSetNetwork(features, hidden)
        self.critic = ActuatorSetNetwork(features, hidden)
        self.latent_dim_pi = hidden
        self.latent_dim_vf = hidden
        self.rows = rows

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """``(policy latent (B, n, hidden), value latent (B, hidden))``."""
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        """Per-actuator policy latent ``(B, n, hidden)`` (``(B, n, hidden + 2 F)`` with ``rows``)."""
        mixed: th.Tensor = self.actor(features)[0]
        if not self.rows:
            return mixed
        rows = features.reshape(features.shape[0], -1, SET_FEATURES)
        actuators = rows[:, 1:]
        return th.cat([mixed, actuators, rows[:, :1].expand_as(actuators)], dim=-1)

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        """Value latent ``(B, hidden)``: the critic network's pooled per-actuator embeddings."""
        mixed, context = self.critic(features)
        latent: th.Tensor = context + mixed.mean(dim=1)
        return latent


class SetActorCriticPolicy(ActorCriticPolicy):
    """SB3 actor-critic policy over the set observation (PPO, A2C): equivariant Gaussian actions.

    Extra keywords: ``hidden`` (default 64) sets the width; ``amplitude_decades`` (default ``None``:
    a linear head) makes the mean an :class:`ExponentialHead` over that many decades, for the
    repulsive amplitude mode; ``extra_columns`` (default 0) widens the rows beyond the set
    observation's ``F`` (a residual agent's rows carry its base's action, :mod:`training.rl.residual`);
    ``squeeze_gate=True`` (for the ``"set-squeeze"`` observation) mixes the
    head with each actuator's squeeze amplitude (:class:`GatedSqueezeHead`: with ``amplitude_decades``
    the repulsive action, without it ``z`` over ``LOG_DECADES``, the log mode's action);
    ``open_gate_exploration`` (with the gate; default 1: the shared log-std alone) is the fraction of
    the Gaussian's standard deviation an actuator keeps where its gate is fully open:
    ``sigma_i = sigma (1 - (1 - f) g_i)``. The squeeze does not survive exploration that the approach
    needs (docs/lab/2026-12-17-holding-at-noise-2.md), so this spares the actuators that copy it. The
    gate enters the deviation detached: exploration follows the gate, it does not steer it (else the
    policy gradient could open a gate to explore less). ``net_arch`` is not used.
    """

    def __init__(
        self,
        observation_space: spaces.Space[Any],
        action_space: spaces.Space[Any],
        lr_schedule: Schedule,
        *args: Any,
        hidden: int = DEFAULT_HIDDEN,
        amplitude_decades: float | None = None,
        squeeze_gate: bool = False,
        open_gate_exploration: float = 1.0,
        extra_columns: int = 0,
        **kwargs: Any,
    ) -> None:
        if not isinstance(extra_columns, int) or extra_columns < 0:
            raise ValueError(f"extra_columns must be a non-negative integer, got {extra_columns!r}")
        if extra_columns and squeeze_gate:
            raise ValueError(f"squeeze_gate reads the set rows' own columns; it takes no extra_columns={extra_columns}")
        check_set_space(observation_space, extra_columns)
        if amplitude_decades is not None and not amplitude_decades > 0:
            raise ValueError(f"amplitude_decades must be positive or None, got {amplitude_decades!r}")
        if not 0.0 < open_gate_exploration <= 1.0:
            raise ValueError(f"open_gate_exploration must be in (0, 1], got {open_gate_exploration!r}")
        if open_gate_exploration != 1.0 and not squeeze_gate:
            raise ValueError(
                f"open_gate_exploration={open_gate_exploration!r} needs squeeze_gate=True (it scales by the gate)"
            )
        self.hidden = hidden
        self.amplitude_decades = amplitude_decades
        self.squeeze_gate = squeeze_gate
        self.open_gate_exploration = open_gate_exploration
        self.extra_columns = extra_columns
        super().__init__(observation_space, action_space, lr_schedule, *args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = SetExtractor(  # type: ignore[assignment]
            self.hidden, rows=self.squeeze_gate, features=SET_FEATURES + self.extra_columns
        )

    def _build(self, lr_schedule: Schedule) -> None:
        super()._build(lr_schedule)
        # Replace SB3's (latent, n) action layer and (n,) log-std by n-free, order-free ones.
        decades = self.amplitude_decades
        self.action_net: nn.Module
        if self.squeeze_gate:
            self.action_net = GatedSqueezeHead(self.hidden, decades or LOG_DECADES, latent_actions=decades is None)
        elif decades is None:
            self.action_net = PerActuatorHead(self.hidden)
        else:
            self.action_net = ExponentialHead(self.hidden, decades)
        self.log_std = nn.Parameter(th.full((1,), float(self.log_std_init)))
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)  # type: ignore[call-arg]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["hidden"] = self.hidden
        data["amplitude_decades"] = self.amplitude_decades
        data["squeeze_gate"] = self.squeeze_gate
        data["open_gate_exploration"] = self.open_gate_exploration
        data["extra_columns"] = self.extra_columns
        return data

    def _get_action_dist_from_latent(self, latent_pi: th.Tensor) -> Distribution:
        if self.open_gate_exploration == 1.0:
            return super()._get_action_dist_from_latent(latent_pi)
        head = self.action_net
        assert isinstance(head, GatedSqueezeHead)  # open_gate_exploration != 1 needs the gate
        assert isinstance(self.action_dist, DiagGaussianDistribution)  # a Box action space
        opening = head.opening(latent_pi).detach()
        log_std = self.log_std + th.log1p(-(1.0 - self.open_gate_exploration) * opening)  # (B, n)
        return self.action_dist.proba_distribution(head(latent_pi), log_std)


class SetActor(Actor):
    """SAC's squashed-Gaussian actor with a set network and per-actuator mean and log-std heads."""

    def __init__(self, *args: Any, hidden: int = DEFAULT_HIDDEN, **kwargs: Any) -> None:
        kwargs["net_arch"] = []
        super().__init__(*args, **kwargs)
        if self.use_sde:
            raise ValueError("SetSACPolicy does not support gSDE (use_sde=True)")
        self.hidden = hidden
        self.latent_pi = ActuatorSetNetwork(hidden=hidden)  # type: ignore[assignment]
        self.mu = PerActuatorHead(hidden)
        self.log_std = PerActuatorHead(hidden)  # type: ignore[assignment]

    def get_action_dist_params(self, obs: Any) -> tuple[th.Tensor, th.Tensor, dict[str, th.Tensor]]:
        """Mean and clamped log-std ``(B, n)`` of each actuator's action."""
        features = self.extract_features(obs, self.features_extractor)
        mixed, _ = self.latent_pi(features)
        log_std = th.clamp(self.log_std(mixed), LOG_STD_MIN, LOG_STD_MAX)  # type: ignore[operator]
        return self.mu(mixed), log_std, {}

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["hidden"] = self.hidden
        return data


class SetCritic(BaseModel):
    """SAC's twin Q-networks over the set observation with each actuator's action in its own row.

    Same constructor and methods as SB3's ``ContinuousCritic`` (``net_arch`` is not used).
    """

    features_extractor: BaseFeaturesExtractor

    def __init__(
        self,
        observation_space: spaces.Space[Any],
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 2,
        share_features_extractor: bool = True,
        hidden: int = DEFAULT_HIDDEN,
    ) -> None:
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.share_features_extractor = share_features_extractor
        self.n_critics = n_critics
        self.q_networks: list[nn.Module] = []
        for k in range(n_critics):
            network = nn.ModuleDict(
                {"set": ActuatorSetNetwork(features=SET_FEATURES + 1, hidden=hidden), "out": nn.Linear(hidden, 1)}
            )
            self.add_module(f"qf{k}", network)
            self.q_networks.append(network)

    @staticmethod
    def _rows_with_actions(features: th.Tensor, actions: th.Tensor) -> th.Tensor:
        rows = features.reshape(features.shape[0], -1, SET_FEATURES)
        column = th.cat([th.zeros_like(actions[:, :1]), actions], dim=1)[..., None]  # the element's row: 0
        return th.cat([rows, column], dim=-1)

    @staticmethod
    def _q(network: nn.Module, rows: th.Tensor) -> th.Tensor:
        mixed, context = network["set"](rows)  # type: ignore[index]
        return network["out"](context + mixed.mean(dim=1))  # type: ignore[index,no-any-return]

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, ...]:
        """Q-values ``(B, 1)`` of every critic."""
        with th.set_grad_enabled(not self.share_features_extractor):
            features = self.extract_features(obs, self.features_extractor)
        rows = self._rows_with_actions(features, actions)
        return tuple(self._q(network, rows) for network in self.q_networks)

    def q1_forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The first critic's Q-value ``(B, 1)``."""
        with th.no_grad():
            features = self.extract_features(obs, self.features_extractor)
        return self._q(self.q_networks[0], self._rows_with_actions(features, actions))


class SetSACPolicy(SACPolicy):
    """SB3 SAC policy over the set observation: :class:`SetActor` and :class:`SetCritic`.

    Extra keyword ``hidden`` (default 64); ``net_arch`` is not used.
    """

    def __init__(
        self, observation_space: spaces.Space[Any], *args: Any, hidden: int = DEFAULT_HIDDEN, **kwargs: Any
    ) -> None:
        check_set_space(observation_space)
        self.hidden = hidden
        super().__init__(observation_space, *args, **kwargs)

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> Actor:
        """The set actor."""
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return SetActor(**actor_kwargs, hidden=self.hidden).to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> SetCritic:  # type: ignore[override]
        """The set critics."""
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return SetCritic(**critic_kwargs, hidden=self.hidden).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["hidden"] = self.hidden
        return data


def register_aliases() -> None:
    """Make ``"SetPolicy"`` a policy name of PPO, A2C (:class:`SetActorCriticPolicy`) and SAC
    (:class:`SetSACPolicy`), so ``PPO("SetPolicy", env)`` and RL Zoo's ``policy: SetPolicy`` work.

    Importing this module calls it. It adds one entry to each algorithm's ``policy_aliases`` table.
    """
    for algo in (PPO, A2C):
        algo.policy_aliases[POLICY_ALIAS] = SetActorCriticPolicy
    SAC.policy_aliases[POLICY_ALIAS] = SetSACPolicy


register_aliases()
