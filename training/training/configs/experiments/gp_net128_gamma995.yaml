# gp_net128.yaml with a longer horizon (gamma 0.995: ~200 steps, 40 s, instead of
# ~100): the gp policy times out in 19 % of test episodes, wandering with 38 % of
# its steps moving away from the target; the +200 / -100 at the end of a 250-400
# step episode weigh 0.08-0.02 of their value at gamma 0.99, 0.29-0.13 at 0.995.
name: gamma995
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp
  maps_dir: data/maps/train
sac:
  learning_rate: 0.0003
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.995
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
