"""Training script and comparison harness: smoke runs, save/load, metrics against a hand-run episode."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO

import training.train
from actuator_env import ConfigError, paper_scenario
from actuator_env.control.interface import EnvView
from actuator_env.step.observation import ObservationKind
from baselines.pcs import PCSPolicy
from training.agents.model_files import ALGORITHMS
from training.agents.policies import ModelPolicy, make_policy
from training.comparison.analysis import summarize
from training.comparison.evaluation import Episode, run_cases, run_episode
from training.comparison.report.tables import task_table
from training.comparison.suite import FAMILIES, Case
from training.rl.config import Algo, Hyperparams, load_hyperparams
from training.rl.validation import validation_episodes, validation_scenarios
from training.train import Args, parse_args, train


@pytest.mark.integration
@pytest.mark.parametrize(
    ("algo", "her", "observation"),
    [("ppo", False, "vector"), ("sac", False, "vector"), ("td3", False, "vector"), ("sac", True, "vector"),
     ("ppo", False, "set"), ("sac", False, "set")],
)  # fmt: skip
def test_smoke_training_then_save_load_gives_identical_actions(
    algo: str, her: bool, observation: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # HER can only sample once an episode (400 steps: the goal env does not end on collisions) is over.
    steps = "600" if her else "300"
    envs = "2" if algo == "ppo" else "1"  # PPO: one full 256-sample mini-batch per rollout
    argv = ["--algo", algo, "--timesteps", steps, "--n-envs", envs, "--out", str(tmp_path), "--run-name", "run",
            "--eval-freq", steps, "--eval-episodes", "1", "--no-progress"]  # fmt: skip
    if her:
        argv.append("--her")
    argv += ["--observation", observation]
    args = parse_args(argv)
    if algo != "ppo":  # keep the smoke run short: learning starts before the run ends
        learning_starts = 450 if her else 100

        def small(algo_: Algo, family: str, path: Path, observation: ObservationKind) -> Hyperparams:
            hp = load_hyperparams(algo_, family, path, observation)
            return dataclasses.replace(hp, learning_starts=learning_starts, batch_size=32, buffer_size=1000)

        monkeypatch.setattr(training.train, "load_hyperparams", small)
    run_dir = train(args)
    model_file = run_dir / "model.zip"
    assert model_file.exists()
    assert json.loads((run_dir / "summary.json").read_text())["timesteps"] >= 300
    evaluations = np.load(run_dir / "evaluations.npz")
    assert "successes" in evaluations  # the periodic evaluation logged success rates

    env = gym.make("ActuatorNetGoal-v0") if her else gym.make("ActuatorNet-v0", observation=observation)
    obs, _ = env.reset(seed=1)
    model = ALGORITHMS[algo].load(model_file, env=env, device="cpu")
    if observation == "set":
        from training.networks.set_policy import SetActorCriticPolicy, SetSACPolicy

        assert isinstance(model.policy, SetActorCriticPolicy | SetSACPolicy)
    again = ALGORITHMS[algo].load(model_file, env=env if her else None, device="cpu")  # HER needs the env
    first, _ = model.predict(obs, deterministic=True)
    second, _ = again.predict(obs, deterministic=True)
    np.testing.assert_array_equal(first, second)
    assert first.shape == env.action_space.shape


def test_hyperparameters_load_into_typed_dataclasses() -> None:
    hp = load_hyperparams("ppo", "paper-random")
    assert isinstance(hp.net_arch, tuple)
    kwargs = hp.algorithm_kwargs()
    assert kwargs["policy_kwargs"]["net_arch"] == list(hp.net_arch)
    assert kwargs["policy_kwargs"].get("log_std_init") == hp.log_std_init
    assert "buffer_size" not in kwargs  # off-policy fields stay out of PPO
    assert "rewards" not in kwargs  # an environment argument, not an algorithm one


def test_hyperparameter_file_errors_name_the_entry(tmp_path: Path) -> None:
    bad = tmp_path / "hp.yml"
    bad.write_text("version: 1\nppo:\n  default:\n    rewards: {progres_weight: 1.0}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"ppo\.default\.rewards: unknown key\(s\) \['progres_weight'\]"):
        load_hyperparams("ppo", "paper", bad)
    bad.write_text("version: 1\nppo:\n  default:\n    n_step: 128\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"ppo\.default: unknown key\(s\) \['n_step'\]"):
        load_hyperparams("ppo", "paper", bad)
    bad.write_text("version: 2\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="expected 'version: 1', got 2"):
        load_hyperparams("ppo", "paper", bad)


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ConfigError, match="--her needs an off-policy algorithm"):
        parse_args(["--algo", "ppo", "--her"])


def _case(family: str = "paper", index: int = 0, seed: int = 5, task: str = "reach", **changes: Any) -> Case:
    scenario = paper_scenario().replace(**changes) if changes else paper_scenario()
    return Case(family, task, index, scenario, seed, goal_rate=0.0)  # type: ignore[arg-type]


def test_harness_metrics_match_a_hand_run_episode() -> None:
    case = _case()
    episode = run_episode("pcs", lambda env: make_policy("pcs", env), case, noise=1.0)
    # The same episode by hand.
    env = gym.make("ActuatorNet-v0", scenario=case.scenario, noise=1.0, max_steps=400)
    policy = PCSPolicy(env)
    obs, _ = env.reset(seed=5)
    positions = [env.unwrapped.position]  # type: ignore[attr-defined]
    energy, done = 0.0, False
    info: dict[str, Any] = {}
    while not done:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        energy += float(np.abs(info["amplitudes"]).sum()) * 5.0
        positions.append(env.unwrapped.position)  # type: ignore[attr-defined]
        done = terminated or truncated
    track = np.array(positions)
    assert episode.success == info["is_success"]
    assert episode.steps == len(positions) - 1
    assert episode.energy == pytest.approx(energy)
    assert episode.path_length == pytest.approx(np.linalg.norm(np.diff(track, axis=0), axis=1).sum())
    assert episode.final_distance == pytest.approx(info["distance"])


def test_a_batch_of_cases_gives_each_case_its_single_env_episode() -> None:
    cases = [_case(index=k, seed=10 + k, start=np.array([15.0 + 2 * k, 85.0])) for k in range(3)]
    batch = run_cases("greedy", lambda env: make_policy("greedy", env), cases, noise=1.0)
    for case, episode in zip(cases, batch, strict=True):
        single = run_episode("greedy", lambda env: make_policy("greedy", env), case, noise=1.0)
        assert episode == single


def test_summary_counts_seeds_as_the_unit_and_the_table_shows_both_intervals() -> None:
    base = dataclasses.asdict(Episode.crashed("ppo", "s0", _case(), 1.0, RuntimeError("x")))
    base.update(error="", ending="success")
    episodes = [
        Episode(**{**base, "variant": f"s{seed}", "index": index, "success": (seed + index) % 3 != 0})
        for seed in range(3)
        for index in range(4)
    ]
    (row,) = summarize(episodes)
    assert row["seeds"] == 3
    assert row["cases"] == 4
    assert row["per_seed"] == [0.5, 0.75, 0.75]
    assert row["success_rate"] == pytest.approx(2 / 3)
    assert row["seed_ci_low"] <= row["success_rate"] <= row["seed_ci_high"]
    table = task_table([row], "reach").splitlines()
    assert table[0] == "| policy | paper, noise 1 |"
    assert table[2].startswith("| ppo | 67% [")
    assert table[2].count("(") == 1  # the seed-level interval, for a policy with several seeds


def _ignore_sigint() -> None:
    """Child set-up: SIGINT ignored, as a job started with ``nohup`` or ``cmd &`` in a script inherits."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _children(pid: int) -> list[int]:
    listed = subprocess.run(["ps", "--ppid", str(pid), "-o", "pid="], capture_output=True, text=True, check=False)
    return [int(p) for p in listed.stdout.split()]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return (
        subprocess.run(["ps", "-p", str(pid), "-o", "stat="], capture_output=True, text=True).stdout.strip()[:1] != "Z"
    )


