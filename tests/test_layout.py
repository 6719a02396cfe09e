"""The packages' imports as the design draws them (docs/DESIGN.md), read from the code: no
module imports, however lazily, one that imports it back; a domain uses the learner and the
market, the learner the market, and neither of those a domain; the two domains stay apart."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("market", "learner", "firesim", "strategy_game", "plumbing")


def _modules() -> dict[str, Path]:
    modules = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            modules[name.removesuffix(".__init__")] = path
    return modules


def import_graph() -> dict[str, set[str]]:
    """Module -> the project's modules it imports anywhere in its text (at the top, inside a
    function, under TYPE_CHECKING): each is a dependency the reader has to follow."""
    modules = _modules()
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
            else:
                continue
            for target in targets:
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != name and not name.startswith(target + "."):
                    graph[name].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every import circle a depth-first walk meets (each as the modules along it)."""
    state: dict[str, int] = {}  # 1: on the walk's path, 2: done
    path: list[str] = []
    found: list[list[str]] = []

    def walk(node: str) -> None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                found.append(path[path.index(nxt):] + [nxt])
            elif nxt not in state:
                walk(nxt)
        path.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            walk(node)
    return found


def test_the_cycle_finder_finds_a_lazy_circle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_imports_one_that_imports_it_back():
    found = cycles(import_graph())
    assert not found, "; ".join(" -> ".join(circle) for circle in found)


@pytest.mark.parametrize("package, never", [
    ("market", ("learner", "firesim", "strategy_game")),
    ("learner", ("firesim", "strategy_game")),
    ("firesim", ("strategy_game",)),
    ("strategy_game", ("firesim",)),
])
def test_imports_run_from_the_domains_to_the_learner_to_the_market(package, never):
    wrong = sorted(f"{module} -> {target}" for module, targets in import_graph().items()
                   if module.split(".")[0] == package for target in targets if target.split(".")[0] in never)
    assert not wrong, ", ".join(wrong)


FIRESIM_LAYERS = ("world", "core", "control", "viz", "learning", "rl", "ui", "cli")  # docs/DESIGN.md
UPWARD_ALLOWED = {("firesim.world.blocks", "firesim.core.streams")}  # a town's draws through the compiled streams


def test_the_fire_domains_layers_import_only_the_layers_before_them():
    rank = {layer: k for k, layer in enumerate(FIRESIM_LAYERS)}
    upward = []
    for module, targets in import_graph().items():
        parts = module.split(".")
        if parts[0] != "firesim" or len(parts) < 3 or parts[1] not in rank:
            continue
        for target in targets:
            layer = target.split(".")[1] if target.startswith("firesim.") and target.count(".") else None
            if layer in rank and rank[layer] > rank[parts[1]] and (module, target) not in UPWARD_ALLOWED:
                upward.append(f"{module} -> {target}")
    assert not upward, ", ".join(sorted(upward))
    assert set(rank) == {p.name for p in (ROOT / "firesim").iterdir() if (p / "__init__.py").exists()}
