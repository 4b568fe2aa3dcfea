# NAO's whole pipeline: phase 1 with the paper's settings, phase 2 the best measured configuration.
name: nao
description: NAO (14 joints), phases 1-3; phases 2 and 3 the best measured configuration (recipes/_default.yaml; the paper's is nao-paper)
base: _default
robot: nao
# The whole pipeline: latent spaces, mapping, fine-tuning by direct teaching.
phases: [1, 2, 3]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
# Phase 3 teaches the wrists, head and hands and leaves the arms as phase 2 commands them: over
# four held-out people the full fine-tuning cost 0.0021 of the real-motion reward
# (docs/phase3.md, "Keeping the arms").
phase3:
  keep_arms: true
