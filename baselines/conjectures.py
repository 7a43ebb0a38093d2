"""Test the paper's three conjectured properties (Sec. VI) on random triangles.

Usage::

    python -m baselines.conjectures                      # 100,000 / 300 / 300 triangles
    python -m baselines.conjectures --feasible 1000000 --simulated 2000 --seed 1

1. The incenter of a triangle is always a feasible goal (closed form, no simulation).
2. The incenter's capture region reaches each of the three actuators: the noise-free descent from a
   point on each angle bisector, ``--vertex-offset`` of the vertex-incenter distance away from the
   vertex, ends at the incenter.
3. The incenter lies in the capture region of every feasible goal of the triangle: for
   ``--goals`` feasible goals per triangle, the descent from the incenter ends at the goal.

Triangles have vertices uniform in [0, 100]^2 (thin ones included; only near-degenerate ones with
an area below ``MIN_AREA`` are skipped and counted). Every counterexample is printed with its
coordinates; the exit status is 1 if any was found.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from actuator_env.cli import HelpFormatter
from actuator_env.physics.dynamics import PAPER_STRENGTH
from actuator_env.physics.geometry import cross2
from baselines.amplitudes import cage_amplitudes, minimum_margin
from baselines.capture import CAPTURED, descend
from baselines.triangulation import incenters

FloatArray = NDArray[np.float64]
MIN_AREA = 1.0  # [units^2] of a 100 x 100 box; below this a triangle is numerically degenerate
GOAL_TRIES = 50  # candidate points drawn per wanted feasible goal


@dataclass
class Report:
    """Counts and counterexamples of one property."""

    name: str
    tried: int = 0
    skipped: int = 0
    counterexamples: list[str] = field(default_factory=list)


def random_triangles(rng: np.random.Generator, count: int) -> tuple[FloatArray, int]:
    """``count`` random non-degenerate triangles ``(count, 3, 2)`` and how many degenerate were skipped."""
    kept: list[FloatArray] = []
    skipped = 0
    while sum(len(k) for k in kept) < count:
        batch = rng.uniform(0.0, 100.0, size=(count, 3, 2))
        area = 0.5 * np.abs(cross2(batch[:, 1] - batch[:, 0], batch[:, 2] - batch[:, 0]))
        skipped += int(np.count_nonzero(area < MIN_AREA))
        kept.append(batch[area >= MIN_AREA])
    return np.concatenate(kept)[:count], skipped


def incenter_feasible(triangles: FloatArray) -> NDArray[np.bool_]:
    """Property 1 for a batch: ``lambda_min(M) > 1/4`` at the incenter, vectorized."""
    centre = incenters(triangles)  # (T, 2)
    sides = np.linalg.norm(np.roll(triangles, -1, axis=1) - np.roll(triangles, 1, axis=1), axis=2)
    lam = sides / sides.sum(axis=1, keepdims=True)  # barycentric coordinates of the incenter
    u = centre[:, None, :] - triangles
    u /= np.linalg.norm(u, axis=2, keepdims=True)
    m = np.einsum("tk,tki,tkj->tij", lam, u, u)
    return np.asarray(np.linalg.eigvalsh(m)[:, 0] > 0.25)


def check_reach(triangles: FloatArray, offset: float, report: Report) -> None:
    """Property 2: points next to each vertex on its bisector descend to the incenter."""
    for tri in tqdm(triangles, desc="property 2", leave=False):
        centre = incenters(tri[None])[0]
        amplitudes = cage_amplitudes(tri, centre)
        starts = tri + offset * (centre - tri)
        status = descend(starts, tri, amplitudes, centre, PAPER_STRENGTH, tri)
        report.tried += 1
        for k in np.flatnonzero(status != CAPTURED):
            report.counterexamples.append(
                f"triangle {np.round(tri, 4).tolist()}: start {np.round(starts[k], 4).tolist()} next to vertex "
                f"{np.round(tri[k], 4).tolist()} does not reach the incenter {np.round(centre, 4).tolist()} "
                f"(descent {'escaped' if status[k] == 0 else 'unresolved'})"
            )


def check_incenter_captured(triangles: FloatArray, goals: int, rng: np.random.Generator, report: Report) -> None:
    """Property 3: the incenter descends to every sampled feasible goal."""
    for tri in tqdm(triangles, desc="property 3", leave=False):
        centre = incenters(tri[None])[0]
        candidates = rng.dirichlet(np.ones(3), size=goals * GOAL_TRIES) @ tri
        feasible = candidates[minimum_margin(tri, candidates) > 0][:goals]
        if feasible.shape[0] == 0:
            report.skipped += 1
            continue
        report.tried += 1
        for goal in feasible:
            status = descend(centre[None], tri, cage_amplitudes(tri, goal), goal, PAPER_STRENGTH, tri)[0]
            if status != CAPTURED:
                outcome = "escaped" if status == 0 else "unresolved"
                report.counterexamples.append(
                    f"triangle {np.round(tri, 4).tolist()}: incenter {np.round(centre, 4).tolist()} is not captured "
                    f"by the feasible goal {np.round(goal, 4).tolist()} (descent {outcome})"
                )


def main(argv: list[str] | None = None) -> int:
    """Run the three checks, print the report; 1 if a counterexample was found."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--feasible", type=int, default=100_000, help="triangles for property 1")
    parser.add_argument("--simulated", type=int, default=300, help="triangles for properties 2 and 3")
    parser.add_argument("--goals", type=int, default=10, help="feasible goals per triangle for property 3")
    parser.add_argument(
        "--vertex-offset", type=float, default=0.05, help="property 2 start, fraction of the way to the incenter"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-print", type=int, default=1000, help="counterexamples printed per property")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)

    reports = [Report("1: the incenter is a feasible goal"),
               Report("2: the incenter's capture region reaches each actuator"),
               Report("3: the incenter is captured by every feasible goal")]  # fmt: skip
    triangles, skipped = random_triangles(rng, args.feasible)
    feasible = incenter_feasible(triangles)
    reports[0].tried, reports[0].skipped = len(triangles), skipped
    for tri in triangles[~feasible]:
        reports[0].counterexamples.append(f"triangle {np.round(tri, 4).tolist()}: incenter infeasible")
    simulated, skipped = random_triangles(rng, args.simulated)
    reports[1].skipped = skipped
    check_reach(simulated, args.vertex_offset, reports[1])
    check_incenter_captured(simulated, args.goals, rng, reports[2])

    found = False
    for report in reports:
        print(f"property {report.name}: {report.tried} triangles tried, {report.skipped} skipped, "
              f"{len(report.counterexamples)} counterexamples")  # fmt: skip
        for line in report.counterexamples[: args.max_print]:
            print(f"  counterexample: {line}")
        if len(report.counterexamples) > args.max_print:
            print(f"  ... {len(report.counterexamples) - args.max_print} more")
        found |= bool(report.counterexamples)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
