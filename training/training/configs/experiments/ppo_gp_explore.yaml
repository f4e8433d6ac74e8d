# ppo_gp.yaml with narrower first exploration and a longer horizon. With the
# paper's reward, ppo_gp learned to hold still (0 % success, 0.5 % depth breaks,
# 399-step episodes at 2 M): its first policy (std 1 on [-1, 1] actions) breaks
# depth often, and at gamma 0.99 the -100 of a timeout 400 steps ahead weighs
# 0.018 of a depth break now. Here std starts at 0.37 (log_std_init -1) and
# gamma is 0.995 (the timeout weighs 0.13).
name: explore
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
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  net_arch: [256, 256]
  log_std_init: -1.0
eval_maps_dir: data/maps/val
eval_every_steps: 1000000
eval_episodes: 200
checkpoint_every_steps: 5000000
test_maps_dir: data/maps/test
test_episodes: 1000
torch_threads: 1
