"""The set policies' networks: :class:`ActuatorSetNetwork` (every actuator row embedded by one shared
network, pooled into a context) and the action heads, each actuator's output from its own embedding
by one shared map.

:class:`PerActuatorHead` (linear), :class:`ExponentialHead` (an amplitude over decades: small
corrections as learnable as pushes) and :class:`GatedSqueezeHead` (the exponential head mixed with
each actuator's squeeze amplitude through a learned gate), used by
:class:`training.networks.set_policy.SetActorCriticPolicy`.
"""

from __future__ import annotations

import torch as th
from torch import nn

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


def _mlp(inputs: int, hidden: int, layers: int = 2) -> nn.Sequential:
    modules: list[nn.Module] = []
    for k in range(layers):
        modules += [nn.Linear(inputs if k == 0 else hidden, hidden), nn.Tanh()]
    return nn.Sequential(*modules)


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
    that has to compute it from the rows does not learn it (docs/lab/2026-12-17-holding-at-noise-2.md),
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
