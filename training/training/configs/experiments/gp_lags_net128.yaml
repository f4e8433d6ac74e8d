# gp_net128 with the last 4 steps (the paper's stack) and 4 older frames, 12, 24,
# 48 and 84 steps back (2.4 to 16.8 s). gp_memory_net128 (8 frames 12 steps apart)
# learned to move but not to keep the depth: it no longer saw consecutive readings,
# whose differences are the along-track slope. This keeps those and adds the past.
name: lags
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp
  maps_dir: data/maps/train
  frame_lags: [0, 1, 2, 3, 12, 24, 48, 84]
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
  net_arch: [128, 128]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
torch_threads: 1
