# Unitree G1: both 7-joint arms (the waist held), made from Unitree's own MJCF (robots/g1).
name: g1
description: Unitree G1 (two 7-joint arms), phases 1-3; phases 2 and 3 the best measured configuration (recipes/_default.yaml)
base: _default
robot: g1
# The whole pipeline: latent spaces, mapping, fine-tuning by direct teaching.
phases: [1, 2, 3]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
# An actor correcting mink IK (the only solver this robot has) lost to IK itself here (H1: 0.666
# against 0.683 on the synthetic split; G1 0.544 against 0.548 on the training mix's test split),
# so the actor maps the keypoints itself (docs/results.md, "Real motion").
phase2:
  model:
    prior: none
    # the shipped policy was trained before the noise input (not measured on these arms)
    noise_input: false
