"""``actuatornet COMMAND ...``: every command reaches its module's own parser; ``--help`` lists them."""

from __future__ import annotations

import importlib

import pytest

from training import console


@pytest.mark.parametrize("name", list(console.COMMANDS))
def test_every_command_shows_its_modules_own_help(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        console.main([name, "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    module = importlib.import_module(console.COMMANDS[name].module)
    assert out.startswith("usage: "), out[:200]
    assert module.__doc__ is not None
    assert module.__doc__.splitlines()[0].strip()[:40] in out  # its description: the module's docstring


def test_a_commands_usage_line_names_the_console_script(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        console.main(["ship", "--help"])
    assert capsys.readouterr().out.startswith("usage: actuatornet ship ")


def test_the_arguments_after_the_command_reach_its_main(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        console.main(["compare", "--noise", "-1"])
    assert stop.value.code == 2
    assert "a noise level must be a finite number >= 0, got -1" in capsys.readouterr().err


def test_the_help_lists_every_command_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        console.main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    for name, command in console.COMMANDS.items():
        assert any(line.split() == [name, *command.summary.split()] for line in out.splitlines()), name


@pytest.mark.parametrize(("words", "message"), [([], "required: COMMAND"), (["fly"], "invalid choice: 'fly'")])
def test_a_missing_or_unknown_command_is_a_usage_error(
    words: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as stop:
        console.main(words)
    assert stop.value.code == 2
    assert message in capsys.readouterr().err
