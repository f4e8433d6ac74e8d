# gp_bf16.yaml to 3 M transitions: within the issue's 2.5 h a seed beside a second run (gp_bf16 seed 0, resumed
# from 1.5 M to 3 M, tested 67.3 % against 61.4 % at 1.5 M; a second seed asks whether that repeats).
# Same name as gp_bf16.yaml: the budget is total_timesteps; its runs are kept in training/results/retrain/runs_3m/
name: paper-bf16
matmul_dtype: bfloat16
seed: 0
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
  net_arch: [256, 256]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
torch_threads: 1
