"""Fixtures of the docs' Python examples, which pytest-markdown-docs runs as tests (``make test``).

A block asks for one in its fence, ``{.python fixture:rllib}``.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest


@pytest.fixture
def rllib() -> Iterator[None]:
    """An example that trains with RLlib: skipped where the ray extra is not installed (the main
    environment; ``make test-ray`` runs it in its own), and Ray shut down after it."""
    pytest.importorskip("ray.rllib", reason="needs the ray extra: make test-ray runs this example")
    yield
    import ray

    ray.shutdown()
