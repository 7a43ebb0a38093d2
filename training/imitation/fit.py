"""The fit of :mod:`training.imitate`: where it starts (:func:`start_state`), the policy's
deterministic actions regressed on the teacher's labels (:func:`fit`), its Adam groups, and labels
recorded in a Minari dataset."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import torch as th
from numpy.typing import NDArray
from stable_baselines3 import PPO

from actuator_env.errors import ConfigError
from actuator_env.step.actions import LOG_DECADES
from training.networks.set_policy import GATE_PREFIX, SQUEEZE_HEAD_PREFIXES, GatedSqueezeHead
from training.rl.finetune import (
    exponential_head_state,
    recorded_amplitude_mode,
    recorded_set_observation,
    squeeze_column_state,
)

if TYPE_CHECKING:
    from training.imitation.args import Args


def start_state(args: Args, fresh: dict[str, th.Tensor]) -> dict[str, th.Tensor]:
    """The weights of ``--init`` for this run's network (an exponential head, ``--observation``): a
    log-mode agent's linear head becomes the exponential head (the same amplitudes), a ``"set"``
    agent's constant column is folded away for ``"set-squeeze"`` (the same actions), and an agent
    without a squeeze gate gets ``fresh``'s gate and correction (this run's new network's), which
    start shut and at 0.

    Raises:
        ConfigError: a linear head not recorded as log mode, or over other decades than the run's.
    """
    reference = PPO.load(args.init, device="cpu")
    state = reference.policy.state_dict()
    if reference.policy_kwargs.get("amplitude_decades") is None:
        mode = recorded_amplitude_mode(args.init)
        if mode != "log" or args.amplitude_decades != LOG_DECADES:
            raise ConfigError(
                f"--init {args.init} has a linear head: it must be a log-mode agent (its record says {mode!r}) "
                f"and --amplitude-decades {LOG_DECADES:g} (got {args.amplitude_decades:g})"
            )
        state = exponential_head_state(state)
    if args.observation == "set-squeeze" and recorded_set_observation(args.init) == "set":
        state = squeeze_column_state(state)
    gated = any(name.startswith(GATE_PREFIX) for name in state)
    if args.squeeze_gate and not gated:
        state = {**state, **{name: value for name, value in fresh.items() if name.startswith(SQUEEZE_HEAD_PREFIXES)}}
    elif gated and not args.squeeze_gate:
        raise ConfigError(f"--init {args.init} has a squeeze gate: pass --squeeze-gate (and --observation set-squeeze)")
    return state


def parameter_groups(model: PPO, args: Args) -> list[dict[str, Any]]:
    """The fit's Adam groups: everything at ``--learning-rate``; with ``--squeeze-gate`` the gate at
    ``--gate-learning-rate`` and the rest at ``--trunk-learning-rate`` (``--learning-rate`` when
    negative; left out when 0: frozen).

    The gate starts shut (its logit at ``GATE_INIT_BIAS``) and Adam moves a parameter by about its
    step size per step: with everything at 1e-3, one round's fit (28 steps) left the gate at a mean
    opening of 0.008 near the goal while the rest of the network, fitting the squeeze labels
    instead, forgot the approach (docs/lab/2026-12-17-holding-at-noise-2.md, "A gate for the squeeze").
    """
    parameters = list(model.policy.parameters())
    if not args.squeeze_gate:
        return [{"params": parameters, "lr": args.learning_rate}]
    head = model.policy.action_net
    assert isinstance(head, GatedSqueezeHead)  # squeeze_gate builds one
    gate = list(head.gate.parameters())
    trunk = args.learning_rate if args.trunk_learning_rate < 0.0 else args.trunk_learning_rate
    groups = [{"params": gate, "lr": args.gate_learning_rate}]
    if trunk > 0.0:
        rest = [p for p in parameters if all(p is not q for q in gate)]
        groups.append({"params": rest, "lr": trunk})
    return groups


def head_outputs(model: PPO, observations: th.Tensor) -> th.Tensor:
    """The action head's ``z (B, n)`` (:class:`training.networks.set_policy.ExponentialHead`), differentiable."""
    policy: Any = model.policy
    latent = policy.mlp_extractor.forward_actor(policy.extract_features(observations, policy.pi_features_extractor))
    z: th.Tensor = policy.action_net.latent(latent)
    return z


