# C-3PO: the humanoid droid model designed by this project (no public model exists).
name: c3po
description: C-3PO droid (14 joints), phases 1-3; phases 2 and 3 the best measured configuration (recipes/_default.yaml; the paper's is c3po-paper)
base: _default
robot: c3po
# The whole pipeline: latent spaces, mapping, fine-tuning by direct teaching.
phases: [1, 2, 3]
# budget sets the PPO frames (quick: 200k, paper: 1M) when phase2.algorithm=ppo.
budget: quick
# C-3PO's arms are where mink IK, the only solver it has, does worst on noisy input (the
# synthetic split: 0.629 against a keypoint actor's 0.744; an actor correcting IK follows it)
# and best on clean input (0.847 against 0.818 on the validation actor): the actor switches by
# the noise estimate between a free keypoint actor (noisy stream) and IK's command led over the
# servo's lag (clean stream): docs/phase2.md, "Gated correction"; docs/results.md.
phase2:
  model:
    prior: ik
    prior_replace: true
    prior_familiar: 0  # a replacement, not a correction
    # the free actor is all learned, and two seeds of it differ most: the mean of three (phase 2
    # three times as long) is ahead of two, and two of one, on a validation that holds out a
    # person and two motions (docs/results.md, "A held-out validation actor")
    ensemble: 3
