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
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
mjlumen/Tree-v0:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth2-v0
mjlumen/Tree-Depth2-v0:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth4-v0
mjlumen/Tree-Depth4-v0:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth6-v0
mjlumen/Tree-Depth6-v0:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth8-v0
mjlumen/Tree-Depth8-v0:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-v1 (the values of mjlumen/Tree-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-v1:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth2-v1 (the values of mjlumen/Tree-Depth2-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-Depth2-v1:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth4-v1 (the values of mjlumen/Tree-Depth4-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-Depth4-v1:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth6-v1 (the values of mjlumen/Tree-Depth6-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-Depth6-v1:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
# tuned by `python -m train.tune --algo dqn --env mjlumen/Tree-v0 --trials 14 --timesteps 50000 --eval-freq 12500 --eval-episodes 20 --out runs/tune_tree_dqn --no-progress --write-hyperparams train/hyperparams/dqn.yml --apply-to mjlumen/Tree-Depth2-v0,mjlumen/Tree-Depth4-v0,mjlumen/Tree-Depth6-v0,mjlumen/Tree-Depth8-v0`:
# tuned best of 4 completed trials (15 run, TPE seed 0, median pruner),
# tuned trial 3: success 0.65 on 20 held-out episodes, 50000 steps
# tuned on mjlumen/Tree-v0, used as is for mjlumen/Tree-Depth8-v1 (the values of mjlumen/Tree-Depth8-v0, not retuned: v1 is its trees with wall_force_weight 1 and bifurcations_left capped at 2)
mjlumen/Tree-Depth8-v1:
  batch_size: 32
  buffer_size: 10000
  exploration_final_eps: 0.03838855158317655
  exploration_fraction: 0.10801683394468399
  gamma: 0.98
  gradient_steps: 1
  learning_rate: 0.00016283591083632567
  learning_starts: 1000
  n_envs: 1
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[128, 128])
  target_update_interval: 1000
  total_timesteps: 60000
  train_freq: 8
