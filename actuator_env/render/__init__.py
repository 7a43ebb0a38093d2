"""Rendering: the pygame view of an environment and matplotlib drawing of scenarios.

Optional: pygame and matplotlib are imported only when something is drawn.
"""
