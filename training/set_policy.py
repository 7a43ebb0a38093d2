"""Policies that treat the actuators as a set, for the ``observation="set"`` environments.

The observation is ``(n + 1, F)`` rows: row 0 the element's, rows ``1..n`` one per actuator with the
same ``F`` columns (:class:`actuator_env.step.observation.ObservationLayout`). :class:`ActuatorSetNetwork`
embeds every actuator row together with the element row by one shared network, pools the embeddings
(mean and max) into a context, and mixes each embedding with the context. Each actuator's action
comes from its own mixed embedding through one shared head, so permuting the actuators permutes the
actions (permutation equivariance, tested), and no weight depends on ``n``: a model trained on 8
actuators runs on 12 (load it with the new env's spaces, :func:`training.model_files.load_agent`).

- :class:`SetActorCriticPolicy`: for PPO (and A2C). Shared scalar log-std (a per-index one would
  tie the policy to ``n`` and to the actuators' order).
- :class:`SetSACPolicy`: for SAC; actor and twin critics are set networks, the critic reads each
  actuator's action in that actuator's row.

Both are usable by name through :data:`POLICY_KWARGS`-style ``policy_kwargs`` (``hidden``) and by
class, e.g. ``PPO(SetActorCriticPolicy, env)``; ``rl_zoo3`` takes them by their import path once
:mod:`training.set_policy` registers them as ``"SetPolicy"`` (see :func:`register_aliases`).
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
from actuator_env.step.observation import SET_FEATURES, SQUEEZE_COLUMN

DEFAULT_HIDDEN = 64  # width of every layer: per-actuator cost is tiny, 64 trains in minutes on a CPU
ACTION_GAIN = 0.01  # initial scale of the action heads (SB3's choice for its action layer)
# Initial bias of GatedSqueezeHead's gate: sigmoid(-6) = 0.0025, so a policy given the gate starts
# within 0.0025 |z_squeeze - z| of the head it had (0.005 in z for an off actuator at z = -3).
GATE_INIT_BIAS = -6.0
GATE_HIDDEN = 32  # width of the gate's and the correction's one hidden layer
# Where GatedSqueezeHead's additions sit in a SetActorCriticPolicy's state dict (its action_net).
GATE_PREFIX = "action_net.gate."
SQUEEZE_HEAD_PREFIXES = (GATE_PREFIX, "action_net.correction.")
POLICY_ALIAS = "SetPolicy"


def _mlp(inputs: int, hidden: int, layers: int = 2) -> nn.Sequential:
    modules: list[nn.Module] = []
    for k in range(layers):
        modules += [nn.Linear(inputs if k == 0 else hidden, hidden), nn.Tanh()]
    return nn.Sequential(*modules)


def check_set_space(space: spaces.Space[Any], extra_columns: int = 0) -> None:
    """Raise ``ValueError`` unless ``space`` is the set observation's ``Box (n + 1, F)`` (``F +
    extra_columns`` columns: a residual agent's rows carry its base's action, :mod:`training.residual`)."""
    width = SET_FEATURES + extra_columns
    if not isinstance(space, spaces.Box) or len(space.shape) != 2 or space.shape[1] != width:
        raise ValueError(
            f"set policies need the environment's observation='set' (a Box of shape (n + 1, {width})), got {space}"
        )


class ActuatorSetNetwork(nn.Module):
    """Per-actuator embeddings and a pooled context from set observations.

    Input ``(B, n + 1, F)`` (or flattened ``(B, (n + 1) F)``): row 0 the element, rows ``1..n`` the
    actuators. Output ``(B, n, hidden)`` per-actuator embeddings (equivariant) and ``(B, hidden)``
    context (invariant).

    Args:
        features: Columns per row ``F``.
        hidden: Width of every layer.
    """

    def __init__(self, features: int = SET_FEATURES, hidden: int = DEFAULT_HIDDEN) -> None:
        super().__init__()
        self.features = features
        self.hidden = hidden
        self.embed = _mlp(2 * features, hidden)  # an actuator's row with the element's
        self.pool = _mlp(2 * hidden + features, hidden, layers=1)  # mean, max and the element's row
        self.mix = _mlp(2 * hidden, hidden, layers=1)  # an embedding with the context

    def forward(self, observation: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """``(per_actuator (B, n, hidden), context (B, hidden))``."""
        rows = observation.reshape(observation.shape[0], -1, self.features)
        element, actuators = rows[:, 0], rows[:, 1:]
        paired = th.cat([actuators, element[:, None].expand_as(actuators)], dim=-1)
        embedded = self.embed(paired)
        context = self.pool(th.cat([embedded.mean(dim=1), embedded.amax(dim=1), element], dim=-1))
        mixed = self.mix(th.cat([embedded, context[:, None].expand_as(embedded)], dim=-1))
        return mixed, context


class PerActuatorHead(nn.Module):
    """One shared linear map from each actuator's embedding ``(B, n, h)`` to its output ``(B, n)``."""

    def __init__(self, hidden: int) -> None:
        super().__init__()
        self.linear = nn.Linear(hidden, 1)
        nn.init.orthogonal_(self.linear.weight, gain=ACTION_GAIN)
        nn.init.zeros_(self.linear.bias)

    def forward(self, latent: th.Tensor) -> th.Tensor:
        """``(B, n)``."""
        return self.linear(latent).squeeze(-1)  # type: ignore[no-any-return]


