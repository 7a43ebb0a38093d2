"""Speed benchmarks, as ratios against references measured in the same run.

Usage::

    python benchmarks/run.py                 # full run, every row the median of 3 repeats
    python benchmarks/run.py --repeats 5     # more repeats
    python benchmarks/run.py --quick         # shorter timed loops

Every timed path is warmed up first; every row is the median of ``--repeats`` (at least 3) runs with
their minimum and maximum, ActuatorNet and its reference interleaved in each repeat, and a ratio is
the median of the per-repeat ratios.

Measures: single-environment steps/s of ActuatorNet-v0 (paper preset, default noise, random
actions sampled at each step or drawn before the loop, ``gymnasium.make`` with its default wrappers)
against Pendulum-v1 and CartPole-v1;
vector-environment env-steps/s (each project's own ``vector_entry_point``) at N = 1, 64, 1024,
8192; SB3 PPO training steps/s on ActuatorNet-v0 and CartPole-v1 with the same settings; the capture
region of one triangle on 100 x 100 and 1000 x 1000 grids against the paper's 30 s; and
``baselines.pcs.plan`` (set-up and the full noise-free plan) on random layouts of 8, 100 and 1,000
actuators.
"""

from __future__ import annotations

import argparse
import functools
import itertools
import math
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import gymnasium as gym
import numba
import numpy as np
from threads import busy_core  # the sibling script's (benchmarks/ is the script's own sys.path entry)

import actuator_env
from actuator_env import RandomScenarioGenerator
from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.errors import ConfigError
from actuator_env.physics.dynamics import PAPER_STRENGTH
from baselines.amplitudes import cage_amplitudes
from baselines.capture import descend
from baselines.pcs import PCSController, plan
from baselines.triangulation import barycentric, incenters

PAPER_CAPTURE_SECONDS = 30.0  # the paper: 100 x 100 grid, Matlab, 2 GHz Core Duo


WARMUP_STEPS = 200  # untimed steps first: loading the compiled kernels is not stepping
ACTION_POOL = 16  # random action batches drawn before the timed loop, used in turn (both envs alike)
WARMUP_CALLS = 70  # untimed vector steps: past the adaptive build's first probe (every 64 calls)


def steps_per_second(env_id: str, steps: int, pool: bool = False) -> float:
    """Random-action steps per second of ``gymnasium.make(env_id)``, resets included.

    Each step samples its action from the action space (Gymnasium's ``Box.sample`` costs about as
    much as a step of either env), or with ``pool`` takes it from :data:`ACTION_POOL` actions drawn
    before the timed loop: the env's own rate.
    """
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    if pool:
        drawn = [env.action_space.sample() for _ in range(ACTION_POOL)]
        actions = itertools.cycle(drawn)
    else:
        # A fresh sample at every step (iter(sample, None) would compare an array with None).
        actions = (env.action_space.sample() for _ in itertools.count())
    for _ in range(WARMUP_STEPS):
        _, _, terminated, truncated, _ = env.step(next(actions))
        if terminated or truncated:
            env.reset()
    started = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(next(actions))
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - started)


MIN_REPEATS = 3


@dataclass(frozen=True)
class Spread:
    """The median of repeated measurements with their minimum and maximum."""

    median: float
    low: float
    high: float

    @classmethod
    def of(cls, values: Sequence[float]) -> Spread:
        """The spread of ``values``."""
        return cls(statistics.median(values), min(values), max(values))

    def rate(self) -> str:
        """``median (min-max)`` of a rate."""
        return f"{self.median:,.0f} ({self.low:,.0f}-{self.high:,.0f})"

    def ratio(self) -> str:
        """``median (min-max)`` of a ratio."""
        return f"{self.median:.3f} ({self.low:.3f}-{self.high:.3f})"


def paired(ours: Callable[[], float], reference: Callable[[], float], repeats: int) -> tuple[Spread, Spread, Spread]:
    """``ours`` and ``reference`` measured in turn ``repeats`` times: their spreads and the spread of
    the per-repeat ratio ``ours / reference``."""
    pairs = [(ours(), reference()) for _ in range(repeats)]
    return (
        Spread.of([a for a, _ in pairs]),
        Spread.of([b for _, b in pairs]),
        Spread.of([a / b for a, b in pairs]),
    )


def vector_steps_per_second(env_id: str, num_envs: int, steps: int) -> float:
    """Random-action env-steps per second of ``gymnasium.make_vec(env_id)`` (its own vector env).

    A pool of :data:`ACTION_POOL` random action batches is drawn before the timed loop, so the rate is
    the environment's, not the action sampler's.
    """
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    env.action_space.seed(0)
    pool = [env.action_space.sample() for _ in range(ACTION_POOL)]
    for i in range(WARMUP_CALLS):  # compiled code loaded, the adaptive build's first probes done
        env.step(pool[i % ACTION_POOL])
    started = time.perf_counter()
    for i in range(steps):
        env.step(pool[i % ACTION_POOL])
    return steps * num_envs / (time.perf_counter() - started)


