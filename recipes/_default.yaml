# The robots' default phase-2 configuration: the best one measured (docs/walls.md, "Bottlenecks"),
# beyond the paper. The paper's own configuration is the <robot>-paper recipes (recipes/_paper.yaml).
#
# The actor sees the six aligned arm keypoints of the current and the two previous frames
# (instead of the 7-d skeleton latent) and commands joint targets (instead of a robot latent);
# it is trained by the reward's gradient through a differentiable model of the servo on 16-frame
# windows (phase2.algorithm=direct), scored against the next raw frame. On the held-out
# synthetic test split its reached poses beat every baseline against the clean skeleton
# (NAO 0.691 vs the analytic solver's 0.659; Baxter 0.637 vs 0.588; C-3PO 0.731 vs 0.629).
phase2:
  algorithm: direct
  env:
    reward_skeleton: raw
    reward_lag: 1
  model:
    actor_input: keypoints
    action: joints
    history: 2
  direct:
    window: 16
