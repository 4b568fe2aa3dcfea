"""The options of phase 2's actor and critic: the recipe's ``phase2.model`` (validated by
:mod:`c3po.train.recipe`) and what a checkpoint stores to rebuild the actor. Plain data, so
that reading a recipe imports no torch."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class ModelConfig:
    """Phase 2's actor and critic networks (paper Sec. V)."""

    critic: str = "cyclic"  # acyclic: z_skel | cyclic: [z_skel, rho_r(q)] (paper Fig. 4)
    hidden_size: int = 512
    num_layers: int = 3
    init_log_std: float = 0.0  # state-independent log-std of the Gaussian policy
    # What the actor sees and what its action means (docs/phase2.md, "Actor options"):
    actor_input: str = "z_skel"  # z_skel (paper) | keypoints | filtered_keypoints | keypoints_hands
    action: str = "latent"  # latent (paper) | joints | residual
    history: int = 0  # past frames' inputs the actor sees too (paper: 0)
    closed_loop: bool = False  # the actor sees the measured joint state q too (paper: no)
    hold_unseen: bool = True  # joints/residual actions: joints no arm keypoint moves stay at rest
    cyclic_input: bool = False  # z_skel = rho_s(psi_s(rho_s(x))) (the paper's phase-3 input)
    # joints action: a per-frame solver's command the actor sees and corrects (none | auto:
    # analytic where the robot has it, else ik | analytic | ik | ik_reseeded | switched; a pair
    # analytic+ik or analytic+ik_reseeded corrects the first and reads the second's command
    # too); docs/phase2.md, "Solver prior"
    prior: str = "none"
    # with a prior: the largest correction, in action units (half a joint's range), as a smooth
    # bound ``b * tanh(c / b)``; 0 leaves the correction unbounded
    prior_bound: float = 0.0
    # with a prior and history >= 1: the solver's commands of the actor's frames pass through a
    # learned filter, per joint, whose gains the noise estimate sets (leading the servo on a clean
    # stream, smoothing a noisy one): PriorFilter (docs/phase2.md, "Solver prior")
    prior_filter: bool = False
    # with a prior: the network's correction of the (filtered) solver command (false: the
    # filtered solver alone)
    prior_correction: bool = True
    # with a prior and noise_input: the correction applied in proportion to the noise estimate,
    # none below this many cm, all of it from twice it on (0: always all of it); on a clean
    # stream the actor is then the filtered solver (PriorResidual, docs/phase2.md); inert
    # without noise_input
    prior_gate: float = 0.0
    # with a prior: the network's output is the command itself where the gate opens (a free
    # keypoint actor on a noisy stream, the filtered solver on a clean one) instead of a
    # correction of the solver's command (PriorResidual)
    prior_replace: bool = False
    # with a prior (a correction, not prior_replace): the correction scaled by how familiar the
    # solver's command is to the training frames' (this many k-means prototypes of them; 0:
    # off), so that on poses the network never saw the actor is the (filtered) solver
    # (PoseFamiliarity, docs/phase2.md, "Familiar poses")
    prior_familiar: int = 0
    # the actor reads how noisy the skeleton stream is (c3po.envs.sensor_noise), so that it can
    # smooth a noisy sensor's commands and lead a clean one's (direct-gradient keypoint actors)
    noise_input: bool = False
    # the mean action of this many actors of these options, each trained from a seed of its own
    # (the run's seed, + 1, ...; direct-gradient actors): ActorMean, docs/phase2.md, "Ensemble"
    ensemble: int = 1
