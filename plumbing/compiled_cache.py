"""numba's on-disk cache kept true to the sources it was compiled from.

numba invalidates a cached function when the file that defines it changes, but not when a
file it calls into does: after an edit to `firesim/core/fire.py`, the environment's compiled
tick (in `environment.py`; numba compiles the fire update into it) would still load the old
fire model from its cache, silently. So, once a process, before any compiled code is loaded, the
sources of the compiled code are fingerprinted (path, size and modification time of every
`.py` file of the folders in COMPILED: the modules with kernels and every module they import
from, a test holds it); when the fingerprint differs from the one the caches were made under,
every cached kernel of the project is dropped and numba compiles afresh (the command line
says so: `firesim.cli.options.say_if_compiling`). An unchanged install never recompiles, and
an edit elsewhere (a command, a recording) recompiles nothing.

Covered: caches beside the sources (`__pycache__`, numba's default for a writable tree, as in
an editable install) and under NUMBA_CACHE_DIR. numba's per-user fallback for a read-only
install is not searched: such an install changes only by reinstalling, which rewrites every
file and so every cache.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

# The folders, from the installation's root (the packages are installed side by side), of the
# modules with compiled kernels and of everything those modules import from the project.
COMPILED = ("market", "learner", "firesim/core", "firesim/control", "firesim/world")
STAMP = "compiled-sources.stamp"
_checked = False


def sources_fingerprint(root: Path, folders: tuple[str, ...] = COMPILED) -> str:
    """A digest of every .py file's relative path, size and modification time under the folders."""
    digest = hashlib.blake2b(digest_size=16)
    for folder in folders:
        for directory, subdirs, files in os.walk(root / folder):
            subdirs[:] = sorted(d for d in subdirs if d != "__pycache__")
            for name in sorted(f for f in files if f.endswith(".py")):
                path = Path(directory) / name
                stat = path.stat()
                digest.update(f"{path.relative_to(root)}\0{stat.st_size}\0{stat.st_mtime_ns}\n".encode())
    return digest.hexdigest()


def cache_files(root: Path, folders: tuple[str, ...] = COMPILED) -> list[Path]:
    """Every numba cache file (index and data) of the folders' sources."""
    places = [root / folder for folder in folders]
    cache_dir = os.environ.get("NUMBA_CACHE_DIR")
    if cache_dir:  # numba mirrors a source folder's absolute path under it
        places += [Path(cache_dir) / place.resolve().relative_to(place.resolve().anchor) for place in places]
    return [path for place in places if place.exists() for pattern in ("*.nbi", "*.nbc")
            for path in place.rglob(pattern)]


def keep_true(root: Path | None = None, folders: tuple[str, ...] = COMPILED) -> bool:
    """Drop the project's cached kernels if its sources changed since they were compiled;
    returns whether it dropped any. Best effort: a tree it cannot write is left as it is."""
    root = Path(__file__).resolve().parents[1] if root is None else root
    stamp = root / folders[0] / "__pycache__" / STAMP
    now = sources_fingerprint(root, folders)
    try:
        if stamp.read_text() == now:
            return False
    except OSError:
        pass
    dropped = False
    for path in cache_files(root, folders):
        try:
            path.unlink()
            dropped = True
        except OSError:  # another process dropped it first, or the tree is read-only
            pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        temporary = stamp.with_suffix(f".{os.getpid()}")
        temporary.write_text(now)
        temporary.replace(stamp)
    except OSError:
        pass
    return dropped


def keep_true_once() -> None:
    """`keep_true`, the first time a process asks (every package with compiled code asks on import)."""
    global _checked
    if not _checked:
        _checked = True
        keep_true()
