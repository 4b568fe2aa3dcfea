# Baxter: the authors' 14-joint vector (both arms, no head); real size.
name: baxter
description: Baxter (two 7-joint arms), phases 1 and 2; phase 2 the best measured configuration (recipes/_default.yaml; the paper's is baxter-paper)
base: _default
robot: baxter
# The whole pipeline available in this version (phase 3 joins the list with its runner).
phases: [1, 2]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
