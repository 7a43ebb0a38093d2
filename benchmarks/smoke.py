"""The ``--quick`` option the benchmark scripts share: a smoke run of a few seconds.

A quick run goes through the same code and prints the same lines as a full run, with tiny loops; its
figures measure nothing (too few steps to time, compilation and cache loads included) and only show
that the script runs (``tests/test_benchmarks.py`` runs every script this way). Not a script itself.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

QUICK_HELP = "a smoke run of a few seconds: tiny loops through the same code, the same output (figures meaningless)"


def parse_args(
    parser: argparse.ArgumentParser, argv: Sequence[str] | None, **quick_defaults: object
) -> argparse.Namespace:
    """Add ``--quick`` to ``parser`` and parse ``argv``: with ``--quick``, every option named in
    ``quick_defaults`` (by its ``dest``) takes that value unless ``argv`` gives it."""
    if quick_defaults:
        shown = ", ".join(f"--{name.replace('_', '-')} {_shown(value)}" for name, value in quick_defaults.items())
        help_text = f"{QUICK_HELP}; sets {shown} unless given"
    else:
        help_text = QUICK_HELP
    parser.add_argument("--quick", action="store_true", help=help_text)
    args = parser.parse_args(argv)
    if args.quick and quick_defaults:
        # Attributes already on the namespace are not overwritten by the parser's defaults, only by
        # options given in argv: the quick values act as defaults.
        args = parser.parse_args(argv, argparse.Namespace(**quick_defaults))
    return args


def _shown(value: object) -> str:
    """``value`` as it would be typed on the command line."""
    if isinstance(value, tuple | list):
        return " ".join(str(v) for v in value)
    return str(value)
