"""Reinforcement learning with Stable-Baselines3, the parts of ``python -m training.train``.

Its arguments (:mod:`~training.rl.train_args`), hyperparameters (:mod:`~training.rl.config`, from
``training/hyperparams.yml``), checkpoints, threads and progress (:mod:`~training.rl.run_tools`),
validation on held-out layouts (:mod:`~training.rl.validation`), RL from an imitation policy
(:mod:`~training.rl.finetune`), residual RL (:mod:`~training.rl.residual`) and RL Zoo's files
(:mod:`~training.rl.zoo_config`).
"""
