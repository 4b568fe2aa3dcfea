# Unitree H1: both 4-joint arms (the torso held), made from Unitree's own MJCF (robots/h1).
name: h1
description: Unitree H1 (two 4-joint arms), phases 1-3; phases 2 and 3 the best measured configuration (recipes/_default.yaml)
base: _default
robot: h1
# The whole pipeline: latent spaces, mapping, fine-tuning by direct teaching.
phases: [1, 2, 3]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
# An actor correcting mink IK (the only solver this robot has) follows it, and IK falls into
# poor solutions on noisy input; on clean input it is the best there is. The actor switches by
# the noise estimate between a free keypoint actor (noisy stream) and IK's command led over the
# servo's lag (clean stream), as C-3PO's: docs/phase2.md, "Gated correction"; docs/results.md,
# "The gated correction".
phase2:
  model:
    prior: ik
    prior_replace: true
    prior_familiar: 0  # a replacement, not a correction
    # the mean of two free actors trained from two seeds (phase 2 twice as long), as C-3PO's:
    # ahead on the validation sets (docs/results.md, "The gated correction")
    ensemble: 2
    noise_input: true
