# RL Zoo hyperparameters for ActuatorNet (same values as training/hyperparams.yml, version 1).
#   python -m rl_zoo3.train --algo sac --env ActuatorNet-v0 --gym-packages actuator_env \
#       --conf-file training/rlzoo/sac.yml
ActuatorNet-v0:
  n_timesteps: !!float 4e4
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
  buffer_size: 200000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[256, 256])"
