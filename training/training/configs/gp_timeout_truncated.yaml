# Variant "gp" (training/training/configs/gp.yaml) with the other timeout
# treatment (issue 29): a timeout is a time-limit truncation SAC bootstraps
# through (the -100 still paid), instead of the paper's terminal failure.
# Compare with gp.yaml at the same seed (`python -m training compare`).
name: timeout_truncated
seed: 0
total_timesteps: 1500000
n_envs: 16
world:
  variant: gp
  maps_dir: data/maps/train
  reward:
    timeout_ends_episode: false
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
