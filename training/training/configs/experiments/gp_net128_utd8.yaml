# gp_net128.yaml with one gradient step per 8 transitions instead of per 4, and
# 4 M transitions instead of 2 M: about the same number of gradient steps, which
# set the wall time (`python -m training bench --sac`), but twice the experience.
# The gp curves still rise slowly at 2 M; this asks whether more lakes seen, not
# more updates, is what they lack within the 2 h budget.
name: utd8
seed: 0
total_timesteps: 4000000
n_envs: 16
world:
  variant: gp
  maps_dir: data/maps/train
sac:
  learning_rate: 0.0003
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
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
