"""The simulator: lakes, boat dynamics, the vectorized world and its belief.

numpy, numba, scipy and gymnasium only -- no torch, no stable_baselines3
(``make test`` holds this with import-linter), so the HIL tests, the analysis
and a user without the training stack can run it.

- ``maps``, ``mapset``, ``survey``, ``prior``: lake files, a set of lakes on
  one grid, a survey log imported as a lake, the priors of earlier missions
- ``dynamics``, ``mixer``: the boat and its thrust mixer (the firmware's math)
- ``fast_belief``: the batched GP belief (the companion's, numba-compiled)
- ``config``, ``world``, ``spaces``, ``rollout``: the world config, the
  vectorized world, its gymnasium spaces and a rollout loop
- ``baselines``: the hand-written controllers of the paper's table
"""