def evaluations_per_step(steps: int) -> float:
    """Mean field evaluations per step of ``ActuatorNet-v0`` (paper, noise 1) under random actions."""
    env = gym.make("ActuatorNet-v0")
    env.reset(seed=0)
    env.action_space.seed(0)
    total = 0
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        total += info["field_evaluations"]
        if terminated or truncated:
            env.reset()
    return total / steps


def ppo_fps(env_id: str, timesteps: int) -> float:
    """Training steps per second of SB3's PPO with its default settings and 8 environments.

    ActuatorNet-v0 trains on :class:`ActuatorNetSB3VecEnv` (what ``training.train`` uses), CartPole-v1
    on SB3's ``DummyVecEnv``.
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecEnv, VecMonitor

    from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv

    envs = 8
    env: VecEnv = (
        VecMonitor(ActuatorNetSB3VecEnv(envs, scenario="paper-random"))
        if env_id == "ActuatorNet-v0"
        else make_vec_env(env_id, n_envs=envs, seed=0)
    )
    model = PPO("MlpPolicy", env, n_steps=256, seed=0, device="cpu")
    model.learn(2048)  # warm-up: first rollout and update
    started = time.perf_counter()
    model.learn(timesteps, reset_num_timesteps=False)
    return timesteps / (time.perf_counter() - started)


def best_time(fn: Callable[[], object], repeat: int) -> float:
    """Fastest of ``repeat`` timed calls [s]."""
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return min(times)


def capture_seconds(resolution: int, repeat: int) -> float:
    """Seconds for the capture region of one well-shaped triangle on a ``resolution^2`` grid."""
    corners = np.array([[0.0, 0.0], [100.0, 0.0], [50.0, 86.6]])
    centre = incenters(corners[None])[0]
    amplitudes = cage_amplitudes(corners, centre)
    xs = np.linspace(0.0, 100.0, resolution)
    grid = np.stack(np.meshgrid(xs, xs), -1).reshape(-1, 2)

    def run() -> None:
        inside = np.all(barycentric(corners, grid) > 0, axis=1)
        descend(grid[inside], corners, amplitudes, centre, PAPER_STRENGTH, corners)

    return best_time(run, repeat)


PLAN_ATTEMPTS = 40  # layouts tried until one has a complete plan
TRIP = 50.0  # [units] start-goal distance of a timed plan: the trip stays the same while n grows
CLEARANCE = 4.0  # [units] kept between the goal and the actuators


def plan_layouts(num_actuators: int) -> RandomScenarioGenerator:
    """Random layouts at the paper's density: the workspace grows with ``n`` (100 x 100 for 8)."""
    side = 100.0 * math.sqrt(num_actuators / 8)
    return RandomScenarioGenerator(num_actuators=num_actuators, num_obstacles=1, bounds=(0.0, 0.0, side, side))


def plan_seconds(num_actuators: int, repeat: int) -> tuple[float, float, str]:
    """Seconds of the controller set-up (triangulation, blocked triangles, path, final squeeze) and of
    a full noise-free ``plan``, on the first random layout (seeds 0, 1, ...) with a complete plan for a
    goal ``TRIP`` units from its start."""
    generator = plan_layouts(num_actuators)
    failures: list[str] = []
    for seed in range(PLAN_ATTEMPTS):
        scenario = short_trip(generator(np.random.default_rng(seed)))
        if scenario is None or not plan_exists(scenario):
            continue
        started = time.perf_counter()
        result = plan(scenario)
        full = time.perf_counter() - started
        if not result:
            failures.append(str(result.failure))
            continue
        setup = best_time(functools.partial(PCSController, scenario, actuator_env.DynamicsParams()), repeat)
        failed = f", {len(failures)} earlier plan(s) failed" if failures else ""
        return setup, full, f"{len(result.triangles)}-triangle path; layout seed {seed}{failed}"
    return float("nan"), float("nan"), f"no complete plan in {PLAN_ATTEMPTS} layouts ({failures})"


def short_trip(scenario: actuator_env.Scenario) -> actuator_env.Scenario | None:
    """``scenario`` with its goal moved to ``TRIP`` units from the start (the first of 12 directions that
    gives a valid scenario ``CLEARANCE`` away from every actuator), or ``None``."""
    for angle in np.linspace(0.0, 2 * np.pi, 12, endpoint=False):
        goal = scenario.start + TRIP * np.array([np.cos(angle), np.sin(angle)])
        if np.min(np.linalg.norm(scenario.actuators - goal, axis=1)) < CLEARANCE:
            continue
        try:
            return scenario.replace(goal=goal)
        except actuator_env.ScenarioError:
            continue
    return None


def plan_exists(scenario: actuator_env.Scenario) -> bool:
    """Whether the controller set-up finds a path and a final squeeze."""
    return not PCSController(scenario, actuator_env.DynamicsParams()).reason


