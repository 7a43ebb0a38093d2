"""``python -m training.comparison``: the comparison on the built-in suite (:mod:`training.comparison.compare`)."""

from actuator_env.cli import run_cli
from training.comparison.compare import main

if __name__ == "__main__":
    run_cli(main)
