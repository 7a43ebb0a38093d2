"""The episode animation: one GIF frame per drawn step, the field of that step's amplitudes."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from actuator_env import paper_scenario
from actuator_env.render.animation import animate_episode


def test_the_gif_has_a_frame_per_drawn_step(tmp_path: Path) -> None:
    from PIL import Image

    scenario = paper_scenario()
    steps = 7
    positions = np.linspace(scenario.start, scenario.goal, steps + 1)
    amplitudes = [np.eye(8)[t % 8] for t in range(steps)]  # one actuator on per step
    path = animate_episode(tmp_path / "e.gif", scenario, positions, amplitudes, 13_500.0, "test", every=2)
    with Image.open(path) as gif:
        assert gif.n_frames == 4  # steps 0, 2, 4, 6
        first = np.asarray(gif.convert("RGB"))
        gif.seek(1)
        second = np.asarray(gif.convert("RGB"))
    assert not np.array_equal(first, second)  # another actuator's field, the trail grown


def test_an_agent_gif_from_the_manifest_has_a_frame_per_drawn_step(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from PIL import Image

    from training import animate

    out = tmp_path / "agent.gif"
    animate.main(["--scenario", "random", "--every", "5", "--out", str(out)])
    steps = int(re.search(r"after (\d+) steps\)", capsys.readouterr().out).group(1))  # type: ignore[union-attr]
    with Image.open(out) as gif:
        assert gif.n_frames == math.ceil(steps / 5)
