# deployment_plane_dbpen_net128.yaml (six of the shipped eight networks' recipe: gp_plane,
# the deployment world, the firmware's slew, 1 cm of GNSS error per fix, -250 on a depth
# break, the asymmetric critic, 2x128, 2 M transitions) on today's belief instead of the
# one it was trained with. deployment_gp_asym_dbpen_net128 (the same with the gp variant)
# broke depth in 9.8-12.6 % of the deployment world's episodes where the shipped file
# breaks in 6.3 %; this run tells whether the plane's slopes bring that back down.
name: deployment-plane-gp-dbpen
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp_plane
  randomization:
    current_max_mps: 0.1
    latency_mean_s: 0.05
    latency_jitter_s: 0.03
    sbes_noise_m: [0.01, 0.08]
    sbes_dropout: 0.05
    sbes_age_max_s: 0.1
    thruster_asymmetry: 0.1
    compass: true
    compass_noise_deg: 2.0
    compass_bias_deg: 5.0
    compass_age_max_s: 0.1
    gnss_noise_m: 0.01
  maps_dir: data/maps/train
  mixer: {slew_per_s: 4.0}
  reward: {depth_break_failure: -250.0}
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
