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


def test_no_learning_module_is_longer_than_it_should_be() -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for p in LEARNING_SIDE
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > LONGEST
    }
    assert not long, long


def test_the_rule_reader_sees_imports_inside_functions(tmp_path: Path) -> None:
    source = tmp_path / "m.py"
    source.write_text("import os\n\ndef f():\n    from training.comparison.suite import Case\n", encoding="utf-8")
    assert _imports(source) == {"os", "training.comparison.suite"}


KERNEL = ROOT / "actuator_env" / "physics" / "kernel.py"


def test_the_kernel_keeps_its_constants_in_one_block_at_the_top() -> None:
    body = ast.parse(KERNEL.read_text(encoding="utf-8")).body
    first_definition = next(i for i, node in enumerate(body) if isinstance(node, ast.FunctionDef | ast.ClassDef))
    late = [
        ast.unparse(node.targets[0] if isinstance(node, ast.Assign) else node.target)
        for node in body[first_definition:]
        if isinstance(node, ast.Assign | ast.AnnAssign)
    ]
    assert not late, f"module-level constants below the first definition of kernel.py: {late}"


def test_the_kernels_map_lists_its_sections_in_order_with_their_functions() -> None:
    """The docstring's numbered items are the banners' sections, in order, and every function an item
    names is defined in that section."""
    import re

    text = KERNEL.read_text(encoding="utf-8")
    tree = ast.parse(text)
    docstring = ast.get_docstring(tree) or ""
    items = re.findall(r"^- \*\*(\d+)\. ([^*]+)\*\*:(.*?)(?=^- \*\*|\n\n|\Z)", docstring, flags=re.M | re.S)
    banners = [(int(m[1]), m[2], number) for number, line in enumerate(text.splitlines(), 1)
               if (m := re.match(r"# (\d+)\. ([^:]+):", line))]  # fmt: skip
    assert [(int(n), title) for n, title, _ in items] == [(n, title) for n, title, _ in banners]
    assert [n for n, _, _ in banners] == list(range(1, len(banners) + 1))
    starts = [line for _, _, line in banners] + [len(text.splitlines()) + 1]
    where = {
        node.name: node.lineno for node in tree.body if isinstance(node, ast.FunctionDef | ast.ClassDef)
    }  # fmt: skip
    wrong = []
    for k, (_, title, prose) in enumerate(items):
        for name in re.findall(r":func:`(\w+)`", prose):
            if not starts[k] < where[name] < starts[k + 1]:
                wrong.append(f"{name} is mapped to section {k + 1} ({title})")
    assert not wrong, wrong


def test_the_split_modules_names_are_still_importable_from_where_they_were() -> None:
    from actuator_env.control import interface, simulate
    from actuator_env.step import builds, noise_streams, transition

    moved = {
        transition: (builds, ("AdaptiveBuild", "_FastCall", "PROBE_EVERY", "PARALLEL_MIN_BATCH", "notice_compile")),
        interface: (simulate, ("RepeatedLayout", "follow_layout", "simulate_layouts", "FOLLOW_MODES", "FollowMode")),
    }
    for old, (new, names) in moved.items():
        for name in names:
            assert getattr(old, name) is getattr(new, name), f"{old.__name__}.{name}"
    for name in ("NoiseStreams", "draw_key", "KEY_BOUND"):
        assert getattr(transition, name) is getattr(noise_streams, name), f"transition.{name}"
