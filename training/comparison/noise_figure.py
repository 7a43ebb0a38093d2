"""Success against noise pooled over the families, for chosen policies of the published run.

Usage::

    python -m training.comparison.noise_figure    # figures/success_against_noise.png

Reads the published run's ``docs/results/aggregate.json`` (each policy's success over the cases it
shares with PCS, per task and noise level) and adds the roadmap planner's line from the tables of
``docs/roadmap.md`` (its own test-split run: the mean of its seven families' success, 50 cases
each, the same weighting as the pooled cells), dashed.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

from actuator_env.cli import HelpFormatter, run_cli
from actuator_env.errors import ConfigError
from training.comparison.report.plots import pooled_success

ROOT = Path(__file__).resolve().parent.parent.parent
POLICIES = ("pcs", "mpc", "ppo-set-residual-pcs-log", "distill-mpc", "ppo-set-ft-log", "dagger-agent-squeeze-gate-2")
CELL = re.compile(r"^(\d+)% \[")  # a success cell of docs/roadmap.md: "84% [71%–92%]"


def markdown_pooled(page: Path, policy: str) -> dict[str, list[tuple[float, float]]]:
    """``{task: [(noise, success), ...]}`` of ``policy``'s row in the ``Reach:`` and ``Hold:`` tables of
    ``page`` (columns ``<family>, noise <level>``): per level the mean over the families."""
    lines = page.read_text(encoding="utf-8").splitlines()
    pooled: dict[str, list[tuple[float, float]]] = {}
    for task, title in (("reach", "Reach:"), ("hold", "Hold:")):
        if title not in lines:
            raise ConfigError(f"{page}: no {title!r} table")
        start = lines.index(title) + 2
        header = [c.strip() for c in lines[start].strip("|").split("|")]
        row = next((line for line in lines[start:] if line.startswith(f"| {policy} |")), None)
        if row is None:
            raise ConfigError(f"{page}: no row {policy!r} in the {title!r} table")
        cells = [c.strip() for c in row.strip("|").split("|")]
        by_level: dict[float, list[float]] = {}
        for column, cell in zip(header[1:], cells[1:], strict=True):
            level = float(column.rsplit("noise ", 1)[1])
            match = CELL.match(cell)
            if match is None:
                raise ConfigError(f"{page}: {policy} {column}: not a success cell: {cell!r}")
            by_level.setdefault(level, []).append(int(match.group(1)) / 100)
        pooled[task] = [(level, sum(v) / len(v)) for level, v in sorted(by_level.items())]
    return pooled


def main(argv: list[str] | None = None) -> Path:
    """Write the figure; returns its path."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--results", type=Path, default=ROOT / "docs" / "results", help="a comparison's --out folder")
    parser.add_argument("--policies", nargs="+", default=list(POLICIES), help="policies drawn (pcs: the reference)")
    parser.add_argument("--out", type=Path, default=ROOT / "figures" / "success_against_noise.png", help="figure")
    args = parser.parse_args(argv)
    rows = json.loads((args.results / "aggregate.json").read_text(encoding="utf-8"))
    known = {"pcs", *(r["policy"] for r in rows)}
    unknown = [p for p in args.policies if p not in known]
    if unknown:
        parser.error(f"--policies: {unknown} not in {args.results / 'aggregate.json'} (known: {sorted(known)})")
    extra = {"roadmap (docs/roadmap.md's run)": markdown_pooled(ROOT / "docs" / "roadmap.md", "roadmap")}
    pooled_success(rows, args.policies, args.out, extra)
    print(f"wrote {args.out}")
    return Path(args.out)


if __name__ == "__main__":
    run_cli(main)
