# ActuatorNet training hyperparameters, per algorithm and scenario family.
# Version 1. Keys are Stable-Baselines3 constructor arguments; `net_arch` is a list of layer sizes,
# `log_std_init` PPO's initial log standard deviation, `rewards` RewardParams fields for the training
# environments (evaluation and the comparison judge success only). Loaded by training.rl.config into
# typed dataclasses (no eval'd strings).
#
# Tuning notes (2026-12-12, exploratory runs: paper-random, noise 1, 1M PPO steps, 50 episodes): the
# environment's default reward (0.1 per unit of progress) gave 0% success; progress 1.0 and a
# narrower initial policy (log_std_init -1) gave 10%; adding the proximity term (10 per unit of
# log(1 + distance)) gave 18%. The agents get close (median closest approach 3-4 units) but rarely
# within the 1-unit success radius. SAC with 4 envs and one gradient step per env step reached
# 0-5% after 150k steps (~13 min); with 16 envs and 4 gradient steps per 16 env steps, 20-35% after
# 400k steps (~17.5 min), still rising.
version: 1
ppo:
  # The set policy (observation "set"), from scratch on random layouts. Measured 2026-12-15, one
  # thread: the gradient updates dominate (collection alone runs ~7k steps/s at 64 envs); 64 envs with
  # 512-sample minibatches and 4 epochs learn at ~3.9k fps, 16 envs with 256 and 10 epochs at ~1.9k.
  # Pilot (dev only: validation layouts, 1M steps, seed 0): validation success 0 -> ~0.45 by 700k.
  set:
    n_envs: 64
    learning_rate: 3.0e-4
    n_steps: 64
    batch_size: 512
    n_epochs: 4
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    net_arch: [64, 64]
    log_std_init: -1.0
    rewards: {progress_weight: 1.0, proximity_weight: 10.0}
  default:
    n_envs: 16
    learning_rate: 3.0e-4
    n_steps: 128
    batch_size: 256
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    net_arch: [128, 128]
    log_std_init: -1.0
    rewards: {progress_weight: 1.0, proximity_weight: 10.0}
sac:
  # The set policy: every gradient step of its set networks (actor and twin critics over n + 1 rows)
  # costs 30-40 ms at 256 samples on one thread (2026-12-15), so updates bound the rate: 2 per 16 env
  # steps ran at ~200 env-steps/s, 4 per 16 at ~130 (alone on an idle machine).
  set:
    n_envs: 16
    learning_rate: 3.0e-4
    buffer_size: 300000
    batch_size: 256
    learning_starts: 5000
    gamma: 0.99
    tau: 0.005
    train_freq: 1
    gradient_steps: 2
    net_arch: [64, 64]
    rewards: {progress_weight: 1.0, proximity_weight: 10.0}
  default:
    n_envs: 16
    learning_rate: 3.0e-4
    buffer_size: 500000
    batch_size: 256
    learning_starts: 5000
    gamma: 0.99
    tau: 0.005
    train_freq: 1
    gradient_steps: 4
    net_arch: [256, 256]
    rewards: {progress_weight: 1.0, proximity_weight: 10.0}
td3:
  default:
    n_envs: 4
    learning_rate: 1.0e-3
    buffer_size: 300000
    batch_size: 256
    learning_starts: 2000
    gamma: 0.99
    tau: 0.005
    train_freq: 1
    gradient_steps: 1
    action_noise_std: 0.2
    net_arch: [256, 256]
    rewards: {progress_weight: 1.0, proximity_weight: 10.0}
