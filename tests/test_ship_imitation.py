"""What ``training.ship`` writes for an imitation run: a command a shell gives back as the run's
arguments, the actuator count of the layouts it drew, and names the comparison can tell apart."""

from __future__ import annotations

import json
import shlex
import shutil
from dataclasses import asdict
from pathlib import Path

import pytest

from actuator_env.errors import ConfigError
from training.imitate import parse_args, run_name
from training.imitation.args import Args
from training.ship import entry, main


def _run(folder: Path, args: Args) -> Path:
    """A finished imitation run folder of ``args`` (its model a shipped agent's file)."""
    run = folder / run_name(args)
    run.mkdir(parents=True)
    record = {**asdict(args), "recipe": "imitation", "package_version": "1.0.0"}
    (run / "args.json").write_text(json.dumps(record))
    (run / "summary.json").write_text(json.dumps({"best_phase": "init", "validation_success": 0.5, "wall_time_s": 1.0}))
    shutil.copyfile("agents/distill-mpc_reach_s0.zip", run / "model.zip")
    return run


def test_the_shipped_command_gives_back_the_runs_arguments_through_a_shell(tmp_path: Path) -> None:
    args = Args(teacher="mpc", teacher_settings='{"draws": 16, "shield_reach": false}', scenario="random+paper-random")
    shipped = entry(_run(tmp_path, args), "mine")
    words = shlex.split(shipped["command"])
    assert words[:3] == ["python", "-m", "training.imitate"]
    assert parse_args(words[3:]) == args


@pytest.mark.parametrize(("scenario", "actuators"), [("random", 8), ("random-12", 12), ("random+paper-random", 8)])
def test_the_manifest_records_the_actuators_of_the_layouts_the_run_drew(
    tmp_path: Path, scenario: str, actuators: int
) -> None:
    shipped = entry(_run(tmp_path, Args(scenario=scenario)), "mine")
    assert (shipped["scenario"], shipped["num_actuators"]) == (scenario, actuators)


def test_a_run_on_another_family_has_a_folder_of_its_own() -> None:
    assert run_name(Args()) == "reach_greedy-levels_s0"
    assert run_name(Args(scenario="random+paper-random", seed=2)) == "reach_greedy-levels_random+paper-random_s2"


def test_a_scripted_policys_name_is_refused_and_a_shipped_ones_noted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _run(tmp_path / "runs", Args())
    with pytest.raises(ConfigError, match=r"\['pcs'\] also name scripted policies"):
        main(["--agents", str(tmp_path / "mine"), "--name", "pcs", str(run)])
    assert not (tmp_path / "mine").exists()
    main(["--agents", str(tmp_path / "mine"), "--name", "distill-mpc", str(run)])
    assert "note: ['distill-mpc'] also name agents shipped in" in capsys.readouterr().err
    assert (tmp_path / "mine" / "distill-mpc_reach_s0.zip").exists()


def test_the_held_out_table_scores_files_on_the_same_layouts_past_the_validation_ones(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from training.diagnostics.held_out import held_out_successes
    from training.diagnostics.held_out import main as held_out

    file = "agents/distill-mpc_reach_s0.zip"
    held_out(["--cases", "2", "--noise", "1", file, file])  # the first file: the reference
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "reach, random validation layouts 64-65, 2 per level"
    assert lines[3].startswith(f"| {file} | ")
    assert lines[3].endswith(" | +0.0 |")
    assert held_out_successes(file, "reach", [1.0, 2.0], 2).shape == (2, 2)
    with pytest.raises(SystemExit):
        held_out(["--skip", "-1", file])
