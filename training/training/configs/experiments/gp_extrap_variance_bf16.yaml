# gp_extrap_variance.yaml with the hidden layers' matrix products in bfloat16 (matmul_dtype, training.learn.precision):
# the row in ~77 min instead of ~2 h 10 min beside a second run (gp_bf16.yaml tested the same learning).
name: paper-bf16
matmul_dtype: bfloat16
seed: 0
total_timesteps: 1500000
n_envs: 16
world:
  variant: gp_extrap_variance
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
