# SAC on the paper's task, variant "no_gp" (a row of the paper's tables).
# Budget: 16 boats, 4 gradient steps per vectorized step (1 per 4 transitions), one torch
# thread: ~195 transitions/s each when two runs share a 2-core CPU -> 1.5 M in 2 h 9 min
# (measured for gp seeds 0 and 1, docs/training.md; the paper trains 5 M).
# A timeout ends the episode as a terminal failure (r_fail), as the paper words it;
# gp_timeout_truncated.yaml is the other treatment.
name: paper
seed: 0
total_timesteps: 1500000
n_envs: 16
world:
  variant: no_gp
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
