# privileged.yaml in bfloat16 to 3 M transitions, gp_bf16_3m.yaml's budget: the issue's gap (privileged − gp)
# measured at equal budgets past the paper's 1.5 M rows (gp seed 0 at 3 M: 67.3 %; privileged at 1.5 M: 79.2 ± 1.6).
# Its runs are kept in training/results/retrain/runs_3m/ beside gp's.
name: paper-bf16
matmul_dtype: bfloat16
seed: 0
total_timesteps: 3000000
n_envs: 16
world:
  variant: privileged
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
