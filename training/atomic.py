"""Atomic writes: a file is written to a temporary name beside it, then renamed over the target.

A stop at any moment (SIGKILL, a full disk, a node pre-empted) leaves either the old file or the new
one, never half a file: ``os.replace`` is atomic on POSIX and Windows within one file system.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def atomic_write(path: Path, write: Callable[[Path], Any], suffix: str = ".partial") -> Path:
    """Call ``write(temporary)`` for a temporary path in ``path``'s folder, then rename it to ``path``.

    ``suffix`` is the temporary file's ending (SB3's ``save`` appends ``.zip`` to any other).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(handle)
    temporary = Path(name)
    try:
        write(temporary)
        # mkstemp makes the file 0600; a written file gets the mode open() would give it (0666 less the umask).
        temporary.chmod(0o666 & ~_umask())
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)
    return path


def _umask() -> int:
    """The process's umask (read by setting it and back: there is no getter before Python 3.13's os)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_text(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda temporary: temporary.write_text(text, encoding="utf-8"))
