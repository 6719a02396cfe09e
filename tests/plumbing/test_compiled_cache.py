"""numba's cache kept true to the sources: an edit to a module that compiled code calls into
recompiles its callers too (numba alone reloads them stale)."""

import ast
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from plumbing import compiled_cache
from plumbing.compiled_cache import COMPILED, keep_true

ROOT = Path(__file__).resolve().parents[2]
FOLDERS = ("pkg",)


def _tree(tmp_path: Path) -> Path:
    (tmp_path / "pkg" / "__pycache__").mkdir(parents=True)
    (tmp_path / "pkg" / "a.py").write_text("X = 1\n")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "c.py").write_text("Y = 1\n")
    return tmp_path


def _cached(root: Path) -> Path:
    path = root / "pkg" / "__pycache__" / "a.f-3.py311.nbi"
    path.write_text("index")
    return path


def _edit(path: Path) -> None:
    path.write_text(path.read_text() + "# edited\n")
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))  # a later time, whatever the clock's grain


def test_caches_stay_while_the_sources_do_and_go_when_they_change(tmp_path):
    root = _tree(tmp_path)
    first = _cached(root)
    assert keep_true(root, FOLDERS)  # no stamp yet: caches of unknown sources are dropped
    assert not first.exists()
    kept = _cached(root)
    assert not keep_true(root, FOLDERS) and kept.exists()
    _edit(root / "other" / "c.py")  # outside the compiled folders: nothing to recompile
    assert not keep_true(root, FOLDERS) and kept.exists()
    _edit(root / "pkg" / "a.py")
    assert keep_true(root, FOLDERS) and not kept.exists()
    (root / "pkg" / "b.py").write_text("Z = 1\n")  # a new module counts as a change too
    again = _cached(root)
    assert keep_true(root, FOLDERS) and not again.exists()


def test_a_user_cache_folder_is_searched_at_the_sources_mirror_only(tmp_path, monkeypatch):
    root = _tree(tmp_path / "src")
    cache = tmp_path / "cache"
    mirror = cache / (root / "pkg").resolve().relative_to((root / "pkg").resolve().anchor)
    mirror.mkdir(parents=True)
    ours, theirs = mirror / "a.f-3.py311.nbc", cache / "elsewhere.g-1.py311.nbc"
    ours.write_text("data")
    theirs.write_text("data")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache))
    assert keep_true(root, FOLDERS)
    assert not ours.exists() and theirs.exists()


def test_an_edited_callee_reaches_its_cached_caller(tmp_path):
    """The class of the bug: g (in b.py) calls f (in a.py), both cached; after f changes, g must
    change with it. Without keep_true, numba loads g's stale machine code (g(1) stays 20)."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text("from numba import njit\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
    (tmp_path / "pkg" / "b.py").write_text(
        "from numba import njit\nfrom pkg import a\n@njit(cache=True)\ndef g(x):\n    return a.f(x) * 10\n")
    program = textwrap.dedent(f"""
        from pathlib import Path
        from plumbing.compiled_cache import keep_true
        keep_true(Path({str(tmp_path)!r}), ("pkg",))
        from pkg import b
        print(b.g(1))
    """)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT)]))
    env.pop("NUMBA_CACHE_DIR", None)

    def g_of_one() -> int:
        return int(subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, check=True,
                                  env=env).stdout)

    assert g_of_one() == 20
    assert g_of_one() == 20  # from the cache
    a = tmp_path / "pkg" / "a.py"
    a.write_text(a.read_text().replace("x + 1", "x + 2"))
    _edit(a)
    assert g_of_one() == 30


def _project_imports(path: Path) -> set[str]:
    modules = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            modules.add(node.module)
        elif isinstance(node, ast.Import):
            modules.update(alias.name for alias in node.names)
    return {m for m in modules if m.split(".")[0] in ("market", "learner", "plumbing", "firesim", "strategy_game")}


def _folder_of(module: str) -> Path:
    path = ROOT / Path(*module.split("."))
    return path if path.is_dir() else path.parent


def test_the_fingerprint_covers_every_kernel_and_what_it_reads():
    """Every module with cached kernels, and every project module it imports from (constants
    compiled code freezes, kernels it calls), lies in the fingerprinted folders."""
    folders = [ROOT / folder for folder in COMPILED]
    covered = lambda path: any(path == f or f in path.parents for f in folders)  # noqa: E731
    kernels = [p for root in ("market", "learner", "plumbing", "firesim", "strategy_game")
               for p in (ROOT / root).rglob("*.py") if "cache=True" in p.read_text()]
    assert kernels
    for path in kernels:
        assert covered(path.parent), f"{path} has cached kernels outside {COMPILED}"
        for module in _project_imports(path):
            if module in ("plumbing.inputs", "plumbing.limits"):
                continue  # validation (errors, limits) a kernel never reads
            assert covered(_folder_of(module)), f"{path} imports {module}, outside {COMPILED}"


def test_importing_a_package_with_kernels_checks_the_caches():
    import market  # noqa: F401

    assert compiled_cache._checked


def _compiled_functions(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef) and any(
                "njit" in ast.unparse(d) or "jit(" in ast.unparse(d) for d in node.decorator_list):
            yield node


def test_no_compiled_function_calls_itself():
    """The class of a crash: a recursive kernel, cached, segfaults the process when another
    module's cached kernel that calls it is loaded from numba's cache (a fresh process, a warm
    cache: `firesim iterate` died in MMP). Kernels walk trees with their own stacks."""
    recursive = []
    for root in ("market", "learner", "plumbing", "firesim", "strategy_game"):
        for path in (ROOT / root).rglob("*.py"):
            for fn in _compiled_functions(path):
                calls = {n.func.id for n in ast.walk(fn) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
                if fn.name in calls:
                    recursive.append(f"{path.relative_to(ROOT)}:{fn.name}")
    assert not recursive, recursive


def test_kernels_that_call_across_modules_run_from_a_warm_cache():
    """The learner's interacting example calls `market.sums` from its own cached kernel (as the
    env's outcomes do): a fresh process loading both from the cache (the second run) must work,
    the sum long enough (1,000) to take the pairwise tree's halves."""
    program = textwrap.dedent("""
        import numpy as np
        from learner import InteractingExample
        from market.sums import numpy_sum
        kernel = np.ones((4, 4)) - np.eye(4)
        example = InteractingExample(-np.arange(12.0).reshape(3, 4), np.ones((4, 1)), np.array([0, 1, 2]),
                                     interaction=kernel)
        features, loss, base = example.loss_augmented(np.array([1.0, -2.0]), 1.0)
        print(float(features.sum()) + loss + base + numpy_sum(np.arange(1000.0), 0, 1000))
    """)
    outputs = [subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, cwd=ROOT)
               for _ in range(2)]
    for run in outputs:
        assert run.returncode == 0, run.stderr[-2000:]
    assert outputs[0].stdout == outputs[1].stdout