class ExponentialHead(nn.Module):
    """:class:`PerActuatorHead` whose output ``z`` is mapped to repulsive-mode actions exponentially.

    Amplitude ``a(z) = (10^(D (z + 1) / 2) - 1) / (10^D - 1)``, action ``2 a - 1``: ``z = -1`` is off,
    ``z = 1`` full, ``z = 0`` about ``10^(-D/2)``. Useful amplitudes span decades (an actuator's push
    falls with the cube of its distance, and holding needs a hundredth of what a push does), and a
    linear head cannot tell 0.01 from 0.03 in a mean-squared error; in ``z`` they are far apart.

    Args:
        hidden: Embedding width.
        decades: ``D``.
    """

    def __init__(self, hidden: int, decades: float) -> None:
        super().__init__()
        self.head = PerActuatorHead(hidden)
        self.decades = decades

    def latent(self, embedding: th.Tensor) -> th.Tensor:
        """``z (B, n)``, before the map."""
        return self.head(embedding)  # type: ignore[no-any-return]

    def forward(self, embedding: th.Tensor) -> th.Tensor:
        """Actions ``(B, n)`` (repulsive mode)."""
        return self.to_action(self.latent(embedding))

    def to_action(self, z: th.Tensor) -> th.Tensor:
        """Action of ``z``."""
        scale = 10.0**self.decades - 1.0
        amplitude: th.Tensor = (th.pow(10.0, self.decades * (z + 1.0) / 2.0) - 1.0) / scale
        return 2.0 * amplitude - 1.0

    def to_latent(self, action: th.Tensor) -> th.Tensor:
        """``z`` of a repulsive-mode action in [-1, 1] (the inverse of :meth:`to_action`)."""
        amplitude = (action.clamp(-1.0, 1.0) + 1.0) / 2.0
        return 2.0 * th.log10(1.0 + amplitude * (10.0**self.decades - 1.0)) / self.decades - 1.0


