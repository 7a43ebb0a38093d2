"""The tables of the step's declarations: the observation's (:mod:`actuator_env.step.observation`),
the scenario presets (:data:`~actuator_env.scenarios.generators.FAMILY_SPECS`) and the reward terms
(:data:`~actuator_env.step.rewards.REWARD_TERMS`).

A generated block is the lines between ``<!-- generated: <table> -->`` and ``<!-- end generated -->``,
in Markdown (Gymnasium's env cards use Markdown tables too), indented as its opening marker is;
:func:`regenerate` rewrites them. The files that hold blocks, the tables of the registered ids and
the per-env pages are :mod:`actuator_env.envs.reference`'s (``python -m actuator_env.envs.reference``
writes them all, ``--check`` reports the stale ones, as the tests do).
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Callable, Mapping, Sequence

from actuator_env.scenarios.generators import FAMILY_SPECS
from actuator_env.step.observation import BLIND_BLOCKS, SET_COLUMNS, VECTOR_BLOCKS, Block
from actuator_env.step.rewards import REWARD_TERMS, SHAPING, RewardParams

# Width of the generated prose (a docstring's block is indented by up to 8 of the lines' 120).
WIDTH = 100
BLOCK = re.compile(
    r"^(?P<indent>[ \t]*)<!-- generated: (?P<table>[a-z ]+) -->\n(?P<body>.*?)^(?P=indent)<!-- end generated -->$",
    re.MULTILINE | re.DOTALL,
)
# A line that opens or closes a generated block.
BLOCK_MARKER = re.compile(r"^[ \t]*<!-- (generated: [a-z ]+|end generated) -->$")


def rows_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """A Markdown table; raises ``ValueError`` on a cell with a ``|`` (it would split the cell)."""
    for row in rows:
        for cell in row:
            if "|" in cell:
                raise ValueError(f"a table cell may not contain '|': {cell!r}")
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def _blocks_table(blocks: Sequence[Block]) -> list[str]:
    rows = [(f"`{block.name}`", block.size_formula, block.content, block.scale) for block in blocks]
    lines = rows_table(("block", "size", "content", "normalization"), rows)
    apart = [f"`{block.name}`" for block in blocks if block.needs_goal]
    if apart:
        lines += ["", f"The goal-conditioned env passes the goal apart: its observation omits {', '.join(apart)}."]
    return lines


def _set_table() -> list[str]:
    rows = [(str(k), column.element, column.actuator) for k, column in enumerate(SET_COLUMNS)]
    return rows_table(("col", "row 0: the element", "rows 1..n: actuator i"), rows)


def _vector_table() -> list[str]:
    return _blocks_table(VECTOR_BLOCKS)


def _blind_table() -> list[str]:
    return _blocks_table(BLIND_BLOCKS)


def _presets_table() -> list[str]:
    rows = [(f"`{s.name}`", str(s.actuators), str(s.obstacles), s.description) for s in FAMILY_SPECS.values()]
    return rows_table(("preset", "actuators", "obstacles", "scenarios"), rows)


def _wrapped(text: str, bullet: str = "") -> list[str]:
    """``text`` as lines of at most :data:`WIDTH` (a list item's continuation lines indented)."""
    indent = " " * len(bullet)
    lines = textwrap.wrap(
        text, WIDTH, initial_indent=bullet, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False
    )
    for line in lines[1:]:
        if re.match(r"\s*([-*+] |#|\d+[.)] )", line):  # Markdown would start a list or a heading there
            raise ValueError(f"rewrap {text!r}: a wrapped line starts with {line.split()[0]!r}")
    return lines


def _reward_terms_table() -> list[str]:
    defaults = RewardParams()
    rows = [
        (
            f"`{term.name}`",
            f"`{term.field}`",
            f"{getattr(defaults, term.field):g}",
            "shaping" if term.shaping else "task",
        )
        for term in REWARD_TERMS
    ]
    lines = [*rows_table(("term", "weight `w`", "default `w`", "kind"), rows), "", "What a step pays:", ""]
    for term in REWARD_TERMS:
        lines += _wrapped(f"`{term.name}`: {term.pays}.", bullet="- ")
    return [*lines, "", *_wrapped(SHAPING.format(discount=f"{defaults.discount:g}"))]


TABLES: dict[str, Callable[[], list[str]]] = {
    "vector blocks": _vector_table,
    "set columns": _set_table,
    "blind blocks": _blind_table,
    "scenario presets": _presets_table,
    "reward terms": _reward_terms_table,
}


def table(name: str, tables: Mapping[str, Callable[[], list[str]]] = TABLES) -> list[str]:
    """The Markdown lines of the table ``name`` (a key of ``tables``).

    Raises:
        KeyError: an unknown table name, naming the known ones.
    """
    if name not in tables:
        raise KeyError(f"no generated table {name!r}; the tables are {sorted(tables)}")
    return tables[name]()


def regenerate(text: str, tables: Mapping[str, Callable[[], list[str]]] = TABLES) -> str:
    """``text`` with every generated block rewritten from ``tables`` (by default this module's)."""

    def fill(match: re.Match[str]) -> str:
        indent = match["indent"]
        body = "".join(f"{indent}{line}\n" if line else "\n" for line in table(match["table"], tables))
        return f"{indent}<!-- generated: {match['table']} -->\n{body}{indent}<!-- end generated -->"

    return BLOCK.sub(fill, text)
