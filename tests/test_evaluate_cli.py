"""``python -m baselines.evaluate``: the PCS measurement command, on a handful of episodes."""

from __future__ import annotations

import pytest

from baselines import evaluate


def test_paper_hold_runs_closed_loop_only_and_holds_noise_free(capsys: pytest.CaptureFixture[str]) -> None:
    evaluate.main(["paper", "--episodes", "2", "--task", "hold", "--noise", "0"])
    out = capsys.readouterr().out
    assert "hold task, noise level 0.0, 2 episodes" in out
    assert "closed loop: success 2/2" in out
    assert "open loop" not in out


def test_hold_on_random_layouts_is_refused_with_the_reason(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        evaluate.main(["random", "--task", "hold"])
    assert "--task hold runs on the paper preset only" in capsys.readouterr().err
