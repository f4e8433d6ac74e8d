# gp 2x128 (as gp_net128.yaml), its actor started from a DAgger student of a
# privileged teacher (python -m training distill; docs/training.md, "Taught by
# a policy that sees the true slopes"), its critics from scratch:
#   python -m training train --config training/training/configs/experiments/gp_net128_from_distill.yaml --init-model <distill out>/student.zip
# The student itself fills the first 50 k transitions (warmup: policy; its
# exploration noise set to 0.3 by distill) and the entropy coefficient starts
# at 0.1, not 1, so the first gradient steps do not unlearn it.
name: net128-from-distill
seed: 0
total_timesteps: 1000000
warmup: policy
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
  gradient_steps: 4
  learning_starts: 50000
  ent_coef: auto_0.1
  net_arch: [128, 128]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
torch_threads: 1
