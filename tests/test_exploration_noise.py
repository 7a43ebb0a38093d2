"""Exploration noise in the repulsive and the log action: the maps agree with the transition's, and
only the log action keeps an actuator that is off nearly off."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from actuator_env.control.interface import EnvView
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.step.actions import AMPLITUDE_MODES, AmplitudeMode, amplitudes_of, to_actions
from training.diagnostics.exploration_noise import NoisyPolicy

ACTIONS = np.array([-1.0, -0.5, 0.0, 0.3, 1.0])


@pytest.mark.parametrize("mode", AMPLITUDE_MODES)
def test_amplitudes_of_is_the_transitions_map_and_to_actions_its_inverse(mode: AmplitudeMode) -> None:
    env = ActuatorNetEnv(scenario="paper", amplitude_mode=mode, noise=0.0)
    env.reset(seed=0)
    action = np.resize(ACTIONS, env.params.num_actuators).astype(np.float32)
    _, _, _, _, info = env.step(action)
    # Equal up to the last bit of the power function (numba's and NumPy's round 10^x apart by 1 ulp).
    np.testing.assert_allclose(info["amplitudes"], amplitudes_of(action, mode), rtol=1e-15, atol=0.0)
    np.testing.assert_allclose(to_actions(amplitudes_of(action, mode), mode), action, atol=1e-6)


class _Constant:
    """A stand-in model whose deterministic action is always ``action``."""

    def __init__(self, action: np.ndarray) -> None:
        self.action = action

    def predict(self, observation: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return np.tile(self.action, (observation.shape[0], 1)), None


def _view(batch: int) -> Any:
    class View:
        pass

    view = View()
    view.batch = batch  # type: ignore[attr-defined]
    return view


def test_without_noise_the_policy_is_the_models_in_both_spaces() -> None:
    model = _Constant(np.array([-1.0, -0.2, 0.5, 1.0], dtype=np.float32))
    for space in ("repulsive", "log"):
        actions = NoisyPolicy(model, 0.0, space).act(np.zeros((3, 5, 10), np.float32), _view(3))
        np.testing.assert_allclose(actions, np.tile(model.action, (3, 1)), atol=1e-5)


def test_only_the_log_action_keeps_an_off_actuator_nearly_off() -> None:
    model = _Constant(np.full(8, -1.0, dtype=np.float32))  # every actuator off
    observation = np.zeros((1000, 9, 10), np.float32)
    view: EnvView = _view(1000)
    additive = amplitudes_of(NoisyPolicy(model, 0.1, "repulsive").act(observation, view), "repulsive")
    relative = amplitudes_of(NoisyPolicy(model, 0.1, "log").act(observation, view), "repulsive")
    assert np.mean(additive > 0.0) == pytest.approx(0.5, abs=0.02)  # half the draws switch it on
    assert np.median(additive[additive > 0]) == pytest.approx(0.5 * 0.1 * 0.674, rel=0.1)  # half-normal's median
    assert relative.max() < 0.1 * additive.max()  # the log map: an amplitude near 0 stays near 0


def test_actions_in_another_mode_give_the_same_amplitudes() -> None:
    from actuator_env.step.actions import in_mode

    actions = np.array([[-1.0, -0.5, 0.0, 0.7, 1.0]], dtype=np.float32)
    np.testing.assert_array_equal(in_mode(actions, "log", "log"), actions)  # unchanged in its own mode
    repulsive = in_mode(actions, "log", "repulsive")
    np.testing.assert_allclose(amplitudes_of(repulsive, "repulsive"), amplitudes_of(actions, "log"), atol=1e-7)
    assert repulsive[0, 0] == -1.0  # off stays exactly off
