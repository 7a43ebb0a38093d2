"""Diagnostics of trained agents, each a command: training curves (``python -m
training.diagnostics.curves``), where a hold fails (``python -m training.diagnostics.endgame_probe``)
and how much exploration noise a policy survives (``python -m training.diagnostics.exploration_noise``)."""
