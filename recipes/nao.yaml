# NAO's whole pipeline: phase 1 with the paper's settings, phase 2 the best measured configuration.
name: nao
description: NAO (14 joints), phases 1 and 2; phase 2 the best measured configuration (recipes/_default.yaml; the paper's is nao-paper)
base: _default
robot: nao
# The whole pipeline available in this version (phase 3 joins the list with its runner).
phases: [1, 2]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
