# C-3PO: the humanoid droid model designed by this project (no public model exists).
name: c3po
description: C-3PO droid (14 joints), phases 1-3; phases 2 and 3 the best measured configuration (recipes/_default.yaml; the paper's is c3po-paper)
base: _default
robot: c3po
# The whole pipeline: latent spaces, mapping, fine-tuning by direct teaching.
phases: [1, 2, 3]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
