"""The observation's tables, generated from its declaration in :mod:`actuator_env.step.observation`,
and the env card's table of scenario presets, generated from
:data:`~actuator_env.scenarios.generators.FAMILY_SPECS`.

``python -m actuator_env.step.observation_tables`` rewrites every generated block of the files in
``TARGETS`` (the env card, ``ObservationLayout``'s docstring, ``docs/environment.md``) from
``VECTOR_BLOCKS``, ``SET_COLUMNS``, ``BLIND_BLOCKS`` and ``FAMILY_SPECS``; ``--check`` only reports the stale ones
(exit 1), as the tests do. A block is the lines between ``<!-- generated: <table> -->`` and
``<!-- end generated -->``, in Markdown (Gymnasium's env cards use Markdown tables too), indented
as its opening marker is.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable, Sequence
from pathlib import Path

from actuator_env.scenarios.generators import FAMILY_SPECS
from actuator_env.step.observation import BLIND_BLOCKS, SET_COLUMNS, VECTOR_BLOCKS, Block

# Files with generated blocks, relative to the repository's root (a source checkout).
TARGETS = ("actuator_env/step/observation.py", "actuator_env/envs/single.py", "docs/environment.md")
ROOT = Path(__file__).resolve().parents[2]
_BLOCK = re.compile(
    r"^(?P<indent>[ \t]*)<!-- generated: (?P<table>[a-z ]+) -->\n(?P<body>.*?)^(?P=indent)<!-- end generated -->$",
    re.MULTILINE | re.DOTALL,
)


def _rows(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def _blocks_table(blocks: Sequence[Block]) -> list[str]:
    rows = [(f"`{block.name}`", block.size_formula, block.content, block.scale) for block in blocks]
    lines = _rows(("block", "size", "content", "normalization"), rows)
    apart = [f"`{block.name}`" for block in blocks if block.needs_goal]
    if apart:
        lines += ["", f"The goal-conditioned env passes the goal apart: its observation omits {', '.join(apart)}."]
    return lines


def _set_table() -> list[str]:
    rows = [(str(k), column.element, column.actuator) for k, column in enumerate(SET_COLUMNS)]
    return _rows(("col", "row 0: the element", "rows 1..n: actuator i"), rows)


def _vector_table() -> list[str]:
    return _blocks_table(VECTOR_BLOCKS)


def _blind_table() -> list[str]:
    return _blocks_table(BLIND_BLOCKS)


def _presets_table() -> list[str]:
    rows = [(f"`{s.name}`", str(s.actuators), str(s.obstacles), s.description) for s in FAMILY_SPECS.values()]
    return _rows(("preset", "actuators", "obstacles", "scenarios"), rows)


TABLES: dict[str, Callable[[], list[str]]] = {
    "vector blocks": _vector_table,
    "set columns": _set_table,
    "blind blocks": _blind_table,
    "scenario presets": _presets_table,
}


def table(name: str) -> list[str]:
    """The Markdown lines of the table ``name`` (a key of ``TABLES``).

    Raises:
        KeyError: an unknown table name, naming the known ones.
    """
    if name not in TABLES:
        raise KeyError(f"no generated table {name!r}; the tables are {sorted(TABLES)}")
    return TABLES[name]()


def regenerate(text: str) -> str:
    """``text`` with every generated block rewritten from the declaration."""

    def fill(match: re.Match[str]) -> str:
        indent = match["indent"]
        body = "".join(f"{indent}{line}\n" if line else "\n" for line in table(match["table"]))
        return f"{indent}<!-- generated: {match['table']} -->\n{body}{indent}<!-- end generated -->"

    return _BLOCK.sub(fill, text)


def stale_files(root: Path = ROOT, write: bool = False) -> list[str]:
    """The files of ``TARGETS`` under ``root`` whose generated blocks differ from the declaration
    (rewritten when ``write``)."""
    stale = []
    for name in TARGETS:
        path = root / name
        text = path.read_text(encoding="utf-8")
        fresh = regenerate(text)
        if fresh != text:
            stale.append(name)
            if write:
                path.write_text(fresh, encoding="utf-8")
    return stale


def main(argv: Sequence[str] | None = None) -> int:
    """Rewrite (or with ``--check`` report) the generated tables; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m actuator_env.step.observation_tables", description=__doc__)
    parser.add_argument("--check", action="store_true", help="report stale files and exit 1 instead of writing")
    parser.add_argument("--root", type=Path, default=ROOT, help="the repository's root (default: this checkout)")
    args = parser.parse_args(argv)
    stale = stale_files(args.root, write=not args.check)
    for name in stale:
        print(f"{name}: {'stale' if args.check else 'rewritten'}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
