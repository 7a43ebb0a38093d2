# ActuatorNet training hyperparameters, per algorithm and scenario family.
# Version 1. Keys are Stable-Baselines3 constructor arguments; `policy_kwargs.net_arch` is a list of
# layer sizes. Loaded by training.config into typed dataclasses (no eval'd strings).
version: 1
ppo:
  default:
    n_envs: 8
    learning_rate: 3.0e-4
    n_steps: 256
    batch_size: 256
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    net_arch: [128, 128]
sac:
  default:
    n_envs: 1
    learning_rate: 3.0e-4
    buffer_size: 200000
    batch_size: 256
    learning_starts: 2000
    gamma: 0.99
    tau: 0.005
    train_freq: 1
    gradient_steps: 1
    net_arch: [256, 256]
td3:
  default:
    n_envs: 1
    learning_rate: 1.0e-3
    buffer_size: 200000
    batch_size: 256
    learning_starts: 2000
    gamma: 0.99
    tau: 0.005
    train_freq: 1
    gradient_steps: 1
    action_noise_std: 0.2
    net_arch: [256, 256]
