# deployment_plane_gp_asym_dbpen_net128.yaml (gp_plane, the deployment world, the
# firmware's slew, 1 cm of GNSS error, the asymmetric critic, 2x128, 2 M, today's belief)
# with -400 instead of -250 on a depth break (a timeout keeps -100). Its seed 0 was the
# best single network of today's belief in the shipped file's world (56.3 %) but broke
# depth in 14.6 % of the episodes against the shipped file's 6.3 %; this asks whether a
# dearer break buys the breaks back at less cost in success than alpha_3 = 3 did.
name: deployment-plane-gp-dbpen400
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
  reward: {depth_break_failure: -400.0}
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
