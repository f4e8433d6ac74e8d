name: paper
seed: 0
algo: ppo
total_timesteps: 20000000
n_envs: 256
world:
  variant: gp
  maps_dir: data/maps/train
ppo:
  learning_rate: 0.0003
  n_steps: 128
  batch_size: 4096
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: null
  net_arch:
  - 256
  - 256
saclag:
  cost_limit: 10.0
  lagrangian_lr: 0.01
  lagrangian_init: 0.0
  cost_window: 100
eval_maps_dir: data/maps/val
eval_every_steps: 1000000
eval_episodes: 200
checkpoint_every_steps: 5000000
test_maps_dir: data/maps/test
test_episodes: 1000
runs_dir: runs/train
torch_threads: 1
init_model: null
warmup: random
