# gp_net128 with a longer memory: 8 frames 12 steps apart (t, t-2.4 s, ..., t-16.8 s)
# instead of the last 4 steps. The gp policy's failures are boats that wander around
# an obstacle for 100+ steps (README, detour table); this shows the policy where it
# was and what the belief said there, 17 s back, with no recurrent network.
name: memory
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp
  maps_dir: data/maps/train
  n_frames: 8
  frame_stride: 12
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
