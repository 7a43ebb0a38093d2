"""The leaderboard of a comparison (:func:`leaderboard`, written as ``results/leaderboard.json``):
per task, a row per policy with its success per family at the default noise, its pooled difference
to PCS with its interval and the verdict; rendered for the report, the docs page
(:func:`leaderboard_page`), the README (:func:`short_leaderboard_table`) and the terminal."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from actuator_env.step.params import TASKS
from baselines.statistics import SIGNIFICANCE
from training.comparison.report.tables import difference_text, points
from training.comparison.suite import FAMILY_ORDER

HEADLINE_NOISE = 1.0  # the environment's default noise level (ActuatorNetEnv's noise=1.0): the leaderboard's
REFERENCE = "reference"  # the leaderboard's verdict for the reference itself


def _leaderboard_noise(rows: Sequence[Mapping[str, Any]], noise: float) -> float:
    """``noise`` if the run has it, else the run's level nearest to it (the lower of two as near)."""
    levels = sorted({float(r["noise"]) for r in rows})
    if not levels or noise in levels:
        return noise
    return min(levels, key=lambda level: (abs(level - noise), level))


def leaderboard(
    rows: Sequence[Mapping[str, Any]],
    aggregate: Sequence[Mapping[str, Any]],
    noise: float = HEADLINE_NOISE,
    run: str = "",
) -> dict[str, Any]:
    """The leaderboard of a comparison (``leaderboard.json``): per task, every policy at ``noise``
    (the default level; the run's nearest level if it has no results there), ranked by its pooled
    difference to the reference.

    ``rows`` are the summary rows (``summary.json`` / ``.csv``: ``policy``, ``task``, ``family``,
    ``noise``, ``cases``, ``success_rate``), ``aggregate`` the aggregate rows (``aggregate.json``);
    ``run`` describes the run (the report's header). The result::

        {"run": ..., "noise": 1.0, "reference": "pcs", "families": [...], "holm_tests": 81,
         "tasks": {"reach": [entry, ...], "hold": [...]}}

    An entry: ``policy``; ``families``: its success per family (the seed mean), only where it
    ran; ``cases`` and ``success``: its mean success over all of them (each case weighs the same);
    and, from its aggregate row at ``noise``, ``compared_families`` (pooled with the reference),
    ``reference_success`` (the reference's on those), ``difference`` [``low``, ``high``] (the 95%
    stratified paired bootstrap interval), ``p_holm`` (Holm over the ``holm_tests`` aggregate rows)
    and ``verdict`` (``ahead`` / ``behind`` / ``no difference detected``); the reference's own
    entry has ``difference`` 0 and ``verdict`` ``"reference"``; a policy without an aggregate row
    has ``difference`` and ``verdict`` ``None``. The order: by ``difference``, highest first, the
    reference at 0 among them; then the policies without one, by ``success``; ties keep the order
    of ``rows``. ``reference`` is ``None`` where ``aggregate`` is empty.
    """
    noise = _leaderboard_noise(rows, noise)
    at = [r for r in rows if float(r["noise"]) == noise]
    families = sorted({str(r["family"]) for r in at}, key=lambda f: FAMILY_ORDER.get(f, len(FAMILY_ORDER)))
    reference = str(aggregate[0]["reference"]) if aggregate else None
    tasks: dict[str, list[dict[str, Any]]] = {}
    for task in [t for t in TASKS if any(r["task"] == t for r in at)]:
        pooled = {r["policy"]: r for r in aggregate if r["task"] == task and float(r["noise"]) == noise}
        entries = []
        for policy in dict.fromkeys(str(r["policy"]) for r in at if r["task"] == task):
            cells = {str(r["family"]): r for r in at if (r["task"], r["policy"]) == (task, policy)}
            cases = sum(int(r["cases"]) for r in cells.values())
            entry: dict[str, Any] = {
                "policy": policy,
                "families": {f: float(cells[f]["success_rate"]) for f in families if f in cells},
                "cases": cases,
                "success": sum(float(r["success_rate"]) * int(r["cases"]) for r in cells.values()) / cases,
                "compared_families": None, "reference_success": None, "difference": None, "low": None,
                "high": None, "p_holm": None, "verdict": None,
            }  # fmt: skip
            mine = pooled.get(policy)
            if mine is not None:
                entry |= {key: mine[key] for key in ("reference_success", "difference", "low", "high", "p_holm")}
                entry |= {"compared_families": list(mine["families"]), "verdict": mine["verdict"]}
            elif policy == reference:
                entry |= {"reference_success": entry["success"], "difference": 0.0, "verdict": REFERENCE}
            entries.append(entry)
        entries.sort(key=lambda e: (0, -e["difference"]) if e["difference"] is not None else (1, -e["success"]))
        tasks[task] = entries
    return {
        "run": run,
        "noise": noise,
        "reference": reference,
        "families": families,
        "holm_tests": len(aggregate),
        "tasks": tasks,
    }


def _entry_name(entry: Mapping[str, Any], families: int) -> str:
    """The policy's name, then `` (k of K families)`` where it was compared on fewer families than the board has."""
    compared = entry["compared_families"]
    fewer = compared is not None and len(compared) < families
    return str(entry["policy"]) + (f" ({len(compared)} of {families} families)" if fewer else "")


