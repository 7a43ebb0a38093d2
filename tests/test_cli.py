"""Every command-line entry point: a user's error is one line ``error: ...`` and exit status 2; progress
output in a log has no carriage returns; help texts say what each option does."""

from __future__ import annotations

import ast
import importlib
import io
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from actuator_env import cli

ROOT = Path(__file__).resolve().parent.parent
ENTRY_POINTS = (
    "training.train", "training.comparison.compare", "training.imitate", "training.sweep", "training.ship",
    "training.diagnostics.curves", "training.comparison.failures", "training.animate",
    "training.diagnostics.exploration_noise",
    "baselines.evaluate", "baselines.figures", "baselines.conjectures",
    "benchmarks.run", "benchmarks.threads", "benchmarks.profile_step", "benchmarks.roadmap_build",
    "benchmarks.integrator_accuracy", "benchmarks.soak", "benchmarks.env_rates",
)  # fmt: skip


def _user_errors(tmp: Path) -> dict[str, list[str]]:
    """For each entry point, arguments that are a user's mistake (checked before any real work)."""
    inner = tmp / "imitate" / "reach_greedy-levels_s0"
    return {
        "training.train": ["--algo", "ppo", "--her"],
        "training.comparison.compare": ["--agents", str(tmp / "no-agents")],
        "training.imitate": ["--init", str(inner / "model.zip"), "--out", str(tmp / "imitate")],
        "training.sweep": ["--set", "learning_rate"],  # no '=' (or, without the ray extra: Ray missing)
        "training.ship": [str(tmp / "no-run")],
        "training.diagnostics.curves": [str(tmp / "no-run")],
        "training.comparison.failures": ["--policy", "nobody"],
        "training.animate": ["--agent", "nobody"],
        "training.diagnostics.exploration_noise": ["--agent", str(tmp / "no-model.zip")],
        "baselines.evaluate": ["paper", "--noise", "-1", "--episodes", "1"],
        "baselines.figures": ["--out", str(tmp / "file.txt" / "figures")],
    }


def test_every_entry_point_runs_main_through_run_cli() -> None:
    for module in ENTRY_POINTS:
        path = ROOT / (module.replace(".", "/") + ".py")
        tree = ast.parse(path.read_text(encoding="utf-8"))
        guards = [node for node in tree.body if isinstance(node, ast.If) and "__main__" in ast.unparse(node.test)]
        assert guards, f"{module} has no __main__ block"
        assert "run_cli(main)" in ast.unparse(guards[0]), f"{module}'s __main__ block does not call run_cli(main)"


@pytest.mark.parametrize("module", list(_user_errors(Path("/tmp"))))
def test_a_user_error_is_one_line_and_exit_status_2(
    module: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file.txt").write_text("a file where a folder is expected", encoding="utf-8")
    main: Callable[[list[str] | None], object] = importlib.import_module(module).main
    with pytest.raises(SystemExit) as stop:
        cli.run_cli(main, _user_errors(tmp_path)[module])
    assert stop.value.code == cli.USAGE_ERROR
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ")
    assert "Traceback" not in err[0]


def test_a_bug_keeps_its_traceback() -> None:
    def broken(argv: list[str] | None) -> None:
        raise KeyError("a genuine bug")

    with pytest.raises(KeyError):
        cli.run_cli(broken, [])


def test_the_module_prints_the_error_line_without_a_traceback(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "training.diagnostics.curves", str(tmp_path / "nothing")],
        cwd=ROOT, capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert result.returncode == 2
    assert result.stderr.strip() == f"error: {str(tmp_path / 'nothing')!r} is not a run folder (no args.json)"


def test_an_argument_type_error_is_argparse_s_usage_and_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    from baselines import conjectures

    with pytest.raises(SystemExit) as stop:
        cli.run_cli(conjectures.main, ["--radii", "-0.1"])
    assert stop.value.code == 2
    assert "argument --radii: must lie strictly between 0 and 1, got -0.1" in capsys.readouterr().err


def test_progress_in_a_log_is_plain_lines(monkeypatch: pytest.MonkeyPatch) -> None:
    log = io.StringIO()
    monkeypatch.setattr(sys, "stderr", log)
    assert list(cli.progress(range(50), 50, "batches")) == list(range(50))
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    assert len(lines) == cli.PROGRESS_LINES
    assert lines[0].startswith("batches: 5/50 (10%), ")
    assert lines[-1].startswith("batches: 50/50 (100%), ")


def test_compare_writes_no_carriage_return_to_a_log(tmp_path: Path) -> None:
    log = tmp_path / "compare.log"
    with log.open("w", encoding="utf-8") as err:
        result = subprocess.run(
            [sys.executable, "-m", "training.comparison.compare", "--cases", "1", "--families", "paper", "--noise", "0",
             "--policies", "all-off", "--tasks", "reach", "--out", str(tmp_path / "results"), "--jobs", "1"],
            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=err, timeout=600, check=False,
        )  # fmt: skip
    text = log.read_text(encoding="utf-8")
    assert result.returncode == 0, text
    assert "\r" not in text
    assert "batches: " in text


def test_help_strings_say_more_than_the_option_name() -> None:
    from training.imitate import Args as ImitateArgs
    from training.train import Args as TrainArgs

    for args in (TrainArgs, ImitateArgs):
        docs = cli.field_docs(args)
        for name, text in docs.items():
            assert text.replace(" ", "_") != name, f"{args.__module__}: --{name}'s help repeats its name"


def test_a_dataclass_field_without_help_is_refused() -> None:
    from dataclasses import dataclass

    @dataclass
    class Undocumented:
        steps: int = 1

    with pytest.raises(TypeError, match=r"Undocumented\.steps has no help string"):
        cli.dataclass_parser(Undocumented, None)
