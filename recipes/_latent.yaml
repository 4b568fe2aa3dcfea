# The paper's latent-to-latent design (recipes/_paper.yaml: the 7-d skeleton latent in, the robot
# latent out, PPO with the cyclic critic and the filtered reward, phase 3 in the latent) on
# phase-1 models that cover the motion people make: the skeleton VAE learns the training mix of
# real and synthetic motion, and the robot VAE the whole arm workspace. The base of the
# <robot>-latent recipes; the <robot>-paper recipes keep the paper's phase 1 for reproduction.
#
# The paper's robot VAE (7-d, learned from the reference motions only) decodes to few of the arm
# postures people make: on HDM05's held-out actor its best latent per frame commands 0.78 where
# the best joints command 0.98. What closes that gap (docs/walls.md, "The robot latent on real
# motion"):
base: _paper
data: synthetic+hdm05
phase1:
  # every training frame's arm joints drawn uniformly within the limits (the head, wrists and
  # hands kept from the reference frame)
  joint_coverage: 1.0
  # at least one latent dimension per arm joint (NAO, Pepper and C-3PO have 8, Baxter 14): a
  # 7-d code cannot cover an 8-d arm workspace
  robot_latent_dim: 14
  # four times the paper's 120k robot frames, at a step ten times the paper's: the uniform
  # frames are a larger space to learn than six motions (the skeleton VAE's 10 epochs unchanged)
  frames_per_class: 80000
  lr: 1.0e-3
