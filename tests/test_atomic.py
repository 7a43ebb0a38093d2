"""Atomic writes leave a file with the mode a plain write would give it."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from training.atomic import atomic_write_text


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_an_atomically_written_file_has_the_mode_the_umask_gives(tmp_path: Path, umask: int, mode: int) -> None:
    before = os.umask(umask)
    try:
        path = atomic_write_text(tmp_path / "manifest.json", "{}\n")
    finally:
        os.umask(before)
    assert stat.S_IMODE(path.stat().st_mode) == mode
    assert path.read_text() == "{}\n"
    assert [p.name for p in tmp_path.iterdir()] == ["manifest.json"]  # no temporary left