@pytest.mark.integration
def test_a_stopped_comparison_ends_its_workers_and_says_so(tmp_path: Path) -> None:
    command = [sys.executable, "-m", "training.comparison", "--quick", "--jobs", "2", "--out", str(tmp_path)]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_ignore_sigint
    )
    try:
        deadline = time.monotonic() + 180
        while len(_children(process.pid)) < 2:  # the pool's workers are up
            assert process.poll() is None, process.communicate()[1][-2000:]
            assert time.monotonic() < deadline, "no worker processes within 180 s"
            time.sleep(0.2)
        workers = _children(process.pid)
        time.sleep(2.0)
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 128 + signal.SIGTERM, err[-2000:]
    assert err.strip().splitlines()[-1] == "stopped by SIGTERM"
    deadline = time.monotonic() + 30
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in workers if _alive(pid)], "worker processes outlived the comparison"


@pytest.mark.integration
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_a_stop_signal_saves_a_checkpoint_and_resuming_continues_its_step_counter(
    tmp_path: Path, stop: signal.Signals
) -> None:
    command = [sys.executable, "-m", "training.train", "--algo", "ppo", "--timesteps", "1000000", "--n-envs", "4",
               "--checkpoint-freq", "1024", "--eval-freq", "1000000", "--no-progress", "--out", str(tmp_path),
               "--run-name", "run"]  # fmt: skip
    checkpoints = tmp_path / "run" / "checkpoints"
    # The child ignores SIGINT from birth: training must still stop on it (and on SIGTERM).
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_ignore_sigint
    )
    try:
        deadline = time.monotonic() + 180
        while not list(checkpoints.glob("model_*_steps.zip")):
            assert process.poll() is None, process.communicate()[1][-2000:]
            assert time.monotonic() < deadline, "no periodic checkpoint within 180 s"
            time.sleep(0.2)
        process.send_signal(stop)
        out, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:  # whatever failed above, no training is left running
            process.kill()
            process.wait()
    assert process.returncode != 0  # the stop is not swallowed
    assert f"interrupted by {stop.name} at step" in out, err[-2000:]
    assert not list(checkpoints.glob(".*partial*"))  # atomic writes leave no temporary files
    interrupted = checkpoints / "interrupted.zip"
    saved_steps = PPO.load(interrupted, device="cpu").num_timesteps
    assert saved_steps >= 1024

    args = Args(algo="ppo", timesteps=512, n_envs=4, resume=str(interrupted), out=str(tmp_path), run_name="resumed")
    resumed = train(dataclasses.replace(args, progress=False, eval_freq=1_000_000))
    rollout = (load_hyperparams("ppo", "paper-random").n_steps or 0) * 4  # one rollout of the 4 envs
    summary = json.loads((resumed / "summary.json").read_text(encoding="utf-8"))
    assert summary["timesteps"] == saved_steps + rollout


