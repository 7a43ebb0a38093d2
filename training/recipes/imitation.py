"""Imitation: a set policy taught by DAgger from a scripted (or learned) teacher, then optionally
fine-tuned by PPO; trained by :mod:`training.imitate`, not :mod:`training.train`."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from training.recipes.base import Recipe, Record


class Imitation(Recipe):
    """DAgger students: named by their teacher, observation and head."""

    name: ClassVar[str] = "imitation"
    trained_by: ClassVar[str] = "training.imitate"
    how_to_select: ClassVar[str] = "run python -m training.imitate"
    default_names: ClassVar[dict[tuple[Any, ...], str]] = {
        ("set", "greedy-levels", False): "dagger",
        ("set", "greedy", False): "dagger-greedy",
        ("set", "pcs", False): "dagger-pcs",
        ("set", "pcs+greedy", False): "dagger-pcs-greedy",
        ("set", "greedy-squeeze", False): "dagger-greedy-squeeze",
        ("set-squeeze", "agent+squeeze", False): "dagger-agent-squeeze",
        ("set-squeeze", "agent+squeeze", True): "dagger-agent-squeeze-gate",
    }

    def selected(self, record: Record) -> bool:
        """A run of :mod:`training.imitate` (its arguments name a teacher)."""
        return "teacher" in record

    param_types: ClassVar[dict[str, tuple[type, ...]]] = {
        "teacher": (str,), "teacher_agent": (str,), "squeeze_gate": (bool,),
    }  # fmt: skip

    def params(self, record: Record) -> dict[str, Any]:
        """The teacher (and the agent it squeezes), and whether the head has a squeeze gate."""
        return {
            "teacher": record["teacher"],
            "teacher_agent": record.get("teacher_agent", ""),
            "squeeze_gate": bool(record.get("squeeze_gate", False)),
        }

    def name_key(self, entry: Record) -> tuple[Any, ...]:
        """The observation, the teacher and the gate (a network of its own: GatedSqueezeHead)."""
        params = entry.get("recipe_params", {})
        return (entry.get("observation", "set"), params.get("teacher"), bool(params.get("squeeze_gate", False)))

    def curve(self, run: Path, record: Record) -> tuple[str, tuple[Any, Any]]:
        """Validation success against the environment steps taken: the labelled DAgger steps, then PPO's."""
        with (run / "progress.csv").open(encoding="utf-8") as f:
            rows = [r for r in csv.DictReader(f) if r["phase"] in ("dagger", "ppo")]
        labelled = [int(r["samples"]) for r in rows if r["phase"] == "dagger"] or [0]
        steps = [int(r["samples"]) if r["phase"] == "dagger" else labelled[-1] + int(r["step"]) for r in rows]
        successes = np.array([float(r["validation_success"]) for r in rows])
        return f"dagger ({record['task']})", (np.array(steps), successes)


RECIPE = Imitation()