def fit(
    model: PPO,
    optimizer: th.optim.Optimizer,
    observations: NDArray[np.float32],
    labels: NDArray[np.float32],
    args: Args,
    rng: np.random.Generator,
    weights: NDArray[np.float32] | None = None,
) -> float:
    """Epochs of squared error between the policy's deterministic actions and the labels, in action
    space plus ``z_weight`` times in the exponential head's ``z``; the last epoch's mean loss.
    ``weights`` ``(N,)``: each label's weight in its batch's mean (``None``: all equal).

    Action space: where the teacher's choice between two actuators is a toss-up the fit averages
    them (both half on), which still pushes. ``z``: an amplitude of 0.01 is as far from 0.03 as 0.1
    from 0.3, so the small corrections that hold the element are learnt too (in action space alone
    they vanish next to the pushes, and the fit learns "all off" near the goal). The mean, not the
    likelihood: the deterministic action is what is evaluated. ``--z-clip``: :func:`z_error`, and
    the action error of the action as the env clips it (an RL agent's ``z`` can lie well above 1,
    where the head's action is tens and the unclipped error would swamp every other label).
    """
    head: Any = model.policy.action_net
    obs_t = th.as_tensor(observations)
    target = th.as_tensor(labels).clamp(-1.0, 1.0)
    target_z = head.to_latent(target)
    weight_t = th.ones(len(obs_t)) if weights is None else th.as_tensor(weights, dtype=th.float32)
    loss_sum = 0.0
    for _ in range(args.epochs):
        order = rng.permutation(len(obs_t))
        loss_sum, batches = 0.0, 0
        for start in range(0, len(order), args.batch_size):
            index = th.as_tensor(order[start : start + args.batch_size])
            z = head_outputs(model, obs_t[index])
            action = head.to_action(z)
            if args.z_clip:  # the env clips the action to [-1, 1], so beyond it nothing is wrong
                action = action.clamp(-1.0, 1.0)
            per_label = th.mean((action - target[index]) ** 2, dim=1)
            per_label = per_label + args.z_weight * th.mean(z_error(z, target_z[index], args.z_clip) ** 2, dim=1)
            weight = weight_t[index]
            loss = th.sum(weight * per_label) / th.sum(weight)
            optimizer.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            optimizer.step()
            loss_sum, batches = loss_sum + float(loss.detach()), batches + 1
        loss_sum /= max(batches, 1)
    return loss_sum


def z_error(z: th.Tensor, target: th.Tensor, clip: bool) -> th.Tensor:
    """``z - target``; with ``clip``, 0 where both lie at or beyond the same bound of [-1, 1]: the env
    clips the action there, so a policy whose off actuators sit at z = -3 (PPO leaves them wherever
    they are off) already acts as its label -1 says."""
    error = z - target
    if not clip:
        return error
    same_side = ((target <= -1.0) & (z <= -1.0)) | ((target >= 1.0) & (z >= 1.0))
    return th.where(same_side, th.zeros_like(error), error)


def dataset_labels(
    dataset_id: str, shape: tuple[int, ...] | None
) -> tuple[list[NDArray[np.float32]], list[NDArray[np.float32]]]:
    """The (observation, action) pairs of a Minari dataset's episodes, one array pair per episode.

    Raises:
        ConfigError: Minari is missing, the dataset is unknown, or its observations are not the set
            observation of this run's layouts (``shape``).
    """
    try:
        import minari
    except ModuleNotFoundError:
        raise ConfigError("--dataset needs Minari: pip install -e '.[datasets]'") from None
    if dataset_id not in minari.list_local_datasets():
        raise ConfigError(f"--dataset {dataset_id!r} is not a local Minari dataset (python -m training.datasets)")
    dataset = minari.load_dataset(dataset_id)
    if dataset.observation_space.shape != shape:
        raise ConfigError(
            f"--dataset {dataset_id!r} has observations of shape {dataset.observation_space.shape}, "
            f"this run's set observation is {shape} (record it with --observations set)"
        )
    observations, labels = [], []
    for episode in dataset.iterate_episodes():
        observations.append(np.asarray(episode.observations[:-1], dtype=np.float32))
        labels.append(np.asarray(episode.actions, dtype=np.float32))
    return observations, labels
