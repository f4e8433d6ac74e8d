# Fine-tuning a trained gp policy into the deployment policy (models/default.onnx):
#   python -m training train --config training/training/configs/deployment_finetune.yaml --init-model runs/train/<gp run>/best_model.zip
# The deployment randomization on (the compass, current, latency, SBES noise
# and dropouts, thruster asymmetry). No random warm-up (learning_starts 0: the
# loaded policy acts from the first step) and a third of the learning rate: with
# SB3's defaults the fine-tune first unlearned the policy (runs kept in training/results/runs/).
name: deployment-finetune
seed: 0
total_timesteps: 600000
n_envs: 16
world:
  variant: gp
  randomization: deployment
  maps_dir: data/maps/train
sac:
  learning_rate: 0.0001
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 4
  learning_starts: 0
  ent_coef: auto
  net_arch: [256, 256]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
