# SAC on the paper's task, variant "gp_ring": the gp features plus the belief on two rings (4 m, 8 m, 8 bearings each) around the boat -- not a row of the paper.
# Budget: 16 boats, 4 gradient steps per vectorized step (1 per 4 transitions):
# ~60 gradient steps/s on a 2-core CPU -> 2 M transitions in about 2 hours.
name: paper
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp_ring
  maps_dir: data/maps/train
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
