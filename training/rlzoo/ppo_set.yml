# RL Zoo hyperparameters for ActuatorNet with the set observation and the permutation-equivariant
# set policy (training/set_policy.py; importing it registers the policy name "SetPolicy"):
#   python -m rl_zoo3.train --algo ppo --env ActuatorNet-v0 --gym-packages actuator_env training.set_policy \
#       --conf-file training/rlzoo/ppo_set.yml --env-kwargs scenario:"'random'" observation:"'set'"
# gamma is the environment's rewards.discount too (its shaping terms are potential-based at that
# discount only; 0.99 by default, as here): changing gamma, pass the same discount, e.g.
#   rewards:"dict(progress_weight=1.0, proximity_weight=10.0, discount=0.95)" with gamma: 0.95.
ActuatorNet-v0:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'SetPolicy'
  learning_rate: !!float 3e-4
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(hidden=64, log_std_init=-1.0)"
