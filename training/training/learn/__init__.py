"""Learning: SAC and the paper's learned baselines, on top of ``training.sim``.

stable_baselines3 and torch live here (and only here and in the analysis that
loads saved models).

- ``train``, ``runconfig``: a training run (``python -m training train``) and its config
- ``vec_env``: the simulator as an SB3 VecEnv (``training.envs.make_vec_env``)
- ``saclag``, ``lstm``, ``asymmetric``, ``distill``: SAC-Lagrangian, the LSTM
  gradient estimator, the asymmetric actor-critic, distillation
- ``export``, ``ensemble``: SB3 model -> ONNX, several networks -> one ONNX
- ``sweep``: the tables' grid as local processes or on Ray
"""
