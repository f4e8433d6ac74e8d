# gp.yaml with the hidden layers' matrix products in bfloat16 (matmul_dtype, training.learn.precision);
# a seed of it beside gp.yaml's seeds 0-2 asks whether the learning is the same at ~1.7x the gradient steps a second.
name: paper-bf16
matmul_dtype: bfloat16
seed: 0
total_timesteps: 1500000
n_envs: 16
world:
  variant: gp
  maps_dir: data/maps/train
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
