# The robots' default phase-2 configuration: the best one measured (docs/walls.md, "Bottlenecks"),
# beyond the paper. The paper's own configuration is the <robot>-paper recipes (recipes/_paper.yaml).
#
# The actor sees the six aligned arm keypoints of the current and the two previous frames
# (instead of the 7-d skeleton latent) and commands joint targets (instead of a robot latent),
# through two 256-unit layers (as good as the paper's three 512-unit ones here, and 5-8x faster
# at inference: docs/bench.md, "Inference");
# it is trained by the reward's gradient through a differentiable model of the servo on 16-frame
# windows (phase2.algorithm=direct), scored against the next raw frame. On the held-out
# synthetic test split its reached poses beat every baseline against the clean skeleton
# (NAO 0.691 vs the analytic solver's 0.659; Baxter 0.637 vs 0.588; C-3PO 0.731 vs 0.629).
# The training data: the embedded synthetic set with real motion (docs/data.md, "The training
# mix"): HDM05's nine training classes of four actors, through the virtual Kinect and clean.
data: synthetic+hdm05
phase2:
  algorithm: direct
  env:
    reward_skeleton: raw
    reward_lag: 1
  model:
    actor_input: keypoints
    action: joints
    history: 2
    # the actor corrects the closed-form solver's command (IK where the robot has no closed
    # form): it starts as the solver and learns to lead the servo's lag (docs/phase2.md)
    prior: auto
    # its command led (clean stream) or smoothed (noisy one) over the actor's frames by gains
    # the noise estimate sets, which do not depend on the pose (docs/phase2.md, "Solver prior")
    prior_filter: true
    # its correction acts on noisy streams only (none below 1.5 cm of noise estimate, all of it
    # from 3 cm: a Kinect reads 4-10, motion capture 0.3-2): on a clean recording the solver's
    # pose is near its ceiling and the correction, learned on the training motions, threw it
    # off motions it had not seen (docs/phase2.md, "Solver prior")
    prior_gate: 1.5
    # and where the solver's command is familiar only (near one of 512 prototypes of the
    # training frames' commands): on poses the network never saw, the filtered solver alone;
    # through a noisy sensor a correction there did worse than the solver (docs/phase2.md,
    # "Familiar poses")
    prior_familiar: 512
    # and reads how noisy the skeleton stream is (envs/sensor_noise.py): it smooths a Kinect's
    # commands and leads a clean recording's (docs/phase2.md, "Sensor noise")
    noise_input: true
    hidden_size: 256
    num_layers: 2
  direct:
    window: 16
# Phase 3 (direct teaching) beyond the paper (docs/phase3.md, "Fine-tuning"): the joint-space
# error to the taught postures, the actor widened to see the hands and the head (which the arm
# keypoints cannot show), and the phase-2 reward rehearsed on training frames so that the arm
# skill stays; direct-gradient steps at a learning rate of 1e-3.
phase3:
  reward: joint
  actor_input: keypoints_hands
  retain: 1.0
  retain_servo: true
  actor_lr: 1.0e-3
  evals: 4
