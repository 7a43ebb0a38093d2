"""Packaging: the wheel carries its data files, and the envs need neither pygame nor matplotlib."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = 600  # [s] for a wheel build with build isolation


def _run(command: list[str], cwd: Path, **kwargs: object) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT, check=False, **kwargs)  # type: ignore[call-overload]
    assert done.returncode == 0, f"{command}: {done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    return done  # type: ignore[no-any-return]


def test_envs_import_and_step_without_pygame_and_matplotlib(tmp_path: Path) -> None:
    script = textwrap.dedent(
        """
        import sys
        sys.modules["pygame"] = None  # an import of either now fails
        sys.modules["matplotlib"] = None
        import gymnasium as gym
        import actuator_env
        env = gym.make("ActuatorNetHold-v0", scenario="random")
        env.reset(seed=0)
        env.step(env.action_space.sample())
        vec = gym.make_vec("ActuatorNetGoal-v0", num_envs=3)
        vec.reset(seed=0)
        vec.step(vec.action_space.sample())
        print("ok")
        """
    )
    done = _run([sys.executable, "-c", script], cwd=tmp_path)
    assert done.stdout.strip() == "ok"


def _tracked_copy(source: Path) -> Path:
    """A copy of the checkout's tracked files in ``source``: setuptools' build/ folder never lands in the checkout."""
    tracked = _run(["git", "ls-files"], cwd=ROOT).stdout.split()
    for name in tracked:
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, source / name, follow_symlinks=False)  # docs/ links figures/ and the changelog
    return source


def _outside_env() -> dict[str, str]:
    """This environment without PYTHONPATH: the checkout is on no path of the fresh venv."""
    return {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}


@pytest.mark.integration
def test_the_wheel_installs_outside_the_checkout_with_its_data_files(tmp_path: Path) -> None:
    source = _tracked_copy(tmp_path / "source")
    _run([sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp_path / "dist"), str(source)], cwd=tmp_path)
    wheel = next((tmp_path / "dist").glob("actuatornet-*.whl"))
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], cwd=tmp_path)
    python = venv / "bin" / "python"
    _run([str(python), "-m", "pip", "install", "--quiet", "--no-deps", str(wheel)], cwd=tmp_path)
    # The dependencies (numpy, SB3, torch, ...) come from this test's environment, appended after the
    # fresh venv's own site-packages; the checkout itself is never on the path.
    site = Path(sysconfig.get_paths()["purelib"])
    fresh_site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                           cwd=tmp_path).stdout.strip())  # fmt: skip
    (fresh_site / "dependencies.pth").write_text(f"{site}\n", encoding="utf-8")
    env = _outside_env()
    check = textwrap.dedent(
        """
        import pathlib, gymnasium as gym, actuator_env, training
        assert "site-packages" in actuator_env.__file__, actuator_env.__file__
        here = pathlib.Path(training.__file__).parent
        assert (here / "hyperparams.yml").is_file() and (here / "rlzoo" / "ppo.yml").is_file()
        env = gym.make("ActuatorNet-v0"); env.reset(seed=0); env.step(env.action_space.sample())
        print(actuator_env.__file__)
        """
    )
    done = _run([str(python), "-c", check], cwd=tmp_path, env=env)
    assert str(ROOT) not in done.stdout
    helped = _run([str(python), "-m", "training.train", "--help"], cwd=tmp_path, env=env)
    assert "--algo {ppo,sac,td3}" in helped.stdout


@pytest.mark.integration
def test_pip_install_of_the_project_and_its_train_extra_in_a_fresh_venv(tmp_path: Path) -> None:
    """The README's ``pip install .`` and ``pip install ".[train]"``, run in a copy of the checkout with
    a fresh venv's pip. Nothing is downloaded: the venv sees this environment's packages through a
    .pth and pip runs with ``--no-index``, so each requirement of the project and of the extra must be
    found there at a version it allows (a missing or out-of-range one fails the install), and the
    build uses this environment's setuptools (``--no-build-isolation``)."""
    source = _tracked_copy(tmp_path / "source")
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp_path)  # pip: this environment's
    python = venv / "bin" / "python"
    fresh_site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                           cwd=tmp_path).stdout.strip())  # fmt: skip
    (fresh_site / "dependencies.pth").write_text(f"{sysconfig.get_paths()['purelib']}\n", encoding="utf-8")
    env = _outside_env()
    pip = [str(python), "-m", "pip", "install", "--no-index", "--no-build-isolation"]
    _run([*pip, "."], cwd=source, env=env)
    check = (
        "import gymnasium as gym, actuator_env; gym.make('ActuatorNet-v0').reset(seed=0); print(actuator_env.__file__)"
    )
    done = _run([str(python), "-c", check], cwd=tmp_path, env=env)
    assert done.stdout.startswith(str(fresh_site)), done.stdout
    helped = _run([str(venv / "bin" / "actuatornet"), "--help"], cwd=tmp_path, env=env)  # the console script
    listed = {line.split()[0] for line in helped.stdout.splitlines() if line.startswith("    ")}
    assert listed == {"train", "compare", "imitate", "ship", "datasets", "animate"}, helped.stdout
    extra = _run([*pip, ".[train]"], cwd=source, env=env)
    assert "Requirement already satisfied: stable-baselines3" in extra.stdout
    trained = _run([str(venv / "bin" / "actuatornet"), "train", "--help"], cwd=tmp_path, env=env)
    assert trained.stdout.startswith("usage: actuatornet train ")
    assert "--algo {ppo,sac,td3}" in trained.stdout


@pytest.mark.integration
def test_the_first_use_compile_is_announced_once_and_not_when_cached(tmp_path: Path) -> None:
    script = "import gymnasium as gym, actuator_env; e = gym.make('ActuatorNet-v0'); e.reset(seed=0); e.step(e.action_space.sample())"  # noqa: E501
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}  # an empty cache: everything compiles
    first = _run([sys.executable, "-c", script], cwd=ROOT, env=env)
    assert first.stderr.count("compiling ActuatorNet's transition") == 1, first.stderr
    second = _run([sys.executable, "-c", script], cwd=ROOT, env=env)
    assert "compiling" not in second.stderr, second.stderr
