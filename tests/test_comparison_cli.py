"""``python -m training.comparison``'s own arguments: refused when wrong, and earlier runs merged."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

from training.comparison.compare import main

SMALL = ["--quick", "--families", "paper", "--tasks", "reach", "--noise", "0", "--jobs", "1"]


@pytest.mark.parametrize(
    ("words", "message"),
    [
        (["--noise", "-1"], "a noise level must be a finite number >= 0, got -1"),
        (["--noise", "nan"], "a noise level must be a finite number >= 0, got nan"),
        (["--cases", "0"], "must be a positive integer, got 0"),
        (["--jobs", "0"], "must be a positive integer, got 0"),
    ],
)
def test_a_bad_argument_is_refused_before_anything_runs(
    words: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as stop:
        main(words)
    assert stop.value.code == 2
    assert message in capsys.readouterr().err


def test_a_merge_folder_of_no_run_is_named(tmp_path: Path) -> None:
    from actuator_env.errors import ConfigError

    with pytest.raises(ConfigError, match=r"--merge .*: no episodes\.json or cases\.json there"):
        main([*SMALL, "--policies", "pcs", "--merge", str(tmp_path), "--out", str(tmp_path / "out")])


@pytest.mark.integration
def test_an_earlier_runs_policies_join_the_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from training.comparison.report.leaderboard import terminal_text

    main([*SMALL, "--policies", "pcs", "greedy", "--out", str(tmp_path / "first")])
    capsys.readouterr()
    main([*SMALL, "--policies", "all-off", "pcs", "--merge", str(tmp_path / "first"), "--out", str(tmp_path / "both")])
    board = json.loads((tmp_path / "both" / "leaderboard.json").read_text(encoding="utf-8"))
    assert board["noise"] == 0.0  # the run's level nearest to the default
    assert {e["policy"] for e in board["tasks"]["reach"]} == {"pcs", "greedy", "all-off"}
    printed = capsys.readouterr().out
    assert printed.startswith(terminal_text(board, tmp_path / "both" / "report.md"))  # the leaderboard first
    merged = f"of 1 policy not run now (greedy), merged from the earlier run in `{tmp_path / 'first'}`"
    assert merged in (tmp_path / "both" / "report.md").read_text(encoding="utf-8")
    rows = json.loads((tmp_path / "both" / "summary.json").read_text(encoding="utf-8"))
    assert [r["policy"] for r in rows] == ["pcs", "greedy", "all-off"]  # greedy merged; the default order kept
    first = json.loads((tmp_path / "first" / "summary.json").read_text(encoding="utf-8"))
    assert rows[1] == first[1]
    paired = json.loads((tmp_path / "both" / "paired.json").read_text(encoding="utf-8"))
    assert {r["policy"] for r in paired} == {"all-off", "greedy"}
    with pytest.raises(Exception, match="another seed"):  # the dev split's cases are not the test split's
        main([*SMALL, "--split", "dev", "--policies", "pcs", "--merge", str(tmp_path / "first"),
              "--out", str(tmp_path / "dev")])  # fmt: skip


def test_agents_from_development_snapshots_are_named_with_their_versions() -> None:
    from training.agents.policies import AgentEntry
    from training.comparison.report.document import snapshot_note

    old = AgentEntry("ppo", 0, "a.zip", {}, name="ppo-set", package_version="0.6.0")
    older = AgentEntry("ppo", 1, "b.zip", {}, name="ppo-set", package_version="0.5.0")
    new = AgentEntry("ppo", 0, "c.zip", {}, name="mine", package_version="1.0.0")
    note = snapshot_note([old, older, new])
    assert "`ppo-set` (0.5.0, 0.6.0)" in note
    assert "mine" not in note
    assert snapshot_note([new]) == ""


def _manifest(folder: Path, name: str) -> Path:
    folder.mkdir(parents=True)
    entry = {"algo": "ppo", "name": name, "seed": 0, "file": f"{name}_reach_s0.zip", "tasks": ["reach"],
             "observation": "set", "env_id": "ActuatorNet-v0", "package_version": "1.0.0"}  # fmt: skip
    (folder / "manifest.json").write_text(json.dumps({"agents": [entry]}), encoding="utf-8")
    (folder / str(entry["file"])).write_bytes(b"")  # the manifest's schema checks that the file is there
    return folder


def test_a_users_agents_are_policies_beside_the_shipped_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mine = _manifest(tmp_path / "mine", "my-ppo")
    with pytest.raises(SystemExit):  # my-ppo and a shipped agent are accepted; the bad --cases after them is not
        main(["--agents", str(mine), "--policies", "pcs", "my-ppo", "ppo-set", "--cases", "0"])
    assert "--cases: must be a positive integer, got 0" in capsys.readouterr().err


def test_a_users_agent_named_like_a_shipped_policy_is_refused(tmp_path: Path) -> None:
    from actuator_env.errors import ConfigError

    with pytest.raises(ConfigError, match=r"\['ppo-set'\] also name shipped or scripted policies"):
        main(["--agents", str(_manifest(tmp_path / "clash", "ppo-set")), "--policies", "pcs"])


@pytest.mark.parametrize(
    ("words", "message"),
    [
        (["--address", "auto", "--jobs", "2"], "--jobs 2 with --address auto: the cluster's CPUs run the batches"),
        (["--address", "head-node"], "--address head-node: expected auto or HOST:PORT"),
        (["--address", "10.0.0.1:gcs"], "--address 10.0.0.1:gcs: expected auto or HOST:PORT"),
    ],
)
def test_a_bad_address_is_refused_before_anything_runs(words: list[str], message: str) -> None:
    from actuator_env.errors import ConfigError

    with pytest.raises(ConfigError, match=re.escape(message)):
        main([*SMALL[:-2], "--policies", "pcs", *words])


def test_an_address_without_ray_installed_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    from actuator_env.errors import ConfigError

    monkeypatch.setitem(sys.modules, "ray", None)  # an import of ray now fails, as without the extra
    with pytest.raises(
        ConfigError, match=r"--address auto: running on a Ray cluster needs Ray \(ray is not installed\)"
    ):
        main([*SMALL[:-2], "--policies", "pcs", "--address", "auto"])


def test_the_pool_returns_the_batches_in_the_jobs_order() -> None:
    from training.comparison.batches import run_batches
    from training.comparison.suite import build_suite

    cases = tuple(build_suite(2, tasks=["reach"], families=["paper"], split="dev"))
    # pcs plans first, so the other worker finishes the all-off batches before it: they come back out of order
    jobs = [(name, None, cases, 0.0) for name in ("pcs", "all-off", "greedy", "all-off")]
    episodes, where, unfit = run_batches(jobs, 2, None)
    assert where == "2 processes"
    assert unfit == []
    assert [e.policy for e in episodes] == ["pcs"] * 2 + ["all-off"] * 2 + ["greedy"] * 2 + ["all-off"] * 2
    assert [e.index for e in episodes] == [0, 1] * 4


def _run_folder(folder: Path, seed: int) -> Path:
    """A finished training run of a set PPO agent, outside the repository: its args.json and the
    shipped ppo-set model as its model.zip."""
    import dataclasses
    import shutil

    from training.agents.entries import AGENTS_DIR
    from training.train import Args

    folder.mkdir(parents=True)
    args = dataclasses.asdict(Args(algo="ppo", scenario="random", observation="set", task="reach", seed=seed))
    (folder / "args.json").write_text(json.dumps(args), encoding="utf-8")
    shutil.copy(AGENTS_DIR / f"ppo-set_reach_s{seed}.zip", folder / "model.zip")
    return folder / "model.zip"


def test_model_files_enter_as_agents_named_and_pooled_by_seed(tmp_path: Path) -> None:
    from training.agents.policies import load_manifest
    from training.comparison.arguments import path_agents

    shipped = load_manifest()
    files = [_run_folder(tmp_path / f"run{seed}", seed) for seed in (0, 1)]
    mine = path_agents([f"mine={files[0]}", f"mine={files[1]}"], shipped)
    assert [(a.name, a.seed, a.task, a.observation) for a in mine] == [
        ("mine", 0, "reach", "set"),
        ("mine", 1, "reach", "set"),
    ]
    assert [a.file for a in mine] == [str(f) for f in files]


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("{file}", r"--agent .*model\.zip: 'ppo-set' is already a shipped or --agents policy \(their seeds would "
                   r"pool\); name yours: --agent MY-NAME="),
        ("pcs={file}", r"'pcs' is already a scripted policy"),
        ("my_agent={file}", r"name must be letters, digits and '-', got 'my_agent'"),
        ("mine={file}.missing", r"model file .*model\.zip\.missing does not exist"),
    ],
)  # fmt: skip
def test_a_model_file_that_cannot_enter_is_refused_by_name(tmp_path: Path, spec: str, message: str) -> None:
    from actuator_env.errors import ConfigError, ModelFileError
    from training.agents.policies import load_manifest
    from training.comparison.arguments import path_agents

    file = _run_folder(tmp_path / "run", 0)
    with pytest.raises((ConfigError, ModelFileError), match=message):
        path_agents([spec.format(file=file)], load_manifest())


def test_one_seed_of_one_name_twice_is_refused(tmp_path: Path) -> None:
    from actuator_env.errors import ConfigError

    file = _run_folder(tmp_path / "run", 0)
    with pytest.raises(ConfigError, match=r"'mine' already has a model of seed 0 for task 'reach' \(.*model\.zip\)"):
        main(["--agent", f"mine={file}", "--agent", f"mine={file}", "--policies", "pcs", "mine"])


def test_an_agent_left_out_of_the_policies_is_refused_not_dropped(tmp_path: Path) -> None:
    from actuator_env.errors import ConfigError

    file = _run_folder(tmp_path / "run", 0)
    with pytest.raises(ConfigError, match=r"--agent/--agents bring \['mine'\], but --policies leaves them out"):
        main(["--agent", f"mine={file}", "--policies", "pcs"])


def test_a_model_files_name_is_a_policy_of_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = _run_folder(tmp_path / "run", 0)
    with pytest.raises(SystemExit):  # mine is accepted; the bad --cases after it is not
        main(["--agent", f"mine={file}", "--policies", "pcs", "mine", "--cases", "0"])
    assert "--cases: must be a positive integer, got 0" in capsys.readouterr().err


@pytest.mark.integration
def test_a_users_model_file_is_ranked_in_that_runs_leaderboard_and_nothing_tracked_changes(tmp_path: Path) -> None:
    import subprocess

    root = Path(__file__).resolve().parent.parent
    status = ["git", "status", "--porcelain"]
    before = subprocess.run(status, cwd=root, capture_output=True, text=True, check=True).stdout
    file = _run_folder(tmp_path / "run", 0)
    out = tmp_path / "out"
    main([*SMALL, "--agent", f"mine={file}", "--policies", "pcs", "mine", "ppo-set", "--out", str(out)])
    board = json.loads((out / "leaderboard.json").read_text(encoding="utf-8"))
    ranked = {e["policy"]: e for e in board["tasks"]["reach"]}
    assert set(ranked) == {"pcs", "mine", "ppo-set"}
    # The same model as ppo-set's seed 0: the same episodes (ppo-set pools its three seeds).
    episodes = json.loads((out / "episodes.json").read_text(encoding="utf-8"))
    mine = [(e["index"], e["success"]) for e in episodes if e["policy"] == "mine"]
    theirs = [(e["index"], e["success"]) for e in episodes if e["policy"] == "ppo-set" and e["variant"] == "s0"]
    assert mine == theirs
    assert len(mine) == 3
    assert subprocess.run(status, cwd=root, capture_output=True, text=True, check=True).stdout == before


def test_the_batches_that_plan_are_handed_out_first_one_layout_after_another() -> None:
    from training.agents.policies import load_manifest
    from training.comparison.batches import dispatch_order, dispatch_units
    from training.comparison.suite import build_suite

    suite = build_suite(1, tasks=["reach", "hold"], families=["paper", "random"], split="dev")
    groups = [
        tuple(c for c in suite if (c.family, c.task) == key) for key in dict.fromkeys((c.family, c.task) for c in suite)
    ]
    residual = next(a for a in load_manifest() if a.name == "ppo-set-residual-pcs-log" and a.task == "reach")
    other = next(a for a in load_manifest() if a.name == "ppo-set-ft-log")
    jobs = [(name, agent, cases, 0.0) for name, agent in [("all-off", None), ("pcs", None), ("ppo-set-ft-log", other),
            ("pcs-paper", None), ("ppo-set-residual-pcs-log", residual)] for cases in groups]  # fmt: skip
    order = dispatch_order(jobs)
    assert sorted(order) == list(range(len(jobs)))
    planning = [4, 12, 16, 5, 13, 17, 6, 14, 18, 7, 15, 19]  # pcs, pcs-paper, the residual agent: per (family, task)
    assert order == [*planning, 0, 1, 2, 3, 8, 9, 10, 11]  # then the rest, in the jobs' order
    # A local pool's worker takes a (family, task)'s planning batches at once, every other batch alone.
    assert dispatch_units(jobs) == [planning[k : k + 3] for k in range(0, 12, 3)] + [[n] for n in order[12:]]


def test_an_agent_trained_for_other_spaces_is_found_by_its_batches_and_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    main([*SMALL, "--policies", "pcs", "ppo", "--families", "large", "--out", str(tmp_path)])
    episodes = json.loads((tmp_path / "episodes.json").read_text(encoding="utf-8"))
    assert [(e["policy"], e["variant"]) for e in episodes] == [("pcs", "")] * 3
    printed = capsys.readouterr().out
    assert "not run (trained for other spaces): ppo on reach, seeds 0, 1, 2: large" in printed  # 8 actuators only
    assert "| ppo | reach | 0, 1, 2 | large |" in (tmp_path / "report.md").read_text(encoding="utf-8")


class _RanError(Exception):
    """Raised by the stand-in for run_on: carries the jobs main() planned, by policy and seed."""


def _policies_run(monkeypatch: pytest.MonkeyPatch, words: list[str]) -> dict[str, set[str]]:
    """The policies (and their variants) ``main(words)`` plans batches of, without running one."""
    from training.comparison import compare
    from training.comparison.batches import Job, Workers

    def stop(runner: Workers, jobs: list[Job]) -> None:
        ran: dict[str, set[str]] = {}
        for name, agent, _, _ in jobs:
            ran.setdefault(name, set()).add("" if agent is None else f"s{agent.seed}")
        raise _RanError(ran)

    monkeypatch.setattr(compare, "run_on", stop)
    with pytest.raises(_RanError) as ran:
        main([*SMALL, "--tasks", "reach", "hold", *words])
    result: dict[str, set[str]] = ran.value.args[0]
    return result


def test_the_default_leaves_the_retired_agents_out_and_all_runs_them(monkeypatch: pytest.MonkeyPatch) -> None:
    from training.agents.policies import SCRIPTED, load_manifest
    from training.comparison.arguments import RETIRED

    shipped = {a.name for a in load_manifest()}
    assert set(RETIRED) <= shipped | set(SCRIPTED)  # retired, not removed: the manifest, files and registry keep them
    assert {"pcs", "ppo-set", "ppo-set-ft-log", "ppo-set-residual-pcs-log", "dagger-agent-squeeze-gate-2"} <= (
        set(SCRIPTED) | shipped
    ) - set(RETIRED)  # the leaderboard's best policies stay in the default run
    default = _policies_run(monkeypatch, [])
    assert set(default) == (set(SCRIPTED) | shipped) - set(RETIRED)
    everything = _policies_run(monkeypatch, ["--all"])
    assert set(everything) == set(SCRIPTED) | shipped
    assert everything["dagger"] == {"s0", "s1", "s2"} == everything["ppo-set-ft-log"]
    assert _policies_run(monkeypatch, ["--policies", "pcs", "dagger"]) == {"pcs": {""}, "dagger": {"s0", "s1", "s2"}}


def test_all_with_policies_is_refused() -> None:
    from actuator_env.errors import ConfigError

    with pytest.raises(ConfigError, match="--all with --policies"):
        main([*SMALL, "--all", "--policies", "pcs"])


def test_a_retired_agent_runs_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    main([*SMALL, "--policies", "pcs", "dagger", "--out", str(tmp_path)])
    episodes = json.loads((tmp_path / "episodes.json").read_text(encoding="utf-8"))
    ran = [(e["policy"], e["variant"]) for e in episodes]
    assert ran == [("pcs", "")] * 3 + [("dagger", f"s{seed}") for seed in (0, 1, 2) for _ in range(3)]
    assert not any(e["error"] for e in episodes)
    assert "retired policies" not in capsys.readouterr().out  # --policies names what runs


def test_a_default_run_says_which_retired_agents_it_left_out() -> None:
    from training.comparison.arguments import RETIRED, parse_arguments
    from training.comparison.report.document import retired_note

    retired = parse_arguments(SMALL).retired  # in the manifest's order, the order of the tables
    assert sorted(retired) == sorted(RETIRED)
    assert parse_arguments([*SMALL, "--all"]).retired == []
    assert parse_arguments([*SMALL, "--policies", "pcs", "dagger"]).retired == []
    assert retired_note(retired) == (
        f"; the retired policies {', '.join(retired)} not run (superseded by later ones; `--all` runs them too)"
    )
    assert retired_note([]) == ""


def test_a_run_says_which_opt_in_planners_it_left_out() -> None:
    from baselines.registry import SCRIPTED_SPECS
    from training.comparison.report.document import OPT_IN_PLANNERS, opt_in_note

    assert all(not SCRIPTED_SPECS[name].default for name in OPT_IN_PLANNERS)  # registered, and opt-in there

    assert opt_in_note(["pcs", "greedy-levels"]) == (
        "; the opt-in planners mpc, roadmap not run (`--policies pcs mpc roadmap` runs them; PCS's ablations likewise)"
    )
    assert opt_in_note(["pcs", "mpc"]) == (
        "; the opt-in planners roadmap not run (`--policies pcs roadmap` runs them; PCS's ablations likewise)"
    )
    assert opt_in_note(["pcs", "mpc", "roadmap"]) == ""


def test_the_suite_drawn_on_the_workers_is_the_suite() -> None:
    from training.comparison.batches import suite_on, workers
    from training.comparison.suite import FAMILIES, build_suite

    with workers(2, None) as runner:
        drawn = suite_on(runner, 2, ["reach", "hold"], FAMILIES, "test")
    assert drawn == build_suite(2, split="test")  # each case equal, in build_suite's order


def test_the_help_states_each_default_once(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    text = text[text.index("options:") :]  # the options, past the usage lines
    policies = text[text.index("--policies POLICY") : text.index("--all ")]
    assert policies.count("(default:") == 1  # its own: the scripted ones and the shipped agents ...
    assert "(default: None)" not in policies
    assert "(default: 50)" in text  # --cases: argparse's default, as before
