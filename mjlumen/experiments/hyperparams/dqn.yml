# Stable-Baselines3 DQN hyperparameters, keyed by env id (rl-baselines3-zoo style); `default` applies to
# every id and an id's block overrides it. Budgets are env steps.
default:
  total_timesteps: 60000
  n_envs: 1
  policy: MlpPolicy
  learning_rate: 0.0005
  buffer_size: 50000
  learning_starts: 1000
  batch_size: 64
  gamma: 0.98
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 1000
  exploration_fraction: 0.3
  exploration_final_eps: 0.02
  policy_kwargs: "dict(net_arch=[128, 128])"
mjlumen/Bifurcation-v0:
  total_timesteps: 150000
mjlumen/Bifurcation-v1:
  total_timesteps: 150000
