"""Roadmap build time against the number of actuators (the follow-up paper's cost grows as n^6).

Usage::

    python benchmarks/roadmap_build.py            # 5 layouts per size, sizes 8, 10, 12, 16, 20
    python benchmarks/roadmap_build.py --layouts 2
    python benchmarks/roadmap_build.py --quick     # a smoke run: one layout of 8 and of 10 actuators

For each size: random layouts without obstacles and with a holdable goal, the median build time of
:func:`baselines.roadmap.build_roadmap` (the squeezes' linear programs and the edges' rollouts, at
the default noise), its nodes and edges, and the time relative to the first size's median (8
actuators unless ``--sizes`` says otherwise) of the same run. One warm-up build first (numba compiles the integrator).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from smoke import parse_args  # the sibling module's (benchmarks/ is the script's own sys.path entry)

from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.scenarios.generators import RandomScenarioGenerator
from baselines.roadmap import build_roadmap

SIZES = (8, 10, 12, 16, 20)
SPACING = {8: 18.0, 10: 15.0, 12: 15.0, 16: 12.0, 20: 10.0}  # [units] between actuators: what fits
QUICK = {"layouts": 1, "sizes": [8, 10]}


def size(text: str) -> int:
    """An argparse type: a number of actuators with a spacing in :data:`SPACING`."""
    n = positive_int(text)
    if n not in SPACING:
        raise argparse.ArgumentTypeError(f"sizes measured: {', '.join(map(str, SPACING))}; got {text}")
    return n


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--layouts", type=positive_int, default=5, help="layouts per size")
    parser.add_argument(
        "--sizes", type=size, nargs="+", default=list(SIZES), help="numbers of actuators (the first is the base)"
    )
    args = parse_args(parser, argv, **QUICK)
    warm = RandomScenarioGenerator(num_actuators=8, num_obstacles=0, min_goal_rate=0.02)
    build_roadmap(warm(np.random.default_rng(0)))
    rows = []
    for n in args.sizes:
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
    print(f"| actuators | build [s] median (min-max) | x the {args.sizes[0]}-actuator build | nodes | edges |")
    print("|---|---|---|---|---|")
    for n, median, low, high, node_count, edge_count in rows:
        print(
            f"| {n} | {median:.2f} ({low:.2f}-{high:.2f}) | {median / base:.2f} | {node_count:.0f} | {edge_count:.0f} |"
        )


if __name__ == "__main__":
    run_cli(main)
