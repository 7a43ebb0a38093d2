# RL Zoo hyperparameters for ActuatorNet (the values of training/hyperparams.yml, version 1).
#   python -m rl_zoo3.train --algo sac --env ActuatorNet-v0 --gym-packages actuator_env \
#       --conf-file training/rlzoo/sac.yml \
#       --env-kwargs scenario:"'paper-random'" rewards:"dict(progress_weight=1.0, proximity_weight=10.0)"
ActuatorNet-v0:
  n_envs: 4
  n_timesteps: !!float 1.5e5
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[256, 256])"