def cpu_model() -> str:
    """The CPU's model name (Linux), else the machine type."""
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def main(argv: list[str] | None = None) -> None:
    """Run the benchmarks and print a table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--quick", action="store_true", help="shorter timed loops")
    parser.add_argument("--repeats", type=positive_int, default=MIN_REPEATS, help="repeats per row (at least 3)")
    args = parser.parse_args(argv)
    if args.repeats < MIN_REPEATS:
        raise ConfigError(
            f"--repeats must be at least {MIN_REPEATS} (a median with its min and max), got {args.repeats}"
        )
    steps = 2_000 if args.quick else 10_000
    repeats = args.repeats

    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"numpy {np.__version__}, numba {numba.__version__}, gymnasium {gym.__version__}, "
          f"{time.strftime('%Y-%m-%d %H:%M')}; every row: median (min-max) of {repeats} repeats")  # fmt: skip
    print("\n| single env (random actions) | ActuatorNet-v0 steps/s | reference steps/s | ratio |")
    print("|---|---|---|---|")
    for reference, pool in (("Pendulum-v1", False), ("Pendulum-v1", True), ("CartPole-v1", False)):
        ours, theirs, ratio = paired(
            lambda p=pool: steps_per_second("ActuatorNet-v0", steps, p),  # type: ignore[misc]
            lambda r=reference, p=pool: steps_per_second(r, steps * 5, p),  # type: ignore[misc]
            repeats,
        )
        how = "pre-drawn actions" if pool else "sampled each step"
        print(f"| {reference}, {how} | {ours.rate()} | {theirs.rate()} | {ratio.ratio()} |")
    print(f"\nfield evaluations per step (paper, noise 1, random actions): {evaluations_per_step(steps):.2f}")

    print("\n| vector env, N | ActuatorNet-v0 env-steps/s | CartPole-v1 env-steps/s | ratio |")
    print("|---|---|---|---|")
    for n in (1, 64, 1024, 8192):
        calls = max(steps // (5 * n), 5)
        ours_vec, cart_vec, ratio = paired(
            lambda n=n, c=calls: vector_steps_per_second("ActuatorNet-v0", n, c),
            lambda n=n, c=calls: vector_steps_per_second("CartPole-v1", n, c * 10),
            repeats,
        )
        print(f"| {n} | {ours_vec.rate()} | {cart_vec.rate()} | {ratio.ratio()} |")
    busy_calls = max(steps // (5 * 1024), 5)
    idle, busy = [], []
    for _ in range(repeats):
        idle.append(vector_steps_per_second("ActuatorNet-v0", 1024, busy_calls))
        with busy_core():
            busy.append(vector_steps_per_second("ActuatorNet-v0", 1024, busy_calls))
    kept = Spread.of([b / i for b, i in zip(busy, idle, strict=True)])
    print(
        f"\none core busy (another process spinning), N = 1024: {Spread.of(busy).rate()} env-steps/s, "
        f"{kept.ratio()} of the idle rate {Spread.of(idle).rate()}"
    )
    goal_vec, box_vec, goal_ratio = paired(
        lambda: vector_steps_per_second("ActuatorNetGoal-v0", 1024, busy_calls),
        lambda: vector_steps_per_second("ActuatorNet-v0", 1024, busy_calls),
        repeats,
    )
    print(
        f"goal env's vector env, N = 1024: {goal_vec.rate()} env-steps/s = {goal_ratio.ratio()} x the Box env's "
        f"({box_vec.rate()})"
    )

    timesteps = 8_192 if args.quick else 32_768
    ours_fps, cart_fps, fps_ratio = paired(
        lambda: ppo_fps("ActuatorNet-v0", timesteps), lambda: ppo_fps("CartPole-v1", timesteps), repeats
    )
    print("\n| PPO training (SB3 defaults, 8 envs) | ActuatorNet-v0 steps/s | CartPole-v1 steps/s | ratio |")
    print("|---|---|---|---|")
    print(f"| paper-random | {ours_fps.rate()} | {cart_fps.rate()} | {fps_ratio.ratio()} |")

    print("\n| capture region of one triangle | seconds | speed-up over the paper's 30 s |")
    print("|---|---|---|")
    for resolution in (100, 1000):
        seconds = Spread.of([capture_seconds(resolution, 1) for _ in range(repeats)])
        print(f"| {resolution} x {resolution} grid | {seconds.median:.3f} ({seconds.low:.3f}-{seconds.high:.3f}) | "
              f"{PAPER_CAPTURE_SECONDS / seconds.median:,.0f}x |")  # fmt: skip

    print("\n| PCS, random layout at the paper's density, one obstacle, 50-unit trip | set-up s | plan s | outcome |")
    print("|---|---|---|---|")
    for n in (8, 100, 1000):
        setup, full, outcome = plan_seconds(n, repeats)
        print(f"| {n} actuators | {setup:.3f} | {full:.3f} | {outcome} |")


if __name__ == "__main__":
    run_cli(main)
