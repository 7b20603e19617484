# Stable-Baselines3 PPO hyperparameters, keyed by env id (rl-baselines3-zoo style); `default` applies to
# every id and an id's block overrides it. Budgets are env steps.
default:
  total_timesteps: 60000
  n_envs: 4
  policy: MlpPolicy
  learning_rate: 0.0003
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  ent_coef: 0.01
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[128, 128])"
mjlumen/Bifurcation-v0:
  total_timesteps: 150000
mjlumen/Bifurcation-v1:
  total_timesteps: 150000
