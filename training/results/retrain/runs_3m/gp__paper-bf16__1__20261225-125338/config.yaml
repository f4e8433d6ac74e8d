name: paper-bf16
seed: 1
algo: sac
total_timesteps: 3000000
n_envs: 16
world:
  variant: gp
  maps_dir: data/maps/train
  reward:
    timeout_ends_episode: true
sac:
  learning_rate: 0.0003
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 4
  learning_starts: 10000
  ent_coef: auto
  net_arch:
  - 256
  - 256
saclag:
  cost_limit: 10.0
  lagrangian_lr: 0.01
  lagrangian_init: 0.0
  cost_window: 100
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
runs_dir: runs/train
torch_threads: 1
matmul_dtype: bfloat16
init_model: null
critic_features: false
warmup: random
best_by: success
best_min_success: 0.0
keep_snapshots: 5
rescore_episodes: 1000
