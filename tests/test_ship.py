"""``python -m training.ship`` keeps a published policy's seeds one recipe: another run needs a name."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from actuator_env.errors import ConfigError
from training.ship import main as ship
from training.train import Args


def _run(folder: Path, seed: int, timesteps: int) -> Path:
    folder.mkdir(parents=True)
    args = dataclasses.asdict(Args(algo="ppo", timesteps=timesteps, seed=seed))
    (folder / "args.json").write_text(json.dumps(args), encoding="utf-8")
    (folder / "summary.json").write_text(json.dumps({"timesteps": timesteps, "wall_time_s": 1.0}), encoding="utf-8")
    (folder / "model.zip").write_bytes(f"model {seed}".encode())
    np.savez(folder / "evaluations.npz", timesteps=np.array([timesteps]), results=np.zeros((1, 2)),
             successes=np.array([[1, 0]]))  # fmt: skip
    return folder


def _names(agents: Path) -> list[tuple[str, str]]:
    entries = json.loads((agents / "manifest.json").read_text(encoding="utf-8"))["agents"]
    return [(e["name"], e["file"]) for e in entries]


def test_another_recipe_does_not_join_a_shipped_policy_without_a_name(tmp_path: Path) -> None:
    agents = tmp_path / "agents"
    ship([str(_run(tmp_path / "a", 0, 1000)), "--agents", str(agents)])
    ship([str(_run(tmp_path / "b", 1, 1000)), "--agents", str(agents)])  # the same recipe, another seed: joins
    short = _run(tmp_path / "c", 5, 10)
    with pytest.raises(ConfigError, match=r"ppo_s5\.zip would join policy 'ppo' .*--timesteps 1000.*pass --name"):
        ship([str(short), "--agents", str(agents)])
    assert _names(agents) == [("ppo", "ppo_s0.zip"), ("ppo", "ppo_s1.zip")]
    ship([str(short), "--agents", str(agents), "--name", "my-ppo"])
    assert _names(agents)[-1] == ("my-ppo", "my-ppo_reach_s5.zip")


def test_a_shipped_entry_records_the_version_it_was_trained_under(tmp_path: Path) -> None:
    run = _run(tmp_path / "a", 0, 1000)
    args = json.loads((run / "args.json").read_text(encoding="utf-8"))
    (run / "args.json").write_text(json.dumps({**args, "package_version": "0.6.0"}), encoding="utf-8")
    ship([str(run), "--agents", str(tmp_path / "agents")])
    (entry,) = json.loads((tmp_path / "agents" / "manifest.json").read_text(encoding="utf-8"))["agents"]
    assert entry["package_version"] == "0.6.0"
    assert entry["env_id"] == "ActuatorNet-v0"