@pytest.mark.integration
def test_the_readme_her_command_trains_with_the_shipped_hyperparameters(tmp_path: Path) -> None:
    # `python -m training.train --algo sac --her` as the README gives it, stopped just after the
    # first HER updates: 16 envs x one 400-step episode before learning starts.
    argv = ["--algo", "sac", "--her", "--timesteps", "6720", "--no-progress", "--eval-freq", "1000000",
            "--out", str(tmp_path), "--run-name", "her"]  # fmt: skip
    run = train(parse_args(argv))
    summary = json.loads((run / "summary.json").read_text(encoding="utf-8"))
    assert summary["timesteps"] >= 6720


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("learning_rate: 3e-4", r"ppo\.default\.learning_rate must be a number .* got str '3e-4'"),
        ('n_steps: "128"', r"ppo\.default\.n_steps must be an integer, got str '128'"),
        ("net_arch: [64, 0]", r"ppo\.default\.net_arch must be a list of positive integers, got list \[64, 0\]"),
    ],
)
def test_hyperparameter_values_are_checked_by_type(tmp_path: Path, entry: str, message: str) -> None:
    path = tmp_path / "hp.yml"
    path.write_text(f"version: 1\nppo:\n  default:\n    {entry}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=message):
        load_hyperparams("ppo", "paper-random", path)


class _Exploding:
    """A policy that fails on its third decision."""

    def __init__(self) -> None:
        self.calls = 0

    def act(self, obs: Any, view: EnvView) -> Any:
        self.calls += 1
        if self.calls == 3:
            raise RuntimeError("policy exploded")
        return np.zeros((view.batch, 8), dtype=np.float32)


def test_a_crashing_evaluation_is_reported_not_swallowed() -> None:
    cases = [_case(index=k, seed=k) for k in range(2)]
    episodes = run_cases("bad", lambda env: _Exploding(), cases, noise=1.0)
    assert [e.error for e in episodes] == ["RuntimeError: policy exploded"] * 2
    assert not any(e.success for e in episodes)
    (row,) = summarize(episodes)
    assert row["errors"] == 2
    assert "(2 crashed)" in task_table([row], "reach")


def test_ship_copies_models_and_writes_a_reproducible_manifest(tmp_path: Path) -> None:
    from training.ship import main as ship

    run = tmp_path / "runs" / "ppo_s3"
    run.mkdir(parents=True)
    args = dataclasses.asdict(Args(algo="ppo", timesteps=1000, seed=3, eval_freq=500, threads=1))
    (run / "args.json").write_text(json.dumps(args), encoding="utf-8")
    (run / "summary.json").write_text(json.dumps({"timesteps": 1024, "wall_time_s": 1.5}), encoding="utf-8")
    (run / "model.zip").write_bytes(b"model bytes")
    np.savez(run / "evaluations.npz", timesteps=np.array([500, 1000]), results=np.zeros((2, 4)),
             successes=np.array([[0, 0, 0, 0], [1, 0, 1, 0]]))  # fmt: skip
    agents = tmp_path / "agents"
    ship([str(run), "--agents", str(agents)])
    entry = json.loads((agents / "manifest.json").read_text(encoding="utf-8"))["agents"][0]
    assert entry["file"] == "ppo_s3.zip"
    assert (agents / "ppo_s3.zip").read_bytes() == b"model bytes"
    assert entry["command"] == (
        "python -m training.train --algo ppo --scenario paper-random --noise 1.0 --timesteps 1000 --seed 3 "
        "--eval-freq 500 --threads 1"
    )
    assert entry["result"]["last_eval_success_rate"] == 0.5
    assert entry["timesteps"] == 1024


@pytest.mark.parametrize(("families", "noises"), [(1, 1), (2, 1), (1, 3), (2, 3)])
def test_figures_and_report_for_any_number_of_families_and_noise_levels(
    families: int, noises: int, tmp_path: Path
) -> None:
    from training.comparison.report.document import write_report
    from training.comparison.report.plots import success_grid, trajectory_grid

    names = ("paper", "random")[:families]
    suite = [_case(family=name, index=0, seed=k) for k, name in enumerate(names)]
    episodes = [
        dataclasses.replace(
            Episode.crashed(policy, "", case, float(noise), RuntimeError("x")),
            error="", ending="success", success=policy == "pcs", trajectory=[[15.0, 85.0], [20.0, 80.0]],
        )
        for policy in ("pcs", "greedy")
        for case in suite
        for noise in range(noises)
    ]  # fmt: skip
    rows = summarize(episodes)
    success_grid(rows, tmp_path / "success.png")
    trajectory_grid(suite, episodes, ["pcs", "greedy"], "reach", tmp_path / "tracks.png")
    figures = {"success": tmp_path / "success.png", "trajectories_reach": tmp_path / "tracks.png"}
    write_report(tmp_path / "report.md", "a test", rows, suite, episodes, figures, [])
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "## Success: reach" in report
    assert "![success against noise](success.png)" in report
    assert "| pcs | 100% [21-100]" in report  # Wilson at one case: the bootstrap gave [100%-100%]
    assert (tmp_path / "tracks.png").stat().st_size > 0


def test_training_curves_group_runs_by_algorithm(tmp_path: Path) -> None:
    from training.diagnostics.curves import load_curve
    from training.diagnostics.curves import main as curves

    runs = []
    for algo, seed in (("ppo", 0), ("ppo", 1), ("sac", 0)):
        run = tmp_path / f"{algo}_s{seed}"
        run.mkdir()
        (run / "args.json").write_text(json.dumps({"algo": algo}), encoding="utf-8")
        np.savez(run / "evaluations.npz", timesteps=np.array([10, 20]), successes=np.array([[0, 1], [1, 1]]))
        runs.append(str(run))
    algo, (steps, success) = load_curve(Path(runs[0]))
    assert algo == "ppo"
    np.testing.assert_array_equal(steps, [10, 20])
    np.testing.assert_array_equal(success, [0.5, 1.0])
    out = tmp_path / "curves.png"
    curves([*runs, "--out", str(out)])
    assert out.stat().st_size > 0
    tuned = tmp_path / "tuned"
    tuned.mkdir()
    record = {"algo": "ppo", "observation": "set", "task": "reach", "scenario": "random",
              "init": "agents/dagger_reach_s0.zip", "critic_warmup": 200000, "anchor_weight": 0.0}  # fmt: skip
    (tuned / "args.json").write_text(json.dumps(record), encoding="utf-8")
    np.savez(tuned / "evaluations.npz", timesteps=np.array([0]), successes=np.array([[1, 0]]))
    assert load_curve(tuned)[0] == "ppo (reach, set, random) from dagger, critic warm-up 200,000"
    record.update(critic_warmup=0, amplitude_mode="log", overrides={"log_std_init": -1.6})
    (tuned / "args.json").write_text(json.dumps(record), encoding="utf-8")
    assert load_curve(tuned)[0] == "ppo (reach, set, random) from dagger, log amplitude, log-std -1.6"
    record.update(overrides={"log_std_init": -2.3, "target_kl": 0.01, "open_gate_exploration": 0.1})
    (tuned / "args.json").write_text(json.dumps(record), encoding="utf-8")
    assert load_curve(tuned)[0] == (
        "ppo (reach, set, random) from dagger, log amplitude, log-std -2.3, open gate exploration 0.1, target kl 0.01"
    )


def test_failure_modes_classify_each_ending() -> None:
    from training.comparison.failures import ending

    base = dataclasses.asdict(Episode.crashed("x", "", _case(), 1.0, RuntimeError("e")))
    for flags, expected in [
        ({"ending": "success"}, "success"),
        ({"ending": "hit_actuator"}, "collision"),
        ({"ending": "exit"}, "exit"),
        ({"ending": "time_limit"}, "time limit"),
    ]:
        assert ending(Episode(**{**base, **flags})) == expected


@pytest.mark.integration
def test_the_quick_comparison_writes_both_tasks_by_family_and_the_report(tmp_path: Path) -> None:
    from training.comparison.compare import main as compare

    rows = compare(["--quick", "--noise", "1", "--policies", "pcs", "greedy", "all-off", "--out", str(tmp_path)])
    assert {(r["task"], r["family"]) for r in rows} == {
        (task, family) for task in ("reach", "hold") for family in FAMILIES
    }
    assert all(r["cases"] == 3 for r in rows)
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert report.index("## Success: reach") < report.index("## Success: hold")
    for name in ("summary.json", "summary.csv", "paired.json", "episodes.json", "cases.json",
                 "success_vs_noise.png", "trajectories_reach.png", "trajectories_hold.png"):  # fmt: skip
        assert (tmp_path / name).stat().st_size > 0
    # The report is of the test split, and ranks against pcs per case.
    assert "test split" in report
    assert {c["split"] for c in json.loads((tmp_path / "cases.json").read_text(encoding="utf-8"))} == {"test"}
    paired = json.loads((tmp_path / "paired.json").read_text(encoding="utf-8"))
    assert {p["policy"] for p in paired} == {"greedy", "all-off"}
    assert len(paired) == 2 * 2 * len(FAMILIES)  # two policies x two tasks x the families, at one noise level
    assert "## Paired differences to pcs" in report
    assert not list(tmp_path.glob(".*partial*"))


def _finished_run(folder: Path, seed: int) -> Path:
    folder.mkdir(parents=True)
    args = dataclasses.asdict(Args(algo="ppo", timesteps=1000, seed=seed))
    (folder / "args.json").write_text(json.dumps(args), encoding="utf-8")
    (folder / "summary.json").write_text(json.dumps({"timesteps": 1024, "wall_time_s": 1.5}), encoding="utf-8")
    (folder / "model.zip").write_bytes(f"model {seed}".encode())
    np.savez(folder / "evaluations.npz", timesteps=np.array([1000]), results=np.zeros((1, 2)),
             successes=np.array([[1, 0]]))  # fmt: skip
    return folder


def test_ship_appends_and_replaces_only_with_force(tmp_path: Path) -> None:
    from training.ship import main as ship

    agents = tmp_path / "agents"
    first, second = _finished_run(tmp_path / "a", 0), _finished_run(tmp_path / "b", 1)
    ship([str(first), "--agents", str(agents)])
    ship([str(second), "--agents", str(agents)])  # appended: both entries kept
    manifest = agents / "manifest.json"
    assert [e["file"] for e in json.loads(manifest.read_text(encoding="utf-8"))["agents"]] == [
        "ppo_s0.zip",
        "ppo_s1.zip",
    ]
    with pytest.raises(ConfigError, match=r"already shipped in .*\['ppo_s0.zip'\]; pass --force"):
        ship([str(first), "--agents", str(agents)])
    assert (agents / "ppo_s0.zip").read_bytes() == b"model 0"
    third = _finished_run(tmp_path / "c", 2)
    with pytest.raises(ConfigError, match="--only drops the 2 other entries"):
        ship([str(third), "--agents", str(agents), "--only"])
    ship([str(third), "--agents", str(agents), "--only", "--force"])
    assert [e["file"] for e in json.loads(manifest.read_text(encoding="utf-8"))["agents"]] == ["ppo_s2.zip"]
    with pytest.raises(ConfigError, match=r"is not a finished run folder: no args\.json, summary\.json, model\.zip"):
        ship([str(tmp_path / "missing"), "--agents", str(agents)])


def test_training_refuses_to_replace_a_finished_run(tmp_path: Path) -> None:
    run = _finished_run(tmp_path / "runs" / "mine", 0)
    args = Args(algo="ppo", timesteps=64, out=str(tmp_path / "runs"), run_name="mine", progress=False)
    with pytest.raises(ConfigError, match=r"holds a finished run; pass --force"):
        train(args)
    assert (run / "model.zip").read_bytes() == b"model 0"


@pytest.mark.parametrize("family", ["large", "hull-10"])
def test_every_family_trains_by_name(family: str, tmp_path: Path) -> None:
    args = Args(algo="ppo", scenario=family, timesteps=128, n_envs=2, eval_freq=128, eval_episodes=2,
                out=str(tmp_path), progress=False, observation="set", threads=1)  # fmt: skip
    run = train(args, overrides={"n_steps": 64, "batch_size": 64})
    assert run.name.startswith(f"reach-set-{family}__ppo__s0__")
    evaluations = np.load(run / "evaluations.npz")
    assert evaluations["successes"].shape == (1, 2)  # the final evaluation on 2 validation layouts


def test_a_noise_range_trains_across_levels_and_validates_at_each(tmp_path: Path) -> None:
    args = parse_args(["--algo", "ppo", "--scenario", "random", "--timesteps", "128", "--n-envs", "2",
                       "--eval-freq", "128", "--eval-episodes", "3", "--out", str(tmp_path), "--run-name", "r",
                       "--no-progress", "--observation", "set", "--threads", "1",
                       "--noise-range", "1,2", "--eval-noise", "1,2"])  # fmt: skip
    assert args.noise_levels == (1.0, 2.0)
    run = train(args, overrides={"n_steps": 64, "batch_size": 64})
    assert json.loads((run / "args.json").read_text())["noise_range"] == "1,2"
    evaluations = np.load(run / "evaluations.npz")
    np.testing.assert_array_equal(evaluations["noise_levels"], [1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
    # The last evaluation is the final model's: each level's columns are its validation episodes.
    model = PPO.load(run / "model.zip", device="cpu")
    scenarios = validation_scenarios("random", "hold" if args.task == "hold" else "reach", 3)
    for level, columns in ((1.0, slice(0, 3)), (2.0, slice(3, 6))):
        _, returns = validation_episodes(ModelPolicy(model), scenarios, "reach", level, "set")
        np.testing.assert_array_equal(evaluations["results"][-1, columns], returns)
    assert not np.array_equal(evaluations["results"][-1, :3], evaluations["results"][-1, 3:])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--noise-range", "2,1"], r"--noise-range must have low <= high"),
        (["--noise-range", "1"], r"--noise-range must be a pair"),
        (["--noise-range", "1,x"], r"--noise-range must be comma-separated numbers, got 'x'"),
        (["--noise-range=-1,2"], r"--noise-range\[0\] must be >= 0"),
        (["--eval-noise", "1,nan"], r"--eval-noise must be finite"),
        (["--algo", "sac", "--her", "--eval-noise", "2"], r"--eval-noise is for the batched validation"),
    ],
)
def test_bad_noise_levels_are_refused_by_name(argv: list[str], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_args(argv)


def test_a_set_agent_ships_under_its_own_name_for_its_task(tmp_path: Path) -> None:
    from training.agents.policies import load_manifest
    from training.ship import main as ship

    run = _finished_run(tmp_path / "r", 4)
    args = json.loads((run / "args.json").read_text(encoding="utf-8"))
    args.update(observation="set", task="hold", scenario="random", env_id="ActuatorNetHold-v0")
    (run / "args.json").write_text(json.dumps(args), encoding="utf-8")
    ship([str(run), "--agents", str(tmp_path / "agents")])
    (agent,) = load_manifest(tmp_path / "agents")
    assert (agent.name, agent.task, agent.observation) == ("ppo-set", "hold", "set")
    assert agent.file.endswith("ppo-set_hold_s4.zip")
    assert agent.record["command"] == (
        "python -m training.train --algo ppo --scenario random --noise 1.0 --timesteps 1000 --seed 4 "
        "--task hold --observation set"
    )


def test_ship_name_gives_runs_a_policy_name_of_their_own(tmp_path: Path) -> None:
    from training.agents.policies import load_manifest
    from training.ship import main as ship

    run = _finished_run(tmp_path / "r", 4)
    args = json.loads((run / "args.json").read_text(encoding="utf-8"))
    args.update(observation="set", task="hold", scenario="random", env_id="ActuatorNetHold-v0")
    (run / "args.json").write_text(json.dumps(args), encoding="utf-8")
    ship([str(run), "--agents", str(tmp_path / "agents"), "--name", "ppo-set-stage-2"])
    (agent,) = load_manifest(tmp_path / "agents")
    assert (agent.name, agent.task) == ("ppo-set-stage-2", "hold")
    assert agent.file.endswith("ppo-set-stage-2_hold_s4.zip")
    assert Path(agent.file).exists()
    assert agent.record["command"].startswith("python -m training.train --algo ppo")  # what trained it
    with pytest.raises(ConfigError, match="--name must be letters, digits and '-', got 'a/b'"):
        ship([str(run), "--agents", str(tmp_path / "other"), "--name", "a/b"])


def test_training_curves_split_a_run_by_validation_noise_and_name_a_residuals_base(tmp_path: Path) -> None:
    from training.diagnostics.curves import load_curves

    run = tmp_path / "residual"
    run.mkdir()
    record = {"algo": "ppo", "observation": "set", "task": "hold", "scenario": "random", "residual_base": "pcs",
              "residual_scale": 0.25, "overrides": {"log_std_init": -3.0}}  # fmt: skip
    (run / "args.json").write_text(json.dumps(record), encoding="utf-8")
    successes = np.array([[1, 1, 0, 0, 0, 1], [1, 1, 1, 0, 1, 1]])  # layouts x levels: 3 at noise 1, 3 at 2
    levels = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
    np.savez(run / "evaluations.npz", timesteps=np.array([0, 10]), successes=successes, noise_levels=levels)
    (at_1, (steps_1, rate_1)), (at_2, (_, rate_2)) = load_curves(run)
    group = "ppo (hold, set, random), residual on pcs (scale 0.25), log-std -3.0"
    assert (at_1, at_2) == (f"{group} at noise 1", f"{group} at noise 2")
    np.testing.assert_array_equal(steps_1, [0, 10])
    np.testing.assert_allclose(rate_1, [2 / 3, 1.0])
    np.testing.assert_allclose(rate_2, [1 / 3, 2 / 3])
