name: deployment-plane-gp-dbpen400
seed: 0
algo: sac
total_timesteps: 2000000
n_envs: 16
world:
  variant: gp_plane
  randomization:
    current_max_mps: 0.1
    latency_mean_s: 0.05
    latency_jitter_s: 0.03
    sbes_noise_m:
    - 0.01
    - 0.08
    sbes_dropout: 0.05
    sbes_age_max_s: 0.1
    thruster_asymmetry: 0.1
    compass: true
    compass_noise_deg: 2.0
    compass_bias_deg: 5.0
    compass_age_max_s: 0.1
    gnss_noise_m: 0.01
  maps_dir: data/maps/train
  mixer:
    slew_per_s: 4.0
  reward:
    depth_break_failure: -400.0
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
  net_arch:
  - 128
  - 128
saclag:
  cost_limit: 10.0
  lagrangian_lr: 0.01
  lagrangian_init: 0.0
  cost_window: 100
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
runs_dir: runs/train
torch_threads: 1
init_model: null
critic_features: true
warmup: random
best_by: success
best_min_success: 0.0
keep_snapshots: 5
rescore_episodes: 1000
