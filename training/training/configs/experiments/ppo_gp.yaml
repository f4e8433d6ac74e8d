# PPO on the paper's task, variant "gp": beside the paper's SAC row, the
# on-policy algorithm that can use the fast vectorized world (256 boats).
# A rollout is 256 x 128 = 32,768 transitions, then 10 epochs of 8 batches of
# 4,096: ~400 transitions per gradient step (SAC: 4). Budget in transitions is
# therefore much larger than SAC's for the same wall time: 20 M is about 70 min
# at the ~5,000 transitions/s measured on one torch thread beside two other runs.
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
  net_arch: [256, 256]
eval_maps_dir: data/maps/val
eval_every_steps: 1000000
eval_episodes: 200
checkpoint_every_steps: 5000000
test_maps_dir: data/maps/test
test_episodes: 1000
torch_threads: 1
