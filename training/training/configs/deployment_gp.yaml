# The next shipped policy's recipe on today's belief (issue 29, item 4): the `gp` row
# (today's belief defaults, the paper's 2x256 networks, a timeout ending the episode as a
# failure, 1.5 M transitions, one torch thread) trained in the world `models/default.onnx`
# is measured in: every deployment effect (the compass, current, latency and jitter,
# echosounder noise, dropouts and age, thruster asymmetry), the firmware's thruster slew of
# 4 /s and 1 cm of GNSS error per fix. Why: the `gp` rows trained without these effects
# lose 13-17 points in that world (docs/training.md "Are the new networks ready to ship?").
# A depth break costs the paper's r_fail, as a timeout does: with the timeout terminal, the
# shipped networks' -250 for a break made dawdling to the timeout (-100) the safer choice,
# and seed 0 sat at 0-17 % held out to 0.67 M (docs/training.md).
name: deployment-gp
seed: 0
total_timesteps: 1500000
n_envs: 16
world:
  variant: gp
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
  reward:
    timeout_ends_episode: true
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
  net_arch: [256, 256]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
torch_threads: 1
