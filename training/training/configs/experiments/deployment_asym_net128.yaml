# A deployment policy with the asymmetric actor-critic (as gp_asym_net128.yaml), trained
# from scratch with the deployment randomization on (as deployment.yaml).
name: deployment-asym
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp
  randomization: deployment
  maps_dir: data/maps/train
  # The firmware's thruster slew limit (its SLEW parameter, 4 per second by default):
  # the loop's boat cannot reverse a thruster faster (hil_tests/soak.py --sim-slew firmware).
  mixer: {slew_per_s: 4.0}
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
critic_features: true
