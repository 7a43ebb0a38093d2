"""The per-cell tables of the report: success per family (:func:`task_table`) and the paired
difference to PCS (:func:`paired_table`), in points, signed (:func:`signed_points`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from training.comparison.analysis import NO_DIFFERENCE
from training.comparison.suite import FAMILY_ORDER


def _columns(mine: Sequence[dict[str, Any]], noise: float | None) -> list[tuple[str, float]]:
    """The (family, noise) columns of a table: every family x noise, or the families at ``noise``."""
    keys = {(r["family"], r["noise"]) for r in mine if noise is None or r["noise"] == noise}
    return sorted(keys, key=lambda c: (FAMILY_ORDER.get(c[0], len(FAMILY_ORDER)), c[1]))


def _matrix(
    rows: Sequence[dict[str, Any]], task: str, cell: Callable[[dict[str, Any] | None], str], noise: float | None
) -> str:
    """Markdown: one line per policy, one column per family (at ``noise``; every family x noise for
    ``None``) of ``task``, ``cell(row)`` in each."""
    mine = [r for r in rows if r["task"] == task and (noise is None or r["noise"] == noise)]
    columns = _columns(mine, noise)
    cells = {(r["policy"], r["family"], r["noise"]): r for r in mine}
    names = [family if noise is not None else f"{family}, noise {level:g}" for family, level in columns]
    lines = ["| policy | " + " | ".join(names) + " |", "|---|" + "---|" * len(columns)]
    for policy in dict.fromkeys(r["policy"] for r in mine):
        lines.append(f"| {policy} | " + " | ".join(cell(cells.get((policy, f, n))) for f, n in columns) + " |")
    return "\n".join(lines)


def points(value: float) -> int:
    """A fraction in percentage points, rounded to the nearest integer (Python's ``round``: half to even)."""
    return round(100 * value)


ZERO = 1e-9  # a signed value within this of 0 is 0 (a mean difference's rounding error), not a negative


def signed_points(value: float) -> str:
    """A signed fraction in percentage points: ``+12``, ``-3``, and ``-0`` for a negative value that
    rounds to 0 (``-0.003``), so that an interval ``[-7, -0]`` lies below zero as its value does;
    ``+0`` for 0 itself and for a positive value that rounds to 0."""
    rounded = points(value)
    return "-0" if rounded == 0 and value < -ZERO else f"{rounded:+d}"


def difference_text(row: Mapping[str, Any]) -> str:
    """``+12 [+4, +20]``: a row's difference and interval in signed percentage points (:func:`signed_points`)."""
    return f"{signed_points(row['difference'])} [{signed_points(row['low'])}, {signed_points(row['high'])}]"


def _paired_cell(row: dict[str, Any] | None) -> str:
    if row is None:
        return "-"
    return difference_text(row) + (f" **{row['verdict']}**" if row["verdict"] != NO_DIFFERENCE else "")


def paired_table(rows: Sequence[dict[str, Any]], task: str, noise: float | None = None) -> str:
    """Markdown: each policy's paired difference to the reference (rows) per family (columns) at
    ``noise`` (``None``: every family x noise): ``+12 [+4, +20] **ahead**``, in success percentage
    points, the verdict shown where it is not "no difference detected"."""
    return _matrix(rows, task, _paired_cell, noise)


def _cell(row: dict[str, Any] | None) -> str:
    if row is None:
        return "-"
    text = f"{points(row['success_rate'])}% [{points(row['case_ci_low'])}-{points(row['case_ci_high'])}]"
    if row["seeds"] > 1:
        text += f" ({points(row['seed_ci_low'])}-{points(row['seed_ci_high'])})"
    if row["errors"]:
        text += f" ({row['errors']} crashed)"
    return text


def task_table(rows: Sequence[dict[str, Any]], task: str, noise: float | None = None) -> str:
    """Markdown: success per policy (rows) and family (columns) at ``noise`` for ``task`` (``None``:
    a column per family x noise).

    Cells: ``86% [75-93]``, mean success [its 95% Wilson interval over the cases], then for several
    seeds ``(79-84)``, the seed-level 95% interval (stratified bootstrap), all in percent.
    """
    return _matrix(rows, task, _cell, noise)
