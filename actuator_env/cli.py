"""What the project's command-line tools share: one help style (the module's docstring kept as
written, and every option's default shown)."""

from __future__ import annotations

import argparse


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` keeps the description's layout and lists each option's default."""
