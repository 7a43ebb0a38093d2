# RL Zoo hyperparameters for ActuatorNet (same values as training/hyperparams.yml, version 1).
#   python -m rl_zoo3.train --algo ppo --env ActuatorNet-v0 --gym-packages actuator_env \
#       --conf-file training/rlzoo/ppo.yml --env-kwargs scenario:"'paper-random'"
#   python -m rl_zoo3.enjoy --algo ppo --env ActuatorNet-v0 --gym-packages actuator_env -f logs/
ActuatorNet-v0:
  n_envs: 8
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[128, 128])"
