"""Test the paper's three conjectured properties (Sec. VI) on random triangles.

Usage::

    python -m baselines.conjectures                      # 100,000 / 300 / 300 triangles
    python -m baselines.conjectures --feasible 1000000 --simulated 2000 --seed 1

1. The incenter of a triangle is always a feasible goal (closed form, no simulation).
2. The incenter's capture region reaches each of the three actuators, tested as stated: around each
   vertex a fan of ``--directions`` start directions spread over the vertex's interior angle, at each
   of the shrinking ``--radii`` (fractions of the vertex-incenter distance); the region reaches the
   vertex when at every radius some start's noise-free descent ends at the incenter. Reported: the
   captured fraction per vertex, and as counterexamples the vertices with a radius where no start
   is captured.
3. The incenter lies in the capture region of every feasible goal of the triangle: for
   ``--goals`` feasible goals per triangle, the descent from the incenter ends at the goal.

Triangles have vertices uniform in [0, 100]^2 (thin ones included; only near-degenerate ones with
an area below ``MIN_AREA`` are skipped and counted). Every counterexample is printed with its
coordinates; the exit status is 1 if any was found.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from actuator_env.cli import HelpFormatter, open_fraction, positive_int, progress, run_cli
from actuator_env.physics.dynamics import PAPER_STRENGTH
from actuator_env.physics.geometry import cross2
from baselines.amplitudes import cage_amplitudes, minimum_margin
from baselines.capture import CAPTURED, descend
from baselines.triangulation import incenters

FloatArray = NDArray[np.float64]
MIN_AREA = 1.0  # [units^2] of a 100 x 100 box; below this a triangle is numerically degenerate
GOAL_TRIES = 50  # candidate points drawn per wanted feasible goal
LOW_FRACTION = 0.1  # property 2: vertices whose fan is captured less often than this are counted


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


def fan_starts(tri: FloatArray, vertex: int, radii: Sequence[float], directions: int) -> FloatArray:
    """Starts ``(R, D, 2)`` around ``tri[vertex]``: ``directions`` rays strictly inside its angle, at
    ``radii`` times the vertex-incenter distance."""
    v = tri[vertex]
    a, b = tri[(vertex + 1) % 3] - v, tri[(vertex + 2) % 3] - v
    start = np.arctan2(a[1], a[0])
    span = np.arctan2(cross2(a, b), float(np.dot(a, b)))  # signed interior angle from a to b
    angles = start + span * (np.arange(directions) + 0.5) / directions
    rays = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (D, 2)
    reach = float(np.linalg.norm(incenters(tri[None])[0] - v))
    return np.asarray(v + np.asarray(radii)[:, None, None] * reach * rays[None])


def check_reach(triangles: FloatArray, radii: Sequence[float], directions: int, report: Report) -> list[float]:
    """Property 2 with a fan of starts per vertex; returns each vertex's captured fraction."""
    fractions = []
    for tri in progress(triangles, len(triangles), "property 2"):
        centre = incenters(tri[None])[0]
        amplitudes = cage_amplitudes(tri, centre)
        report.tried += 1
        for vertex in range(3):
            starts = fan_starts(tri, vertex, radii, directions)
            status = descend(starts.reshape(-1, 2), tri, amplitudes, centre, PAPER_STRENGTH, tri)
            captured = (status == CAPTURED).reshape(len(radii), directions)
            fractions.append(float(captured.mean()))
            for r in np.flatnonzero(~captured.any(axis=1)):
                report.counterexamples.append(
                    f"triangle {np.round(tri, 4).tolist()}: no start at {radii[int(r)]:g} of the way from vertex "
                    f"{np.round(tri[vertex], 4).tolist()} to the incenter {np.round(centre, 4).tolist()} is captured "
                    f"({directions} directions)"
                )
    return fractions


def check_incenter_captured(triangles: FloatArray, goals: int, rng: np.random.Generator, report: Report) -> None:
    """Property 3: the incenter descends to every sampled feasible goal."""
    for tri in progress(triangles, len(triangles), "property 3"):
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
    parser.add_argument("--feasible", type=positive_int, default=100_000, help="triangles for property 1")
    parser.add_argument("--simulated", type=positive_int, default=300, help="triangles for properties 2 and 3")
    parser.add_argument("--goals", type=positive_int, default=10, help="feasible goals per triangle for property 3")
    parser.add_argument("--radii", type=open_fraction, nargs="+", default=[0.2, 0.1, 0.05, 0.02, 0.01],
                        help="property 2: start radii, fractions of the vertex-incenter distance")  # fmt: skip
    parser.add_argument("--directions", type=positive_int, default=15, help="property 2: start directions per vertex")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random triangles and goals")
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
    fractions = np.asarray(check_reach(simulated, args.radii, args.directions, reports[1]))
    check_incenter_captured(simulated, args.goals, rng, reports[2])

    low = int((fractions < LOW_FRACTION).sum())
    print(f"property 2: captured fraction of the fan starts per vertex: median {np.median(fractions):.2f}, "
          f"lowest {fractions.min():.2f}, below {LOW_FRACTION:.0%}: {low} of {fractions.size} vertices")  # fmt: skip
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
    sys.exit(run_cli(main))
