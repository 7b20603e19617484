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
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
mjlumen/Tree-v0:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth2-v0
mjlumen/Tree-Depth2-v0:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth4-v0
mjlumen/Tree-Depth4-v0:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth6-v0
mjlumen/Tree-Depth6-v0:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth8-v0
mjlumen/Tree-Depth8-v0:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-v1 (the values of mjlumen/Tree-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth2-v1 (the values of mjlumen/Tree-Depth2-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-Depth2-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth4-v1 (the values of mjlumen/Tree-Depth4-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-Depth4-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth6-v1 (the values of mjlumen/Tree-Depth6-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-Depth6-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
# tuned by `python -m train.tune --algo ppo --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_ppo --no-progress --write-hyperparams train/hyperparams/ppo.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 10 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 6: success 0.90 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth8-v1 (the values of mjlumen/Tree-Depth8-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-Depth8-v1:
  batch_size: 128
  clip_range: 0.2
  ent_coef: 0.009671244532925703
  gae_lambda: 0.98
  gamma: 0.95
  learning_rate: 0.0009108482000219733
  n_envs: 4
  n_epochs: 10
  n_steps: 128
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256])
  total_timesteps: 60000
