# Fine-tuning a trained gp policy into the deployment policy (models/default.onnx):
#   python -m training train --config training/training/configs/experiments/deployment_finetune.yaml --init-model runs/train/<gp run>/best_model.zip
# The deployment randomization on (the compass, current, latency, SBES noise
# and dropouts, thruster asymmetry). The loaded policy itself fills the replay
# buffer with 50 k transitions of the new world before the first gradient step
# (warmup: policy), and a third of the learning rate. Started from an empty
# buffer (learning_starts 0) or with SB3's uniform warm-up, every fine-tune
# first unlearned the policy (runs kept in training/results/runs/).
name: deployment-finetune
seed: 0
total_timesteps: 600000
warmup: policy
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
  learning_starts: 50000
  ent_coef: auto
  net_arch: [256, 256]
eval_maps_dir: data/maps/val
eval_every_steps: 50000
eval_episodes: 200
checkpoint_every_steps: 250000
test_maps_dir: data/maps/test
test_episodes: 1000
