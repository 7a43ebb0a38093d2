"""Accuracy and cost of the step integrator against ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10).

``python benchmarks/integrator_accuracy.py``: on the paper layout (no obstacle, so the reference ODE
needs no wall events), 200 noise-free trajectories of 40 environment steps from random starts at
least 4 units from every actuator, each step holding uniform random amplitudes in [0, 1]. A
trajectory is compared until it comes within 2 units of an actuator or leaves the workspace (where
the environment would end it). Prints the field evaluations per step and the largest and the
95th-percentile end-of-step deviation from the reference. ``--quick``: 3 trajectories (a smoke run).
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.integrate import solve_ivp
from smoke import parse_args  # the sibling module's (benchmarks/ is the script's own sys.path entry)

from actuator_env import paper_scenario
from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.physics.dynamics import DynamicsParams, integrate
from actuator_env.physics.field import gradient, nearest_distance

STEPS = 40
MIN_START_DISTANCE = 4.0  # [units]
STOP_DISTANCE = 2.0  # [units]: closer to an actuator, the comparison stops
QUICK_TRAJECTORIES = 3


def reference_step(x: np.ndarray, actuators: np.ndarray, amplitudes: np.ndarray, params: DynamicsParams) -> np.ndarray:
    """The end of one step by DOP853 at tight tolerances."""

    def flow(_: float, y: np.ndarray) -> np.ndarray:
        return -gradient(y[None], actuators, amplitudes, params.strength)[0]

    sol = solve_ivp(flow, (0.0, params.dt), x, method="DOP853", rtol=1e-10, atol=1e-10)
    return np.asarray(sol.y[:, -1])


def main(argv: list[str] | None = None) -> None:
    """Run the comparison and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--trajectories", type=positive_int, default=200, help="random starts compared")
    parser.add_argument("--seed", type=int, default=0, help="seed of the starts and the amplitudes")
    defaults = DynamicsParams()
    parser.add_argument("--tolerance", type=float, default=defaults.tolerance, help="local error per substep [units]")
    parser.add_argument("--chord-tolerance", type=float, default=defaults.chord_tolerance, help="[units]")
    parser.add_argument("--max-displacement", type=float, default=defaults.max_substep_displacement, help="[units]")
    args = parse_args(parser, argv, trajectories=QUICK_TRAJECTORIES)
    scenario = paper_scenario()
    params = DynamicsParams(
        tolerance=args.tolerance,
        chord_tolerance=args.chord_tolerance,
        max_substep_displacement=args.max_displacement,
    )
    actuators = scenario.actuators
    box = np.asarray(scenario.bounds)
    rng = np.random.default_rng(args.seed)
    errors: list[float] = []
    evaluations: list[int] = []
    for _ in range(args.trajectories):
        while True:
            start = rng.uniform(box[:2], box[2:])
            if nearest_distance(start[None], actuators)[0] >= MIN_START_DISTANCE:
                break
        ours = start.copy()
        exact = start.copy()
        for _ in range(STEPS):
            amplitudes = rng.uniform(0.0, 1.0, size=actuators.shape[0])
            result = integrate(
                ours[None],
                actuators[None],
                amplitudes[None],
                params,
                box[None],
                np.zeros((1, 0, 2)),
                np.zeros((1, 0, 2)),
            )
            exact = reference_step(exact, actuators, amplitudes, params)
            ours = result.positions[0]
            if result.exited[0] or result.hit_actuator[0] or not np.all((exact > box[:2]) & (exact < box[2:])):
                break
            if nearest_distance(exact[None], actuators)[0] < STOP_DISTANCE:
                break
            evaluations.append(int(result.evaluations[0]))
            errors.append(float(np.linalg.norm(ours - exact)))
    err = np.asarray(errors)
    print(f"steps compared: {err.size} ({args.trajectories} trajectories of up to {STEPS} steps, seed {args.seed})")
    print(f"field evaluations per step: mean {np.mean(evaluations):.2f}, max {np.max(evaluations)}")
    print(
        f"deviation from solve_ivp [units]: max {err.max():.4f}, "
        f"p95 {np.quantile(err, 0.95):.4f}, mean {err.mean():.5f}"
    )


if __name__ == "__main__":
    run_cli(main)