def _entry_difference(entry: Mapping[str, Any]) -> str:
    if entry["verdict"] == REFERENCE:
        return "0"
    return "-" if entry["difference"] is None else difference_text(entry)


def leaderboard_table(board: Mapping[str, Any], task: str) -> str:
    """Markdown: the leaderboard of ``task`` (:func:`leaderboard`), a row per policy in its order.

    Columns: policy (`` (k of K families)`` where it was compared with the reference on fewer
    families than the board has); its success per family (``-`` where it did not run); *all*: its
    success over every case it ran; *vs {reference} [95%]*: the pooled difference in percentage
    points with its interval (``0`` for the reference itself); the verdict."""
    entries = board["tasks"].get(task)
    if not entries:
        return f"No results for {task}."
    families = board["families"]
    versus = f"vs {board['reference']} [95%]" if board["reference"] else "vs reference"
    lines = [
        "| policy | " + " | ".join(families) + f" | all | {versus} | verdict |",
        "|---|" + "---|" * (len(families) + 3),
    ]
    for e in entries:
        cells = [f"{points(e['families'][f])}%" if f in e["families"] else "-" for f in families]
        lines.append(
            f"| {_entry_name(e, len(families))} | " + " | ".join(cells)
            + f" | {points(e['success'])}% | {_entry_difference(e)} | {e['verdict'] or '-'} |"
        )  # fmt: skip
    return "\n".join(lines)


README_TOP = 5  # the README's leaderboards: the best ranked policies, and ALWAYS_SHOWN
ALWAYS_SHOWN = ("pcs", "pcs-paper")  # the planner and the paper's method alone


def short_leaderboard_table(
    board: Mapping[str, Any], task: str, top: int = README_TOP, always: Sequence[str] = ALWAYS_SHOWN
) -> str:
    """Markdown for the README: the first ``top`` policies of ``task``'s leaderboard and those of
    ``always`` below them, in the leaderboard's order; columns policy, *success* (over every case
    it ran), *vs {reference} [95%]*, verdict (as in :func:`leaderboard_table`)."""
    entries = board["tasks"].get(task)
    if not entries:
        return f"No results for {task}."
    shown = [e for k, e in enumerate(entries) if k < top or e["policy"] in always]
    families = len(board["families"])
    lines = [f"| policy | success | vs {board['reference']} [95%] | verdict |", "|---|---|---|---|"]
    for e in shown:
        lines.append(
            f"| {_entry_name(e, families)} | {points(e['success'])}% | {_entry_difference(e)} | {e['verdict'] or '-'} |"
        )
    return "\n".join(lines)


def _leaderboard_method(board: Mapping[str, Any]) -> str:
    """The paragraph above the leaderboard tables: what the columns are."""
    reference = board["reference"]
    text = (
        f"Success at noise {board['noise']:g} (the environment's default level) per family, mean over a "
        "learned agent's training seeds; *all*: over every case the policy ran"
    )
    if reference is None:
        return text + ". No verdicts: they compare each policy with pcs, and this run had not both."
    return text + (
        f"; *vs {reference} [95%]*: its success minus {reference}'s on the same cases, in percentage points, "
        "with the 95% paired bootstrap interval stratified by family; the verdict is the exact permutation "
        f"test's, Holm-corrected over all {board['holm_tests']} verdicts of the run: **ahead** / **behind** "
        f"only where the adjusted p < {SIGNIFICANCE:g}, *no difference detected* otherwise (not a tie). "
        f"Ranked by the difference ({reference} itself at 0)."
    )


def leaderboard_markdown(board: Mapping[str, Any], level: int = 2) -> str:
    """Markdown: the explanation of the columns and a leaderboard table per task, each under a
    heading of ``level``."""
    parts = [_leaderboard_method(board), ""]
    for task in board["tasks"]:
        parts += [f"{'#' * level} {task}", "", leaderboard_table(board, task), ""]
    return "\n".join(parts).rstrip("\n")


LEADERBOARD_PAGE_NOTE = (
    "<!-- Generated from results/leaderboard.json by python -m training.comparison.publish; do not edit. -->"
)


def leaderboard_page(board: Mapping[str, Any]) -> str:
    """The docs page ``docs/leaderboard.md`` of a leaderboard (:func:`leaderboard`)."""
    return "\n".join(
        [
            "# Leaderboard",
            "",
            LEADERBOARD_PAGE_NOTE,
            "",
            f"The published comparison ([the full report](results/report.md), [how it is run](comparison.md)): "
            f"{board['run']}."
            if board["run"]
            else "The published comparison ([the full report](results/report.md)).",
            "",
            leaderboard_markdown(board),
            "",
        ]
    )


def terminal_text(board: Mapping[str, Any], report: Path) -> str:
    """What the comparison prints first: the leaderboard, then where the rest is."""
    return "\n".join(
        [
            f"# Leaderboard at noise {board['noise']:g}",
            "",
            leaderboard_markdown(board),
            "",
            f"The rest is in {report}: the verdicts against the reference at every noise level, the suite, "
            "success and paired differences per family and noise level with their intervals, the figures, "
            "per-seed rates and how episodes ended.",
        ]
    )
