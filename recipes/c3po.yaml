# C-3PO: the humanoid droid model designed by this project (no public model exists).
name: c3po
description: C-3PO droid (14 joints), phases 1 and 2; phase 2 the best measured configuration (recipes/_default.yaml; the paper's is c3po-paper)
base: _default
robot: c3po
# The whole pipeline available in this version (phase 3 joins the list with its runner).
phases: [1, 2]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
