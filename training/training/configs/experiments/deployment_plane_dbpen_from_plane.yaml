# The shipped policy's world (deployment effects, the firmware's slew, 1 cm of GNSS error
# per fix, -250 on a depth break) for a gp_plane network trained without them, fine-tuned:
#   python -m training train --config training/training/configs/experiments/deployment_plane_dbpen_from_plane.yaml \
#       --init-model runs/train/gp_plane__net128__2__20261216-203417/best_model.zip
# (models/gp_plane_seed2.onnx is that network's export). The same observation, so every weight
# carries over; its own policy fills the replay buffer first (warmup: policy, 50 k transitions).
# A symmetric critic, as the network it starts from (the asymmetric one would start untrained).
name: deployment-plane-dbpen-from-plane
seed: 0
total_timesteps: 1000000
warmup: policy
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
  learning_starts: 50000
  ent_coef: auto
  net_arch: [128, 128]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
torch_threads: 1
