"""Roadmap build time against the number of actuators (the follow-up paper's cost grows as n^6).

Usage::

    python benchmarks/roadmap_build.py            # 5 layouts per size, sizes 8, 10, 12, 16, 20
    python benchmarks/roadmap_build.py --layouts 2

For each size: random layouts without obstacles and with a holdable goal, the median build time of
:func:`baselines.roadmap.build_roadmap` (the squeezes' linear programs and the edges' rollouts, at
the default noise), its nodes and edges, and the time relative to the 8-actuator median of the same
run. One warm-up build first (numba compiles the integrator).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from actuator_env.cli import run_cli
from actuator_env.scenarios.generators import RandomScenarioGenerator
from baselines.roadmap import build_roadmap

SIZES = (8, 10, 12, 16, 20)
SPACING = {8: 18.0, 10: 15.0, 12: 15.0, 16: 12.0, 20: 10.0}  # [units] between actuators: what fits


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--layouts", type=int, default=5, help="layouts per size")
    args = parser.parse_args(argv)
    warm = RandomScenarioGenerator(num_actuators=8, num_obstacles=0, min_goal_rate=0.02)
    build_roadmap(warm(np.random.default_rng(0)))
    rows = []
    for n in SIZES:
        generator = RandomScenarioGenerator(
            num_actuators=n, num_obstacles=0, min_spacing=SPACING[n], min_goal_rate=0.02
        )
        times, nodes, edges = [], [], []
        for k in range(args.layouts):
            scenario = generator(np.random.default_rng(9_000_000 + 100 * n + k))
            started = time.perf_counter()
            roadmap = build_roadmap(scenario)
            times.append(time.perf_counter() - started)
            nodes.append(len(roadmap.nodes))
            edges.append(len(roadmap.edges))
        rows.append(
            (n, statistics.median(times), min(times), max(times), statistics.median(nodes), statistics.median(edges))
        )
    base = rows[0][1]
    print("| actuators | build [s] median (min-max) | x the 8-actuator build | nodes | edges |")
    print("|---|---|---|---|---|")
    for n, median, low, high, node_count, edge_count in rows:
        print(
            f"| {n} | {median:.2f} ({low:.2f}-{high:.2f}) | {median / base:.2f} | {node_count:.0f} | {edge_count:.0f} |"
        )


if __name__ == "__main__":
    run_cli(main)
