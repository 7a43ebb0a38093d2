# RL Zoo hyperparameters for ActuatorNet (the values of training/hyperparams.yml, version 1).
#   python -m rl_zoo3.train --algo sac --env ActuatorNet-v0 --gym-packages actuator_env \
#       --conf-file training/rlzoo/sac.yml \
#       --env-kwargs scenario:"'paper-random'" rewards:"dict(progress_weight=1.0, proximity_weight=10.0)"
# gamma is the environment's rewards.discount too (its shaping terms are potential-based at that
# discount only; 0.99 by default, as here): changing gamma, pass the same discount, e.g.
#   rewards:"dict(progress_weight=1.0, proximity_weight=10.0, discount=0.95)" with gamma: 0.95.
ActuatorNet-v0:
  n_envs: 16
  n_timesteps: !!float 4e5
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
  buffer_size: 500000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 4
  policy_kwargs: "dict(net_arch=[256, 256])"
