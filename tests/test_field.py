"""The field kernel against analytic values and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from actuator_env.physics.field import gradient, hessian, nearest_distance, potential, stiffness_bound

K = 13_500.0


def test_single_actuator_potential_is_inverse_square() -> None:
    actuators = np.array([[10.0, 20.0]])
    points = np.array([[13.0, 24.0], [10.0, 30.0]])  # distances 5 and 10
    u = potential(points, actuators, np.array([0.7]), K)
    np.testing.assert_allclose(u, [K * 0.7 / 25.0, K * 0.7 / 100.0], rtol=1e-14)


def test_single_actuator_pushes_radially_at_2ka_over_d_cubed() -> None:
    actuators = np.array([[50.0, 50.0]])
    d, a = 30.0, 0.4
    direction = np.array([0.6, 0.8])
    point = actuators[0] + d * direction
    velocity = -gradient(point[None], actuators, np.array([a]), K)[0]
    np.testing.assert_allclose(velocity, 2.0 * K * a / d**3 * direction, rtol=1e-13)


def test_paper_strength_gives_unit_speed_at_distance_30() -> None:
    actuators = np.array([[0.0, 0.0], [100.0, 100.0], [0.0, 100.0]])
    v = -gradient(np.array([[30.0, 0.0]]), actuators[:1], np.array([1.0]), K)
    np.testing.assert_allclose(np.linalg.norm(v), 1.0, rtol=1e-13)


def test_symmetric_pair_cancels() -> None:
    actuators = np.array([[40.0, 50.0], [60.0, 50.0]])
    grad = gradient(np.array([[50.0, 50.0]]), actuators, np.array([0.8, 0.8]), K)
    np.testing.assert_allclose(grad, 0.0, atol=1e-15)


def test_zero_amplitudes_give_zero_field() -> None:
    actuators = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    points = np.random.default_rng(0).uniform(1, 9, size=(20, 2))
    assert np.all(potential(points, actuators, np.zeros(3), K) == 0.0)
    assert np.all(gradient(points, actuators, np.zeros(3), K) == 0.0)


def _random_case(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    actuators = rng.uniform(0, 100, size=(5, 2))
    points = rng.uniform(0, 100, size=(30, 2))
    keep = np.min(np.linalg.norm(points[:, None] - actuators[None], axis=2), axis=1) > 5
    amplitudes = rng.uniform(-1, 1, size=5)
    return actuators, points[keep], amplitudes


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gradient_matches_finite_differences_of_potential(seed: int) -> None:
    actuators, points, amplitudes = _random_case(seed)
    h = 1e-5
    fd = np.stack(
        [
            (potential(points + h * e, actuators, amplitudes, K) - potential(points - h * e, actuators, amplitudes, K))
            / (2 * h)
            for e in np.eye(2)
        ],
        axis=1,
    )
    np.testing.assert_allclose(gradient(points, actuators, amplitudes, K), fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hessian_matches_finite_differences_of_gradient(seed: int) -> None:
    actuators, points, amplitudes = _random_case(seed)
    h = 1e-5
    columns = [
        (gradient(points + h * e, actuators, amplitudes, K) - gradient(points - h * e, actuators, amplitudes, K))
        / (2 * h)
        for e in np.eye(2)
    ]
    fd = np.stack(columns, axis=2)  # fd[b, i, j] = d grad_i / d x_j
    hess = hessian(points, actuators, amplitudes, K)
    np.testing.assert_allclose(hess, fd, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(hess, np.swapaxes(hess, 1, 2), rtol=1e-12)


def test_batched_layouts_match_one_layout_per_call() -> None:
    rng = np.random.default_rng(3)
    layouts = rng.uniform(0, 100, size=(4, 6, 2))
    amplitudes = rng.uniform(0, 1, size=(4, 6))
    points = rng.uniform(0, 100, size=(4, 2))
    batched = gradient(points, layouts, amplitudes, K)
    for b in range(4):
        np.testing.assert_array_equal(batched[b], gradient(points[b : b + 1], layouts[b], amplitudes[b], K)[0])


def test_an_actuator_that_is_off_adds_nothing_even_at_its_position() -> None:
    actuators = np.array([[10.0, 10.0], [40.0, 10.0]])
    point = np.array([[10.0, 10.0]])  # on the first actuator, which is off
    amplitudes = np.array([0.0, 0.5])
    np.testing.assert_allclose(gradient(point, actuators, amplitudes, K), [[2 * K * 0.5 / 30.0**3, 0.0]], rtol=1e-14)
    assert potential(point, actuators, amplitudes, K)[0] == pytest.approx(K * 0.5 / 900.0, rel=1e-14)
    # An actuator that is on is singular at its own position.
    assert potential(point, actuators, np.array([1.0, 0.5]), K)[0] == np.inf


def test_nearest_distance_is_the_euclidean_minimum() -> None:
    actuators, points, _ = _random_case(6)
    expected = np.min(np.linalg.norm(points[:, None, :] - actuators[None], axis=2), axis=1)
    np.testing.assert_allclose(nearest_distance(points, actuators), expected, rtol=1e-14)


def test_stiffness_bound_bounds_the_hessian_norm() -> None:
    actuators, points, amplitudes = _random_case(5)
    norms = np.linalg.norm(hessian(points, actuators, amplitudes, K), ord=2, axis=(1, 2))
    bound = stiffness_bound(points, actuators, amplitudes, K)
    assert np.all(norms <= bound * (1 + 1e-12))
    # For one actuator the bound is attained: the eigenvalues are 3 and -1 times 2ka/d^4.
    single = stiffness_bound(points, actuators[:1], amplitudes[:1], K)
    np.testing.assert_allclose(
        np.linalg.norm(hessian(points, actuators[:1], amplitudes[:1], K), ord=2, axis=(1, 2)), single
    )


def test_the_integrators_gradient_is_the_fields_bit_for_bit() -> None:
    """``kernel.gradient_at`` (the integrator's stages) against ``kernel.field_at`` (the full field):
    the same bits, off actuators and points next to an actuator included."""
    from actuator_env.physics import kernel

    rng = np.random.default_rng(3)
    for _ in range(200):
        actuators = rng.uniform(0.0, 100.0, (8, 2))
        amplitudes = rng.uniform(-1.0, 1.0, 8) * (rng.random(8) < 0.7)
        point = actuators[rng.integers(8)] + rng.normal(0.0, 10.0 ** rng.uniform(-6, 1), 2)
        full = kernel.field_at(point[0], point[1], actuators, amplitudes, 100.0)
        assert kernel.gradient_at(point[0], point[1], actuators, amplitudes, 100.0) == (
            full[kernel.GRAD_X],
            full[kernel.GRAD_Y],
        )
