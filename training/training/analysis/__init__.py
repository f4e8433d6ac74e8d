"""Analysis and reports: what a policy or a belief does on the unseen lakes.

Reads runs and ONNX files; may use everything below it (``training.learn``,
``training.sim``); nothing below imports it (the CLI calls it).

- ``evaluate``, ``compare``, ``report``: the tables' episodes, paired
  comparisons, a run's report and the tables
- ``probe_error``, ``break_anatomy``, ``difficulty``, ``gp_compare``: the
  belief's features against the truth, how depth breaks happen, how hard the
  lakes are, the fast belief against an exact GP
- ``bench``, ``demo``: throughput figures and ``make demo``'s pictures
"""
