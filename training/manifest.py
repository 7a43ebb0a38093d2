"""Reading ``manifest.json``, the list of shipped agents in an agents folder: the one parser of the
file (:func:`training.policies.load_manifest` makes :class:`~training.policies.AgentEntry` rows of
its entries, :mod:`training.ship` merges into them, :func:`training.finetune.recorded` and
:mod:`training.zoo_config` look fields up in them)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

MANIFEST = "manifest.json"


def manifest_entries(agents_dir: Path) -> list[dict[str, Any]]:
    """The entries of ``agents_dir/manifest.json`` as written (none if the file is absent); entries
    written before recipes were recorded are not migrated here (:func:`training.recipes.migrate_entry`)."""
    path = Path(agents_dir) / MANIFEST
    if not path.exists():
        return []
    return list(json.loads(path.read_text(encoding="utf-8")).get("agents", []))
