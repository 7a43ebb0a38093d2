"""Integration of the gradient flow: analytic solutions, solve_ivp, walls, bounds, parameters."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from actuator_env.errors import ConfigError
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams, StepResult, integrate
from actuator_env.physics.field import gradient
from actuator_env.physics.geometry import polygon_edges

K = 13_500.0
BOUNDS = np.array([[0.0, 0.0, 100.0, 100.0]])
NO_EDGES = np.zeros((1, 0, 2))


def run(
    start: tuple[float, float],
    actuators: np.ndarray,
    amplitudes: np.ndarray,
    params: DynamicsParams,
    obstacles: tuple[np.ndarray, ...] = (),
    duration: float | None = None,
) -> StepResult:
    starts, ends = polygon_edges(obstacles)
    return integrate(
        np.array([start]),
        actuators[None],
        amplitudes[None],
        params,
        BOUNDS,
        starts[None],
        ends[None],
        duration=duration,
    )


def test_zero_amplitudes_do_not_move_the_element() -> None:
    actuators = np.array([[10.0, 10.0], [90.0, 10.0], [50.0, 90.0]])
    result = run((40.0, 40.0), actuators, np.zeros(3), DynamicsParams())
    np.testing.assert_array_equal(result.positions[0], [40.0, 40.0])
    assert result.evaluations[0] == 4  # one substep of the 3(2) pair: the first stage and three more


def test_one_actuator_matches_the_analytic_radial_solution() -> None:
    # dr/dt = 2 k a / r^3  =>  r(t)^4 = r0^4 + 8 k a t; the direction stays radial.
    actuators = np.array([[20.0, 20.0], [99.0, 1.0], [1.0, 99.0]])
    amplitudes = np.array([0.5, 0.0, 0.0])
    r0, duration = 3.0, 40.0
    direction = np.array([0.6, 0.8])
    expected_r = (r0**4 + 8 * K * 0.5 * duration) ** 0.25
    default = DynamicsParams()
    finer = DynamicsParams(tolerance=default.tolerance / 100, chord_tolerance=default.chord_tolerance / 100)
    for params, rtol in ((default, 1e-2), (finer, 1e-4)):
        result = run(tuple(actuators[0] + r0 * direction), actuators, amplitudes, params, duration=duration)
        offset = result.positions[0] - actuators[0]
        np.testing.assert_allclose(np.linalg.norm(offset), expected_r, rtol=rtol)
        np.testing.assert_allclose(offset / np.linalg.norm(offset), direction, atol=1e-12)


def _reference(
    start: tuple[float, float], actuators: np.ndarray, amplitudes: np.ndarray, duration: float
) -> np.ndarray:
    sol = solve_ivp(
        lambda _t, x: -gradient(x[None], actuators, amplitudes, K)[0],
        (0.0, duration),
        np.array(start),
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
    )
    return np.asarray(sol.y[:, -1])


@pytest.mark.parametrize(
    ("start", "duration"),
    [((50.0, 45.0), 200.0), ((22.0, 21.0), 20.0)],  # the second starts 2.2 units from an actuator
    ids=["interior", "near-actuator"],
)
def test_trajectory_matches_solve_ivp_and_error_control_converges(start: tuple[float, float], duration: float) -> None:
    actuators = np.array([[20.0, 20.0], [80.0, 25.0], [50.0, 85.0]])
    amplitudes = np.array([1.0, 0.6, 0.8])
    reference = _reference(start, actuators, amplitudes, duration)
    travel = np.linalg.norm(reference - np.array(start))
    errors = []
    default = DynamicsParams()
    finer = DynamicsParams(tolerance=default.tolerance / 1000, chord_tolerance=default.chord_tolerance / 1000)
    for params in (default, finer):
        end = run(start, actuators, amplitudes, params, duration=duration).positions[0]
        errors.append(np.linalg.norm(end - reference))
    assert errors[0] < 0.01 * travel  # default accuracy: under 1% of the distance travelled
    assert errors[1] < 0.1 * errors[0]  # a 1000x tighter tolerance: error control does its work


def test_fast_element_stops_at_a_thin_wall_instead_of_tunnelling() -> None:
    actuators = np.array([[10.0, 50.0], [99.0, 99.0], [99.0, 1.0]])
    amplitudes = np.array([1.0, 0.0, 0.0])
    wall = np.array([[14.0, 40.0], [14.01, 40.0], [14.01, 60.0], [14.0, 60.0]])  # 0.01 units thick
    start = (11.5, 50.0)  # speed 2k/1.5^3 = 8000 units/time towards the wall
    free = run(start, actuators, amplitudes, DynamicsParams(dt=1.0))
    assert free.positions[0, 0] > 14.01  # without the wall it flies past the wall's position
    blocked = run(start, actuators, amplitudes, DynamicsParams(dt=1.0), obstacles=(wall,))
    assert blocked.collided[0]
    assert 13.99 < blocked.positions[0, 0] < 14.0
    np.testing.assert_allclose(blocked.positions[0, 1], 50.0, atol=1e-9)


def test_reaching_the_bounds_stops_on_the_boundary() -> None:
    actuators = np.array([[50.0, 50.0], [99.0, 99.0], [1.0, 99.0]])
    result = run((50.0, 45.0), actuators, np.array([1.0, 0.0, 0.0]), DynamicsParams(dt=500.0))
    assert result.exited[0]
    assert not result.collided[0]
    np.testing.assert_allclose(result.positions[0], [50.0, 0.0], atol=1e-9)


def test_attractive_actuator_captures_the_element_at_its_radius() -> None:
    actuators = np.array([[50.0, 50.0], [99.0, 99.0], [1.0, 99.0]])
    params = DynamicsParams(dt=100.0, actuator_radius=1.0)
    result = run((50.0, 40.0), actuators, np.array([-1.0, 0.0, 0.0]), params)
    assert result.hit_actuator[0]
    distance = np.linalg.norm(result.positions[0] - actuators[0])
    np.testing.assert_allclose(distance, 1.0, rtol=1e-9)  # it stops where its chord enters the disk
    assert not result.truncated[0]


def test_speed_cap_limits_displacement() -> None:
    actuators = np.array([[50.0, 50.0], [99.0, 99.0], [1.0, 99.0]])
    params = DynamicsParams(dt=1.0, max_speed=2.0)
    result = run((52.0, 50.0), actuators, np.array([1.0, 0.0, 0.0]), params)
    np.testing.assert_allclose(result.positions[0], [54.0, 50.0], rtol=1e-12)


def test_running_out_of_substeps_is_reported() -> None:
    actuators = np.array([[50.0, 50.0], [99.0, 99.0], [1.0, 99.0]])
    result = run((55.0, 50.0), actuators, np.array([1.0, 0.0, 0.0]), DynamicsParams(max_substeps=2))
    assert result.truncated[0]
    assert result.evaluations[0] == 1 + 3 * 2  # two attempted substeps


def test_substeps_respect_the_displacement_limit() -> None:
    actuators = np.array([[50.0, 50.0], [99.0, 99.0], [1.0, 99.0]])
    params = DynamicsParams(dt=0.01, max_substep_displacement=0.25, tolerance=10.0, chord_tolerance=10.0)
    # Speed 2k/27 = 1000 units/time at the start: the element travels ~2.8 units in dt.
    result = run((53.0, 50.0), actuators, np.array([1.0, 0.0, 0.0]), params)
    travel = np.linalg.norm(result.positions[0] - [53.0, 50.0])
    assert travel > 2.5
    assert (result.evaluations[0] - 1) // 3 >= travel / 0.25  # at least one substep per 0.25 units


def test_a_long_substep_cannot_jump_over_an_actuator() -> None:
    # A loose tolerance allows substeps of many units; the exact chord test still sees the actuator
    # at (60, 50) on the way, which the endpoints of a 10-unit chord would miss.
    actuators = np.array([[40.0, 50.0], [60.0, 50.2], [99.0, 1.0]])
    params = DynamicsParams(dt=50.0, tolerance=50.0, chord_tolerance=50.0, max_substep_displacement=10.0)
    result = run((45.0, 50.0), actuators, np.array([1.0, 0.0, 0.0]), params)
    assert result.hit_actuator[0]
    np.testing.assert_allclose(np.linalg.norm(result.positions[0] - actuators[1]), 1.0, rtol=1e-9)


def test_heading_noise_rotates_the_velocity() -> None:
    actuators = np.array([[50.0, 50.0], [99.0, 99.0], [1.0, 99.0]])
    amplitudes = np.array([1.0, 0.0, 0.0])
    params = DynamicsParams(dt=1e-3)
    starts, ends = polygon_edges(())
    result = integrate(
        np.array([[80.0, 50.0]]), actuators[None], amplitudes[None], params, BOUNDS, starts[None], ends[None],
        heading=np.array([np.pi / 2]),
    )  # fmt: skip
    step = result.positions[0] - np.array([80.0, 50.0])
    # Rotated by 90 degrees the element moves along +y; over dt the radial direction turns a little,
    # so the chord deviates by about |step| / (2 r) = 1.7e-5 (the exact flow does the same).
    unit = step / np.linalg.norm(step)
    np.testing.assert_allclose(unit, [0.0, 1.0], atol=3e-5)
    assert abs(unit[0]) > 1e-6


def test_noise_sampling_statistics_and_zero_level() -> None:
    noise = NoiseParams(heading_std=0.2, diffusion=0.5)
    heading, drift = noise.sample(np.random.default_rng(0), 200_000, dt=2.0)
    assert abs(heading.std() - 0.2) < 0.002
    # Displacement over dt has per-axis variance diffusion * dt.
    np.testing.assert_allclose((drift * 2.0).var(axis=0), [1.0, 1.0], rtol=0.02)
    rng = np.random.default_rng(1)
    state = rng.bit_generator.state
    heading0, drift0 = NoiseParams().scaled(0.0).sample(rng, 3, dt=2.0)
    assert rng.bit_generator.state == state  # level 0 draws nothing
    assert not heading0.any()
    assert not drift0.any()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 0.0}, "dynamics.dt must be > 0, got 0.0"),
        ({"strength": float("nan")}, "dynamics.strength must be finite, got nan"),
        ({"max_substeps": 1.5}, "dynamics.max_substeps must be an integer, got float 1.5"),
        ({"max_speed": -1.0}, "dynamics.max_speed must be > 0, got -1.0"),
        ({"max_substep_displacement": 0.0}, "dynamics.max_substep_displacement must be > 0, got 0.0"),
        ({"tolerance": float("inf")}, "dynamics.tolerance must be finite, got inf"),
        ({"chord_tolerance": -1.0}, "dynamics.chord_tolerance must be > 0, got -1.0"),
    ],
)
def test_invalid_dynamics_parameters_are_named(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace(".", r"\.").replace("(", r"\(")):
        DynamicsParams(**kwargs)  # type: ignore[arg-type]


def test_invalid_noise_is_named() -> None:
    with pytest.raises(ConfigError, match=r"noise\.heading_std must be >= 0, got -0\.1"):
        NoiseParams(heading_std=-0.1)


def test_at_noise_2_a_field_keeps_the_element_within_the_tolerance_more_often_than_all_off() -> None:
    """Why 0.4.0's noise-2 hold bound was withdrawn: its premise was that no step end stays within
    the tolerance with more than all-off's probability, exp(-1 / (2 * 0.2)) = 0.918 from the goal
    (diffusion variance 0.04 * 5 per axis per step). A field contracts the stiff axis within the
    step, so the paper goal's stiffest squeeze keeps more step ends inside (0.936 measured on 20,000
    rows; the two estimates are ~7 standard errors apart)."""
    import math

    import gymnasium as gym

    from actuator_env import paper_scenario
    from actuator_env.physics.dynamics import PAPER_STRENGTH
    from baselines.amplitudes import general_squeeze

    base = paper_scenario()
    scenario = base.replace(start=base.goal + np.array([1e-6, 0.0]))
    squeeze = general_squeeze(base.actuators, base.goal, PAPER_STRENGTH)
    assert squeeze is not None
    rows = 20_000
    stayed = {}
    for name, amplitudes in (("off", np.zeros(8)), ("squeeze", squeeze.amplitudes)):
        env = gym.make_vec("ActuatorNetHold-v0", num_envs=rows, scenario=scenario, noise=2.0)
        env.reset(seed=0)
        action = np.repeat((2.0 * amplitudes - 1.0)[None].astype(np.float32), rows, axis=0)
        _, _, _, _, info = env.step(action)
        stayed[name] = float(np.mean(np.asarray(info["distance"]) <= 1.0))
        env.close()
    expected_off = 1.0 - math.exp(-1.0 / (2 * 0.2))
    error = math.sqrt(expected_off * (1 - expected_off) / rows)
    assert abs(stayed["off"] - expected_off) < 4 * error
    assert stayed["squeeze"] - stayed["off"] > 4 * math.sqrt(2) * error


# Random123's published known-answer vectors for Philox4x32-10 (counter, key, output).
PHILOX_KNOWN_ANSWERS = [
    ((0, 0, 0, 0), (0, 0), (0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8)),
    ((0xFFFFFFFF,) * 4, (0xFFFFFFFF,) * 2, (0x408F276D, 0x41C83B0E, 0xA20BC7C6, 0x6D5451FD)),
    (
        (0x243F6A88, 0x85A308D3, 0x13198A2E, 0x03707344),
        (0xA4093822, 0x299F31D0),
        (0xD16CFE09, 0x94FDCCEB, 0x5001E420, 0x24126EA1),
    ),
]


@pytest.mark.parametrize(("counter", "key", "expected"), PHILOX_KNOWN_ANSWERS)
def test_philox_gives_the_reference_known_answers(
    counter: tuple[int, ...], key: tuple[int, int], expected: tuple[int, ...]
) -> None:
    from actuator_env.physics.kernel import philox4x32

    c0, c1, c2, c3 = counter
    assert tuple(int(word) for word in philox4x32(c0, c1, c2, c3, key[0], key[1])) == expected


def test_noise_stream_draws_independent_standard_normals() -> None:
    from actuator_env.physics.kernel import standard_normals

    steps = 100_000
    z = np.array([standard_normals(12345, 678, t) for t in range(steps)])  # (steps, 3)
    tolerance = 5 / np.sqrt(steps)  # five standard errors
    np.testing.assert_allclose(z.mean(axis=0), 0.0, atol=tolerance)
    np.testing.assert_allclose(z.std(axis=0), 1.0, atol=tolerance)
    correlations = np.corrcoef(np.column_stack([z, np.roll(z[:, 0], 1)]).T)  # the three and a lag of one step
    assert np.abs(correlations[np.triu_indices(4, 1)]).max() < tolerance
    other = np.array([standard_normals(12346, 678, t) for t in range(1000)])  # a neighbouring key
    assert abs(np.corrcoef(z[:1000, 0], other[:, 0])[0, 1]) < 0.15


def _drift_moves(steps: int = 3, seed: int = 7, **kwargs: Any) -> tuple[np.ndarray, gym.Env]:
    """Displacements ``(steps, 2)`` of an element with every actuator off (the drift alone)."""
    env = gym.make("ActuatorNet-v0", scenario="paper", amplitude_mode="mixed", **kwargs)
    env.reset(seed=seed)
    start = env.unwrapped.position  # type: ignore[attr-defined]
    moves = []
    for _ in range(steps):
        env.step(np.zeros(8, dtype=np.float32))
        position = env.unwrapped.position  # type: ignore[attr-defined]
        moves.append(position - start)
        start = position
    return np.array(moves), env


def test_a_noise_range_of_one_level_runs_that_level_bit_for_bit() -> None:
    fixed, _ = _drift_moves(noise=2.0)
    ranged, _ = _drift_moves(noise=1.0, noise_range=(2.0, 2.0))
    np.testing.assert_array_equal(ranged, fixed)


def test_a_noise_range_draws_each_episodes_level_after_its_key() -> None:
    # Each reset draws the scenario, the noise key, then the level: a level-1 env reset with the same
    # seed sits at the same generator state, so its next uniform draw is the ranged episode's level,
    # and the drift (its standard normals shared by every level) scales by it.
    levels = []
    for seed in range(6):
        base, env = _drift_moves(seed=seed, noise=1.0)
        level = float(env.unwrapped.np_random.uniform(0.5, 3.0))
        ranged, _ = _drift_moves(seed=seed, noise=1.0, noise_range=(0.5, 3.0))
        np.testing.assert_allclose(ranged, level * base, rtol=1e-9)
        levels.append(level)
    assert 0.5 <= min(levels) < max(levels) <= 3.0


@pytest.mark.parametrize(
    ("noise_range", "message"),
    [
        ((2.0, 1.0), "low <= high"),
        ((1.0,), "pair"),
        ("12", "pair"),
        ((1.0, float("nan")), "noise_range\\[1\\] must be finite"),
        ((-1.0, 1.0), "noise_range\\[0\\] must be >= 0"),
        (("a", 1.0), "noise_range\\[0\\] must be a real number"),
    ],
)
def test_a_bad_noise_range_is_refused_by_name(noise_range: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        gym.make("ActuatorNet-v0", noise_range=noise_range)


def test_one_noise_stream_scales_with_the_noise_level() -> None:
    # All actuators off, the field vanishes: a step moves the element by the drift alone, drift * dt.
    # A reset seed gives one stream at every level, and the drift's standard deviation scales with the
    # level, so the displacement at level 2 is twice that at level 1, at every step.
    displacements = [_drift_moves(noise=level)[0] for level in (1.0, 2.0)]
    assert np.abs(displacements[0]).min() > 0.0
    np.testing.assert_allclose(displacements[1], 2.0 * displacements[0], rtol=1e-9)
    dt, diffusion = 5.0, NoiseParams().diffusion
    assert np.abs(displacements[0]).max() < 6 * np.sqrt(diffusion * dt)  # within six standard deviations


@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.Philox])
@pytest.mark.parametrize("before", ["nothing", "a 32-bit draw", "float32 draws"])
def test_a_reset_key_is_numpys_two_32_bit_integers_and_leaves_the_same_state(bit_generator: type, before: str) -> None:
    from actuator_env.step.noise_streams import KEY_BOUND, draw_key

    for seed in range(20):
        reference, fast = np.random.Generator(bit_generator(seed)), np.random.Generator(bit_generator(seed))
        for rng in (reference, fast):  # an odd 32-bit draw leaves half a 64-bit word buffered
            if before == "a 32-bit draw":
                rng.integers(0, 10, dtype=np.uint32)
            elif before == "float32 draws":
                rng.random(3, dtype=np.float32)
        expected = reference.integers(0, KEY_BOUND, size=2, dtype=np.uint64)
        assert draw_key(fast) == tuple(int(word) for word in expected)
        assert fast.integers(0, 7, dtype=np.uint32) == reference.integers(0, 7, dtype=np.uint32)
        assert fast.random() == reference.random()
