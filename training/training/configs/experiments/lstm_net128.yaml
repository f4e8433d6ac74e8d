# Same as lstm.yaml with 2x128 networks and one torch thread (see gp_net128.yaml).
# The LSTM baseline: SAC with a frozen LSTM gradient estimator in place of the GP
# (train it first: python -m training train-lstm --out models/gradient_lstm.npz).
name: net128
seed: 0
total_timesteps: 2000000
n_envs: 16
world:
  variant: lstm
  gradient_model: models/gradient_lstm.npz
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
