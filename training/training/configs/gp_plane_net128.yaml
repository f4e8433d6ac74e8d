# gp_net128 with the gp_plane variant: beside the gp features, each frame carries the slope
# toward the four probe directions of a plane fitted to the last 16 readings
# (companion/plane.py). On the same readings the belief's forward probe gradient
# correlates 0.13 with the true one, the plane's 0.59 (python -m training probe-error,
# training/results/anatomy/probe_error_gp_seed0_test.json).
name: net128
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp_plane
  # the belief the shipped networks were trained with (the defaults until 2026-12-18;
  # today's are in docs/training.md "The belief's features")
  gradient_reference: reading
  belief: {lengthscale_m: 3.0, extrapolation_step_m: 2.0, extrapolation_baseline_m: 0.0}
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
