# The gp_ring variant started from a trained gp network instead of from scratch:
#   python -m training train --config training/training/configs/experiments/gp_ring_from_gp.yaml --init-model runs/train/<gp run>/best_model.zip
# The weights of the features both share are copied and the ring's 32 new
# inputs per frame start at weight 0 (training.learn.train.transplant), so the
# network first acts exactly as the gp policy; the gp policy then fills the
# replay buffer (warmup: policy, 50 k transitions) before the first gradient
# step. From scratch, gp_ring stayed in the "hold still until the timeout"
# optimum for 600 k steps (run kept in training/results/runs/).
name: ring-from-gp
seed: 0
total_timesteps: 1000000
warmup: policy
n_envs: 16
world:
  variant: gp_ring
  maps_dir: data/maps/train
sac:
  learning_rate: 0.0001
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 4
  learning_starts: 50000
  ent_coef: auto
  net_arch: [256, 256]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
