# Same as gp_extrap_variance.yaml with 2x128 networks and one torch thread (as gp_net128.yaml):
# two such runs share the 2-core CPU, ~80 min each for 2 M transitions.
name: net128
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp_extrap_variance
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
  net_arch: [128, 128]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
torch_threads: 1
