# models/default.onnx: the mean action of eight trained networks, one ONNX file
# (training/training/learn/ensemble.py; docs/training.md, "An ensemble of the trained networks"
# and "The same episodes for every policy"). Eight since 2026-12-17 (five before: the first five below).
# The observation is gp_plane's (its frame holds gp's); every member reads its own columns.
# default.world_config.yaml is the world config the file carries (the first member's).
command: >-
  python -m training ensemble models/gp_plane_deployment.onnx models/gp_deployment_dbpen.onnx
  models/gp_plane_seed2.onnx models/gp_plane_seed1.onnx models/gp_seed0.onnx
  models/gp_plane_deployment_seed1.onnx models/gp_plane_deployment_seed2.onnx models/gp_plane_deployment_seed3.onnx
  --out models/default.onnx
members:
  - file: gp_plane_deployment.onnx
    variant: gp_plane
    trained: the deployment world (effects, slew, 1 cm GNSS error, -250 on a depth break), 2 M steps, seed 0
    config: gp_plane_deployment.config.yaml
  - file: gp_deployment_dbpen.onnx
    variant: gp
    trained: the same world and reward, 2 M steps, seed 0 (default.onnx 2026-12-15 .. 2026-12-17)
    config: gp_deployment_dbpen.config.yaml
  - file: gp_plane_seed2.onnx
    variant: gp_plane
    trained: the training world (no deployment effects), 2 M steps, seed 2
    config: gp_plane_seed2.config.yaml
  - file: gp_plane_seed1.onnx
    variant: gp_plane
    trained: the training world, 2 M steps, seed 1
    config: gp_plane_seed1.config.yaml
  - file: gp_seed0.onnx
    variant: gp
    trained: the training world, 2x256 networks, 2 M steps, seed 0
    config: gp_seed0.config.yaml
  - file: gp_plane_deployment_seed1.onnx
    variant: gp_plane
    trained: as gp_plane_deployment.onnx, seed 1 (stopped at 1.75 M of 2 M; the 1.35 M snapshot re-scored best)
    config: gp_plane_deployment_seed1.config.yaml
  - file: gp_plane_deployment_seed2.onnx
    variant: gp_plane
    trained: as gp_plane_deployment.onnx, seed 2, 2 M steps (the 1.25 M snapshot re-scored best)
    config: gp_plane_deployment_seed2.config.yaml
  - file: gp_plane_deployment_seed3.onnx
    variant: gp_plane
    trained: as gp_plane_deployment.onnx, seed 3, 2 M steps (the 1.8 M snapshot re-scored best)
    config: gp_plane_deployment_seed3.config.yaml
