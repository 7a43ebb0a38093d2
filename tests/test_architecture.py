"""The import rules of docs/architecture.md, read from every module's imports."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("actuator_env", "baselines", "training")
MAY_IMPORT = {"actuator_env": set(), "baselines": {"actuator_env"}, "training": {"actuator_env", "baselines"}}
PCS_ORDER = (
    "settings", "workspace", "fields", "simulation", "phases", "push_search", "endgame", "replanning",
    "controller", "policy", "plan",
)  # fmt: skip


def _imports(path: Path) -> set[str]:
    """Absolute module names ``path`` imports anywhere in its body."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


@pytest.mark.parametrize("package", PACKAGES)
def test_packages_import_only_the_layers_below(package: str) -> None:
    wrong = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for name in _imports(path):
            top = name.split(".")[0]
            if top in PACKAGES and top != package and top not in MAY_IMPORT[package]:
                wrong.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not wrong, wrong


def test_the_pcs_modules_import_only_those_above_them() -> None:
    files = {p.stem for p in (ROOT / "baselines" / "pcs").glob("*.py")} - {"__init__"}
    assert files == set(PCS_ORDER)  # every module has its place in the documented order
    wrong = []
    for rank, module in enumerate(PCS_ORDER):
        for name in _imports(ROOT / "baselines" / "pcs" / f"{module}.py"):
            if name.startswith("baselines.pcs"):
                target = name.removeprefix("baselines.pcs").lstrip(".")
                if target not in PCS_ORDER[:rank]:
                    wrong.append(f"{module} imports {name}")
    assert not wrong, wrong


ACTUATOR_ENV_FLOORS = (
    ("errors", "blas_threads"), ("config", "cli"), ("physics",), ("scenarios",), ("step",), ("render", "control"),
    ("envs",),
)  # fmt: skip


def test_actuator_env_folders_import_only_floors_below_or_their_own() -> None:
    floor = {room: rank for rank, rooms in enumerate(ACTUATOR_ENV_FLOORS) for room in rooms}
    package = ROOT / "actuator_env"
    assert {p.stem if p.is_file() else p.name for p in package.iterdir() if p.suffix == ".py" or p.is_dir()} - {
        "__init__",
        "__pycache__",
    } == set(floor)  # every room has its floor
    wrong = []
    for path in sorted(package.rglob("*.py")):
        parts = path.relative_to(package).with_suffix("").parts
        if parts == ("__init__",):
            continue
        room = parts[0]
        for name in _imports(path):
            if name.startswith("actuator_env."):
                target = name.split(".")[1]
                if target != room and floor[target] >= floor[room]:
                    wrong.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not wrong, wrong


LEARNING_SIDE = sorted(
    path for path in (ROOT / "training").rglob("*.py") if "comparison" not in path.relative_to(ROOT / "training").parts
)


def test_the_learning_side_of_training_never_imports_the_comparison() -> None:
    assert ROOT / "training" / "recipes" / "base.py" in LEARNING_SIDE  # the subpackages are read too
    wrong = [
        f"{path.relative_to(ROOT)} imports {name}"
        for path in LEARNING_SIDE
        for name in _imports(path)
        if name.startswith("training.comparison")
    ]
    assert not wrong, wrong


# The modules that ask the recipes: a recipe importing one of them would put the dispatch back inside it.
DISPATCHERS = ("training.train", "training.ship", "training.diagnostics.curves")


def test_the_recipes_never_import_the_modules_that_dispatch_on_them() -> None:
    wrong = [
        f"{path.relative_to(ROOT)} imports {name}"
        for path in sorted((ROOT / "training" / "recipes").glob("*.py"))
        for name in _imports(path)
        if name in DISPATCHERS
    ]
    assert not wrong, wrong


LONGEST = 350  # lines: a module longer than this holds more than one thing (issue 36)
WIDEST = 12  # modules in one folder: a flat folder wider than this hides what belongs together


def test_no_training_module_is_longer_than_it_should_be() -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for p in sorted((ROOT / "training").rglob("*.py"))
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > LONGEST
    }
    assert not long, long


@pytest.mark.parametrize("package", [*PACKAGES, "benchmarks"])
def test_no_folder_holds_more_modules_than_a_reader_can_scan(package: str) -> None:
    folders = [ROOT / package, *(p for p in (ROOT / package).rglob("*") if p.is_dir() and p.name != "__pycache__")]
    wide = {str(f.relative_to(ROOT)): n for f in folders if (n := len(list(f.glob("*.py")))) > WIDEST}
    assert not wide, wide


# training/: the commands at the top (each `python -m training.<name>`), the parts they use in
# subpackages named for what they hold (docs/architecture.md).
TRAINING_COMMANDS = ("train", "imitate", "ship", "datasets", "animate", "sweep", "console")
TRAINING_TOP = {"__init__", "atomic", "set_policy", *TRAINING_COMMANDS}  # set_policy: old model files' classes
TRAINING_ROOMS = {"agents", "networks", "rl", "imitation", "diagnostics", "recipes", "comparison", "rlzoo"}


def test_training_holds_its_commands_at_the_top_and_its_parts_in_named_subpackages() -> None:
    package = ROOT / "training"
    assert {p.stem for p in package.glob("*.py")} == TRAINING_TOP
    assert {p.name for p in package.iterdir() if p.is_dir() and p.name != "__pycache__"} == TRAINING_ROOMS


def test_no_part_of_training_imports_a_command() -> None:
    commands = {f"training.{name}" for name in TRAINING_COMMANDS}
    wrong = [
        f"{path.relative_to(ROOT)} imports {name}"
        for path in sorted((ROOT / "training").rglob("*.py"))
        if path.parent != ROOT / "training"
        for name in _imports(path)
        if name in commands
    ]
    assert not wrong, wrong


def test_the_networks_import_nothing_else_of_training() -> None:
    wrong = [
        f"{path.relative_to(ROOT)} imports {name}"
        for path in sorted((ROOT / "training" / "networks").glob("*.py"))
        for name in _imports(path)
        if name.startswith("training.") and not name.startswith("training.networks")
    ]
    assert not wrong, wrong


def _module_graph() -> dict[str, set[str]]:
    """Every module of the three packages -> the modules of them it imports anywhere (inside functions
    and ``TYPE_CHECKING`` blocks too; ``from package import module`` counts as the module)."""
    modules = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
            modules[name] = path
    graph = {}
    for name, path in modules.items():
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets |= {node.module} | {f"{node.module}.{alias.name}" for alias in node.names}
        graph[name] = {t for t in targets if t in modules and t != name}
    return graph


def _circle(graph: dict[str, set[str]]) -> list[str]:
    """A circle of ``graph`` (its modules in order, the first again at the end), or ``[]``."""
    finished: set[str] = set()

    def visit(module: str, path: list[str]) -> list[str]:
        if module in path:
            return [*path[path.index(module) :], module]
        if module in finished:
            return []
        for target in sorted(graph[module]):
            if circle := visit(target, [*path, module]):
                return circle
        finished.add(module)
        return []

    return next((circle for module in sorted(graph) if (circle := visit(module, []))), [])


def test_no_module_imports_itself_back_through_others() -> None:
    circle = _circle(_module_graph())
    assert not circle, " -> ".join(circle)


def test_the_circle_reader_finds_a_circle_and_passes_a_tree() -> None:
    assert _circle({"a": {"b"}, "b": {"c", "d"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _circle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []
