"""RL that starts from an imitation policy: its weights, a critic warm-up and a KL anchor.

Fine-tuning a behaviour-cloned actor with PPO usually first makes it worse: the critic starts from
random weights, so the first advantages are noise and the first updates move the actor away from what
imitation taught it. Two standard remedies, usable together (``python -m training.train --init
agents/dagger_reach_s0.zip --critic-warmup 200000 --anchor-weight 1``):

* :class:`CriticWarmup`: for the first steps only the value function learns; the actor (its set
  network, its head and its log-std) is frozen, so the critic is fitted to the imitation policy's own
  returns before the actor moves.
* :class:`ImitationAnchor`: after every rollout, gradient steps on ``weight * KL(pi_0 || pi)`` over
  the rollout's states, ``pi_0`` a frozen copy of the starting policy; the weight halves every
  ``halflife`` steps, so the pull toward imitation fades as the return takes over. These are steps of
  their own (alternating with PPO's), not a term inside PPO's loss.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy

from actuator_env.errors import ConfigError
from actuator_env.step.actions import LOG_DECADES, AmplitudeMode, check_amplitude_mode
from actuator_env.step.observation import SET_KINDS, SQUEEZE_COLUMN, ObservationKind
from training.agents.manifest import manifest_entries
from training.agents.model_files import load_agent
from training.networks.set_policy import GatedSqueezeHead

ANCHOR_EPOCHS = 1  # passes over a rollout's states per anchor update
ANCHOR_BATCH = 512  # states per anchor gradient step


def actor_parameters(policy: ActorCriticPolicy) -> list[th.nn.Parameter]:
    """The parameters that set the action distribution: everything but the critic and value layer."""
    critic = {id(p) for p in policy.value_net.parameters()}
    extractor = policy.mlp_extractor
    for name in ("critic", "value_net"):  # the set extractor's critic network; SB3's MLP value branch
        module = getattr(extractor, name, None)
        if isinstance(module, th.nn.Module):
            critic |= {id(p) for p in module.parameters()}
    if not policy.share_features_extractor:
        critic |= {id(p) for p in policy.vf_features_extractor.parameters()}
    return [p for p in policy.parameters() if id(p) not in critic]


def init_policy(init: str | Path, env: object, log_std: float | None) -> ActorCriticPolicy:
    """The policy of the PPO model file ``init``, loaded for ``env``.

    ``log_std`` (when given) replaces the file's log-std: imitation fits the mean only, so the file's
    exploration width is whatever its constructor left there.
    """
    policy = load_agent("ppo", init, env).policy
    if log_std is not None:
        with th.no_grad():
            policy.log_std.fill_(log_std)
    return policy  # type: ignore[no-any-return]


def init_policy_kwargs(init: str | Path, env: object) -> dict[str, object]:
    """The ``policy_kwargs`` the model file ``init`` was built with (its network's shape)."""
    return dict(load_agent("ppo", init, env).policy_kwargs)


def log_mode_kwargs(policy_kwargs: dict[str, object], init: str | Path) -> dict[str, object]:
    """``policy_kwargs`` of an imitation policy, rebuilt for ``amplitude_mode="log"``: the same network
    with a linear head, which outputs the exponential head's ``z``.

    The set policy's exponential head maps ``z`` to the repulsive action of the amplitude
    ``(10^(D (z + 1) / 2) - 1) / (10^D - 1)``, the environment's log map when ``D`` is
    :data:`~actuator_env.step.actions.LOG_DECADES`: in the log mode the same weights act the same,
    with the policy's Gaussian over ``z``, where a noise changes an amplitude by a factor.

    Raises:
        ConfigError: the file's head is not exponential over ``LOG_DECADES`` decades.
    """
    decades = policy_kwargs.get("amplitude_decades")
    if decades != LOG_DECADES:
        raise ConfigError(
            f"--init {init} with --amplitude-mode log needs a set policy whose head is exponential over "
            f"{LOG_DECADES:g} decades (the log map's), got amplitude_decades={decades!r}"
        )
    return {**policy_kwargs, "amplitude_decades": None}


def recorded(init: str | Path, name: str, default: str) -> str | None:
    """The field ``name`` of the model file ``init``'s record: the entry of a ``manifest.json`` beside it
    (shipped agents), else the ``args.json`` of its run folder (the file's or, for a checkpoint, its
    parent's), ``default`` where the record omits it; ``None`` when no record names the file."""
    path = Path(init).resolve()
    for entry in manifest_entries(path.parent):
        if entry.get("file") == path.name:
            return str(entry.get(name, default))
    for folder in (path.parent, path.parent.parent):
        args = folder / "args.json"
        if args.exists():
            return str(json.loads(args.read_text(encoding="utf-8")).get(name, default))
    return None


def recorded_amplitude_mode(init: str | Path) -> AmplitudeMode | None:
    """The amplitude mode the model file ``init`` acts in, as its record says (:func:`recorded`)."""
    mode = recorded(init, "amplitude_mode", "repulsive")
    return None if mode is None else check_amplitude_mode(mode)


def recorded_set_observation(init: str | Path) -> ObservationKind:
    """The set observation kind (``"set"`` or ``"set-squeeze"``) the model file ``init`` reads, as its
    record says (:func:`recorded`; ``"set"`` without one).

    Raises:
        ConfigError: the record names an observation that is not a set kind.
    """
    kind = recorded(init, "observation", "set") or "set"
    for known in SET_KINDS:
        if kind == known:
            return known
    raise ConfigError(f"{init}: its record says observation {kind!r}, not one of the set kinds {list(SET_KINDS)}")


def init_kwargs(
    policy_kwargs: dict[str, object], init: str | Path, amplitude_mode: str
) -> tuple[dict[str, object], bool]:
    """``policy_kwargs`` for a run in ``amplitude_mode`` that starts from ``init``, and whether its
    weights need :func:`log_mode_state`.

    An exponential head (imitation) runs in the log mode through :func:`log_mode_kwargs`. A linear
    head's actions are in the mode it was trained in, which must be this run's: a log-mode agent
    continued in log mode keeps its weights as they are.

    Raises:
        ConfigError: a linear head recorded in another mode than ``amplitude_mode``, or in no record
            while ``amplitude_mode`` is not the default.
    """
    decades = policy_kwargs.get("amplitude_decades")
    if amplitude_mode == "log" and decades is not None:
        return log_mode_kwargs(policy_kwargs, init), True
    if decades is None:
        recorded = recorded_amplitude_mode(init)
        if recorded is None and amplitude_mode != "repulsive":
            raise ConfigError(
                f"--init {init}: no manifest.json or args.json beside it says which amplitude mode its actions "
                f"are in; --amplitude-mode {amplitude_mode} needs to know"
            )
        if recorded is not None and recorded != amplitude_mode:
            raise ConfigError(
                f"--init {init} acts in amplitude mode {recorded!r} (its record), this run in {amplitude_mode!r}"
            )
    return policy_kwargs, False


def log_mode_state(reference: ActorCriticPolicy) -> dict[str, th.Tensor]:
    """``reference``'s weights with its exponential head's inner layer as the linear head
    (:func:`log_mode_kwargs`); a :class:`~training.networks.set_policy.GatedSqueezeHead`'s as they are (the
    same head outputs ``z`` in the log mode)."""
    if isinstance(reference.action_net, GatedSqueezeHead):
        return dict(reference.state_dict())
    prefix = "action_net.head."
    return {
        (f"action_net.{name[len(prefix) :]}" if name.startswith(prefix) else name): value
        for name, value in reference.state_dict().items()
    }


def exponential_head_state(state: dict[str, th.Tensor]) -> dict[str, th.Tensor]:
    """The inverse of :func:`log_mode_state`: a log-mode set policy's weights with its linear head as
    the exponential head's inner layer (the same amplitudes in the repulsive mode, for imitation)."""
    prefix = "action_net."
    return {
        (f"{prefix}head.{name[len(prefix) :]}" if name.startswith(prefix) else name): value
        for name, value in state.items()
    }


# Where an actuator row enters the set networks: the first layer of each `embed`.
EMBED_LAYERS = ("mlp_extractor.actor.embed.0", "mlp_extractor.critic.embed.0")


def squeeze_column_state(state: dict[str, th.Tensor]) -> dict[str, th.Tensor]:
    """A ``"set"`` policy's weights for the ``"set-squeeze"`` observation, acting the same: the constant
    column's weights folded into the bias and zeroed, so the new column starts unread."""
    out = dict(state)
    for layer in EMBED_LAYERS:
        weight, bias = state[f"{layer}.weight"].clone(), state[f"{layer}.bias"].clone()
        bias += weight[:, SQUEEZE_COLUMN]
        weight[:, SQUEEZE_COLUMN] = 0.0
        out[f"{layer}.weight"], out[f"{layer}.bias"] = weight, bias
    return out


def start_from(model: PPO, reference: ActorCriticPolicy, init: str | Path, log_mode: bool = False) -> None:
    """Copy ``reference``'s weights (loaded from ``init``) into ``model``'s policy (with ``log_mode``
    through :func:`log_mode_state`).

    Raises:
        ConfigError: the file's policy is not the same network as ``model``'s.
    """
    state = log_mode_state(reference) if log_mode else reference.state_dict()
    try:
        model.policy.load_state_dict(state)
    except RuntimeError as error:  # torch's message lists the mismatched tensors
        raise ConfigError(f"--init {init}: its policy is not the network this run builds ({error})") from error


def _normal(policy: ActorCriticPolicy, states: th.Tensor) -> th.distributions.Normal:
    """The policy's Gaussian over actions at ``states`` (SB3's diagonal Gaussian)."""
    distribution = policy.get_distribution(states).distribution
    if not isinstance(distribution, th.distributions.Normal):
        raise ConfigError(f"the KL anchor needs a Gaussian policy, got {type(distribution).__name__}")
    return distribution


class CriticWarmup(BaseCallback):
    """Freeze the actor for the first ``steps`` environment steps, so only the critic learns."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        if steps < 0:
            raise ConfigError(f"critic warm-up must be at least 0 steps, got {steps}")
        self.steps = steps
        self.frozen = False

    def _set_frozen(self, frozen: bool) -> None:
        policy = self.model.policy
        assert isinstance(policy, ActorCriticPolicy)
        for parameter in actor_parameters(policy):
            parameter.requires_grad_(not frozen)
        self.frozen = frozen

    def _on_training_start(self) -> None:
        self._set_frozen(self.num_timesteps < self.steps)

    def _on_rollout_end(self) -> None:
        # Updates of rollouts within the first `steps` steps are the critic's; the first past them moves both.
        if self.frozen and self.num_timesteps > self.steps:
            self._set_frozen(False)

    def _on_step(self) -> bool:
        return True


class ImitationAnchor(BaseCallback):
    """After every rollout, pull the policy toward the starting one: ``weight * KL(pi_0 || pi)``.

    Args:
        reference: The starting policy ``pi_0`` (kept frozen; a resumed run passes it again).
        weight: The KL's weight at step 0.
        halflife: Environment steps over which the weight halves.
        learning_rate: Adam's step size for the anchor steps.
    """

    def __init__(self, reference: ActorCriticPolicy, weight: float, halflife: int, learning_rate: float) -> None:
        super().__init__()
        if not weight >= 0:
            raise ConfigError(f"anchor weight must be at least 0, got {weight}")
        if halflife < 1:
            raise ConfigError(f"anchor half-life must be at least 1 step, got {halflife}")
        self.weight = weight
        self.halflife = halflife
        self.learning_rate = learning_rate
        self.reference = copy.deepcopy(reference).requires_grad_(False)
        self.history: list[tuple[int, float, float]] = []  # (step, weight, mean KL before the steps)

    def _on_training_start(self) -> None:
        policy = self.model.policy
        assert isinstance(policy, ActorCriticPolicy)
        self.optimizer = th.optim.Adam(actor_parameters(policy), lr=self.learning_rate)

    def current_weight(self) -> float:
        """The KL's weight now: ``weight * 0.5 ** (steps / halflife)``."""
        return float(self.weight * 0.5 ** (self.num_timesteps / self.halflife))

    def _on_rollout_end(self) -> None:
        weight = self.current_weight()
        if weight <= 0:
            return
        policy = self.model.policy
        assert isinstance(policy, ActorCriticPolicy)
        buffer = self.model.rollout_buffer  # type: ignore[attr-defined]
        states = th.as_tensor(buffer.observations.reshape(-1, *buffer.obs_shape), device=policy.device)
        with th.no_grad():
            reference = _normal(self.reference, states)
        trainable = [p for p in actor_parameters(policy) if p.requires_grad]
        if not trainable:  # the critic warm-up still holds the actor
            return
        with th.no_grad():
            before = self._kl(reference, _normal(policy, states), slice(None))
        for _ in range(ANCHOR_EPOCHS):
            for index in th.split(th.randperm(len(states)), ANCHOR_BATCH):
                kl = self._kl(reference, _normal(policy, states[index]), index)
                self.optimizer.zero_grad()
                (weight * kl).backward()  # type: ignore[no-untyped-call]
                self.optimizer.step()
        self.history.append((int(self.num_timesteps), weight, float(before)))
        self.logger.record("anchor/weight", weight)
        self.logger.record("anchor/kl", float(before))

    @staticmethod
    def _kl(reference: th.distributions.Normal, current: th.distributions.Normal, index: object) -> th.Tensor:
        """Mean over states of ``KL(reference || current)``, summed over action dimensions."""
        ref = th.distributions.Normal(reference.mean[index], reference.stddev[index])  # type: ignore[index]
        return th.distributions.kl_divergence(ref, current).sum(dim=-1).mean()

    def _on_step(self) -> bool:
        return True
