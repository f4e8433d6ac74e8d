# Diagnostic (the review's hypothesis 2a): the `privileged` row with its true-map gradients
# read 0.5 m from the boat instead of 2 m. If it loses much of its lead over `gp`, the gap is
# the look-ahead the oracle's probes give, not the quality of gp's belief at the boat.
# Compared with `privileged` seed 0 at equal budgets (held-out curves on the validation lakes).
name: probe05
seed: 0
total_timesteps: 1500000
n_envs: 16
world:
  variant: privileged
  probe_distance_m: 0.5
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