class GatedSqueezeHead(ExponentialHead):
    """:class:`ExponentialHead` whose ``z`` is mixed, actuator by actuator, with the ``z`` of the
    goal's stiffest squeeze that the ``"set-squeeze"`` observation carries in each actuator's row:
    ``z = z_net + g (z_squeeze + c - z_net)``. The gate ``g`` in (0, 1) and the correction ``c`` are
    small networks of the actuator's row and the element's; ``c`` is room for the hold feedback (the
    squeeze alone leaves an element that the noise pushed off the goal where it is): a residual on
    the squeeze, for RL to learn.

    Holding needs the squeeze, the solution of a linear program over the whole layout; a network
    that has to compute it from the rows does not learn it (docs/training.md, "Holding at noise 2"),
    while with the gate copying it is one output per actuator that can stay shut far from the goal.
    The gate reads the rows themselves (the element's distance to the goal is in them), not the
    embedding trained for the approach. Both start at nothing (their last layers' weights zero, the
    gate's bias :data:`GATE_INIT_BIAS`, the correction's 0): a start from an agent without them acts
    as that agent to within ``sigmoid(GATE_INIT_BIAS)``.

    Its input is the policy latent of a :class:`SetExtractor` built with ``rows=True``:
    ``(B, n, hidden + 2 F)``, each actuator's embedding, then its row and the element's.

    Args:
        hidden: Embedding width.
        decades: ``D`` of the amplitude map.
        latent_actions: Output ``z`` itself (the action of ``amplitude_mode="log"`` with ``D`` =
            ``LOG_DECADES``) instead of the repulsive-mode action.
    """

    def __init__(self, hidden: int, decades: float, latent_actions: bool = False) -> None:
        super().__init__(hidden, decades)
        self.hidden = hidden
        self.gate = _row_network(GATE_INIT_BIAS)
        self.correction = _row_network(0.0)
        self.latent_actions = latent_actions

    @property
    def gate_output(self) -> nn.Linear:
        """The gate network's last layer (its logit)."""
        return _last_linear(self.gate)

    @property
    def correction_output(self) -> nn.Linear:
        """The correction network's last layer."""
        return _last_linear(self.correction)

    def opening(self, latent: th.Tensor) -> th.Tensor:
        """The gate ``g (B, n)`` in (0, 1): 1 copies the squeeze (corrected)."""
        logit: th.Tensor = self.gate(latent[..., self.hidden :])
        return th.sigmoid(logit.squeeze(-1))

    def latent(self, embedding: th.Tensor) -> th.Tensor:
        """``z (B, n)``, the network's mixed with the corrected squeeze's."""
        z_net: th.Tensor = self.head(embedding[..., : self.hidden])
        rows = embedding[..., self.hidden :]
        squeeze = 2.0 * rows[..., SQUEEZE_COLUMN] - 1.0  # the amplitude as a repulsive-mode action
        correction: th.Tensor = self.correction(rows)
        target = self.to_latent(squeeze) + correction.squeeze(-1)
        return z_net + self.opening(embedding) * (target - z_net)

    def forward(self, embedding: th.Tensor) -> th.Tensor:
        """Actions ``(B, n)``: ``z`` or the repulsive-mode action (``latent_actions``)."""
        z = self.latent(embedding)
        return z if self.latent_actions else self.to_action(z)


def _last_linear(network: nn.Sequential) -> nn.Linear:
    layer = network[-1]
    assert isinstance(layer, nn.Linear)
    return layer


def _row_network(bias: float) -> nn.Sequential:
    """``(B, n, 2 F) -> (B, n, 1)``: one hidden layer; the output starts at ``bias`` everywhere."""
    output = nn.Linear(GATE_HIDDEN, 1)
    nn.init.zeros_(output.weight)
    nn.init.constant_(output.bias, bias)
    return nn.Sequential(nn.Linear(2 * SET_FEATURES, GATE_HIDDEN), nn.Tanh(), output)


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
    observation's ``F`` (a residual agent's rows carry its base's action, :mod:`training.residual`);
    ``squeeze_gate=True`` (for the ``"set-squeeze"`` observation) mixes the
    head with each actuator's squeeze amplitude (:class:`GatedSqueezeHead`: with ``amplitude_decades``
    the repulsive action, without it ``z`` over ``LOG_DECADES``, the log mode's action);
    ``open_gate_exploration`` (with the gate; default 1: the shared log-std alone) is the fraction of
    the Gaussian's standard deviation an actuator keeps where its gate is fully open:
    ``sigma_i = sigma (1 - (1 - f) g_i)``. The squeeze does not survive exploration that the approach
    needs (docs/training.md, "Holding at noise 2"), so this spares the actuators that copy it. The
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
