# Baxter: the authors' 14-joint vector (both arms, no head); real size.
name: baxter
description: Baxter (two 7-joint arms), phases 1-3; phases 2 and 3 the best measured configuration (recipes/_default.yaml; the paper's is baxter-paper)
base: _default
robot: baxter
# The whole pipeline: latent spaces, mapping, fine-tuning by direct teaching.
phases: [1, 2, 3]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
# Baxter's IK is not near its ceiling on clean input (the validation actor: commanded 0.709
# against the policy's 0.759), so the correction stays on for every stream; the filter led
# nothing here (validation sets, docs/results.md, "The gated correction").
phase2:
  model:
    prior_filter: false
    prior_gate: 0.0
    prior_familiar: 0  # and on every pose: familiar poses only lost on three of four validation columns
