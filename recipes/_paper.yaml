# The paper's configuration (C-3PO, paper Sec. IV-V; the authors' released script where the paper
# is silent; docs/phase1.md and docs/phase2.md give each value's source), written out in full so
# that it stays fixed when the schema defaults or the robots' default recipes change. The base of
# the <robot>-paper recipes, which `c3po reproduce` trains.
#
# Every field is written out here, so a `budget` shortcut works from the command line
# (`c3po train nao-paper budget=quick`: the command line's shortcuts beat the files) but not
# from a recipe file based on this one, whose explicit fields beat its own file's shortcuts.
phases: [1, 2]
budget: paper
phase1:
  epochs: 10
  batch_size: 128
  lr: 1.0e-4
  weight_decay: 1.0e-6
  beta: 0.0
  latent: mean
  normalize: false
  frames_per_class: 20000
  noise: gaussian
  noise_scale: 0.05
  test_fraction: 0.1
  max_skeleton_frames: null
  robot_latent_dim: 7
  joint_coverage: 0.0          # the robot VAE learns the reference motions only
phase2:
  algorithm: ppo
  frames: 1000000            # Sec. V: 1M frames
  env:
    num_envs: 8
    sim: servo
    reward_skeleton: filtered  # the filtering path (Sec. IV-C, Fig. 5)
    reward_lag: 0
    normalize_obs: true
    reward_scaling: false
  model:
    critic: cyclic             # the cyclic path (Fig. 4)
    hidden_size: 512
    num_layers: 3
    init_log_std: 0.0
    actor_input: z_skel        # the skeleton latent rho_s(x) (Sec. IV-C)
    action: latent             # the robot latent, decoded by psi_r
    history: 0                 # frame by frame
    closed_loop: false         # the actor does not see the robot's state
    hold_unseen: true          # joint-space actions only (not the paper's)
    cyclic_input: false        # phase 2 sees rho_s(x) (paper Sec. IV-C)
    prior: none                # no solver in the loop (not the paper's)
    prior_bound: 0.0           # with a solver prior only (not the paper's)
    prior_filter: false        # with a solver prior only (not the paper's)
    prior_correction: true     # with a solver prior only (not the paper's)
    prior_gate: 0.0            # with a solver prior and noise_input only (not the paper's)
    prior_replace: false       # with a solver prior only (not the paper's)
    prior_familiar: 0          # with a solver prior only (not the paper's)
    noise_input: false         # the skeleton's noise is no input (not the paper's)
    ensemble: 1                # one actor, not the mean of several (not the paper's)
  warm_start: none
  ppo:
    estimator: gae             # what the authors' code ran as "TD" (docs/value_estimators.md)
    n_steps: 1
    gamma: 0.98
    lmbda: 0.95
    frames_per_batch: 2048
    epochs: 5
    minibatch_size: 64
    clip_epsilon: 0.2
    actor_lr: 1.0e-4
    critic_lr: 2.0e-4
    adam_eps: 1.0e-5
    critic_coeff: 1.0
    entropy_coeff: 5.0e-3
    max_grad_norm: 0.5
    normalize_advantage: true
    critic_warmup: 0
    advantage_scope: minibatch   # ClipPPOLoss's, per minibatch
  direct:                      # phase2.algorithm=direct only (a yardstick, not the paper's)
    epochs: 20
    batch_size: 256
    lr: 3.0e-4
    window: 0                  # per frame, kinematic
  eval:
    frames: 5000               # Table II: 5k held-out frames
    every: 100000
    lowpass: null
phase3:
  frames_per_class: 512        # Sec. V-C
  teacher_noise: 1.0e-3
  reward: latent
  frames: 100000
  frames_per_batch: 256
  actor_lr: 2.0e-4
  critic_lr: 2.0e-4
  data: null                   # the built-in simulated teacher
  holdout: 0.2                 # taught scenes kept for evaluation (not in the paper)
  cyclic_input: true           # Sec. IV-D: the actor sees rho_s(psi_s(rho_s(x)))
  actor_input: null            # the phase-2 actor's input
  retain: 0.0                  # no rehearsal of the phase-2 reward
  retain_servo: false          # (no rehearsal)
  keep_arms: false             # the taught postures fine-tune every joint (Sec. IV-D)
