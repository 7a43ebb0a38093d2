"""Shared test setup: headless pygame, and small helpers."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # "human" rendering without a screen
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
