"""A trained phase-2 or phase-3 policy as a retargeting method, and how one is loaded.

Training writes ``phase1.pt`` and ``phase2.pt`` (or ``phase3.pt``); :func:`load_policy` reads a
run folder and :func:`policy_from_state` an inference state (:func:`policy_state`, the format a
shipped policy of :mod:`c3po.policies.pretrained` has too) into a :class:`PolicyMethod`, the
same :class:`~c3po.baselines.base.Method` interface the baselines have. Evaluation,
``retarget``, ``stream`` and ``export`` load policies here, never through a phase runner.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch
from torch import nn

from c3po.baselines.base import Method
from c3po.envs.actor_io import PolicyIO
from c3po.envs.sensor_noise import SensorNoise
from c3po.policies.actor import actor_from_state
from c3po.utils.errors import C3POError
from c3po.utils.threads import torch_threads

if TYPE_CHECKING:
    from c3po.robots import Robot


class PolicyMethod(Method):
    """A trained phase-2 policy as a :class:`~c3po.baselines.base.Method`: aligned skeletons
    ``[T, 25, 3]`` -> joint targets ``[T, n]`` through the deterministic inference path.

    A per-frame actor is batched over the frames; one with a history
    (``phase2.model.history``) is batched over the frames of a call too (each frame's input
    holds the frames before it, :meth:`~c3po.envs.factory.RetargetPolicy.sequence`), its
    history kept between calls until :meth:`reset`; with a command filter it runs frame by
    frame. Closed-loop actors are :class:`ClosedLoopPolicyMethod`.
    """

    name = "policy"
    closed_loop = False

    def __init__(self, robot: Robot, inference: nn.Module, sim: str = "servo") -> None:
        from c3po.policies.solver_prior import prior_method

        super().__init__(robot)
        self.inference = inference
        self.io: PolicyIO = getattr(inference, "io", PolicyIO())
        # the solver whose commands the actor corrects (phase2.model.prior), run in the loop
        self.prior = prior_method(self.io.prior, robot) if self.io.has_prior else None
        # frame by frame (timed as it runs live) unless the history batches over time
        batched = getattr(inference, "batches_time", False)
        self.sequential = self.io.closed_loop or (self.io.history > 0 and not batched)
        self.sequential |= self.prior is not None and self.prior.sequential
        # the stream's noise estimate the actor reads (phase2.model.noise_input), causal
        self.noise = SensorNoise() if self.io.noise_input else None
        self.sim = sim

    def reset(self) -> None:
        self.inference.reset()
        if self.prior is not None:
            self.prior.reset()
        if self.noise is not None:
            self.noise.reset()

    def prior_commands(self, skeletons: torch.Tensor) -> torch.Tensor | None:
        """The solver prior's commands ``[T, n]`` for consecutive frames (None without one)."""
        return None if self.prior is None else self.prior.solve(skeletons).float()

    def inputs(self, skeletons: torch.Tensor) -> dict[str, torch.Tensor | None]:
        """What the actor is given beside the skeletons of consecutive frames ``[T, 25, 3]``:
        ``prior``, the solver's commands, and ``noise``, the stream's noise estimate (each
        None where the actor reads none); the solver and the estimator move on by ``T`` frames."""
        noise = None if self.noise is None else self.noise(skeletons)
        return {"prior": self.prior_commands(skeletons), "noise": noise}

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            given = self.inputs(skeletons)
            if self.io.history == 0 and not self.io.closed_loop:
                return self.inference(skeletons, **given)  # per frame: a batch of frames
            if getattr(self.inference, "batches_time", False):
                return self.inference.sequence(skeletons, **given)
            with torch_threads(1):  # one frame at a time: threads only spin (c3po.utils.threads)
                return torch.cat([
                    self.inference(skeletons[t : t + 1], **{
                        k: None if v is None else v[t : t + 1] for k, v in given.items()
                    })
                    for t in range(len(skeletons))
                ])  # fmt: skip


class ClosedLoopPolicyMethod(PolicyMethod):
    """A closed-loop policy (``phase2.model.closed_loop``): each frame's command depends on the
    measured joint state of the robot when the frame arrives.

    :meth:`act` is the closed-loop interface (one frame and the measured ``q``, the evaluation
    feeding the simulator's state back frame by frame). :meth:`solve` (skeletons only) plays
    its own copy of the simulator (``sim``, the training run's mode): the robot sees the rest
    pose at the first frame and starts at rest at its first command, as the evaluation's
    playback does, so the evaluation of its commands scores the same closed loop (without an
    evaluation low-pass filter, which it cannot see).
    """

    closed_loop = True

    def act(self, skeleton: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        """The command ``[n]`` for one aligned skeleton ``[25, 3]`` and the measured joint
        state ``q [n]`` (consecutive calls are consecutive frames until :meth:`reset`)."""
        x = torch.as_tensor(skeleton, dtype=torch.float32)
        if x.shape != (25, 3):
            raise ValueError(f"skeleton must be [25, 3], got {list(x.shape)}")
        q = torch.as_tensor(q, dtype=torch.float32).reshape(1, -1)
        if q.shape[-1] != self.robot.n:
            raise ValueError(f"q must hold {self.robot.n} joint values, got {q.shape[-1]}")
        with torch.no_grad():
            return self.inference(x[None], q, **self.inputs(x[None]))[0]

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        out = torch.empty(len(skeletons), self.robot.n)
        if len(skeletons) == 0:
            return out
        sim = self.robot.simulator(1, self.sim, 0)
        q = self.robot.rest.float()
        with torch_threads(1):
            for t in range(len(skeletons)):
                out[t] = self.act(skeletons[t], q)
                if t == 0:
                    sim.reset(q=out[:1])
                q = sim.step(out[t : t + 1])[0]
        return out


def make_policy_method(robot: Robot, inference: nn.Module, sim: str = "servo") -> PolicyMethod:
    """:class:`PolicyMethod` or, for a closed-loop actor, :class:`ClosedLoopPolicyMethod`."""
    io: PolicyIO = getattr(inference, "io", PolicyIO())
    cls = ClosedLoopPolicyMethod if io.closed_loop else PolicyMethod
    return cls(robot, inference, sim=sim)


#: The entries of a phase-1 checkpoint's state the deployed policy needs (the two VAEs and the
#: robot latent's statistics; the optimisers and the rng of a partial checkpoint are not).
PHASE1_INFERENCE_KEYS = ("skeleton_vae", "robot_vae", "latent", "robot_latent_mean",
                         "robot_latent_std")  # fmt: skip
#: The entries of a phase-2 checkpoint's state the deployed policy needs (the actor's weights,
#: sizes and options, the observation statistics, a phase-3 actor's kept phase-2 actor; not
#: the critic, the optimiser, the rng).
PHASE2_INFERENCE_KEYS = ("policy", "actor_in", "action_dim", "model", "obs_norm", "standardize",
                         "sim", "kept")  # fmt: skip


def policy_state(phase1: dict[str, Any], phase2: dict[str, Any]) -> dict[str, Any]:
    """The inference state of a policy: what :func:`policy_from_state` reads, taken from the
    states of a run's ``phase1.pt`` and ``phase2.pt`` (the one format a run folder and a
    packaged pretrained policy, :mod:`c3po.policies.pretrained`, are both read through)."""
    missing = [k for k in ("skeleton_vae", "robot_vae", "robot_latent_mean", "robot_latent_std")
               if k not in phase1]  # fmt: skip
    missing += [k for k in ("policy", "actor_in", "action_dim", "model") if k not in phase2]
    if missing:
        raise C3POError(f"policy state: the checkpoints lack {missing[0]!r}")
    state = {k: phase1[k] for k in PHASE1_INFERENCE_KEYS if k in phase1}
    state.update({k: phase2[k] for k in PHASE2_INFERENCE_KEYS if k in phase2})
    return state


def policy_from_state(state: dict[str, Any], robot: Robot) -> PolicyMethod:
    """The deployed policy of an inference state (:func:`policy_state`) for ``robot``: the
    frozen VAEs, the actor with the input and action it was trained with (``phase2.model``),
    its observation statistics, through :func:`c3po.envs.factory.make_inference`."""
    from c3po.envs.factory import make_inference
    from c3po.policies.phase1_models import phase1_models

    policy, _ = actor_from_state(state)
    io = PolicyIO.of(state["model"])
    inference = make_inference(phase1_models(state), robot, policy, state.get("obs_norm"), io=io)
    return make_policy_method(robot, inference, sim=state.get("sim", "servo"))


def latest_policy_phase(run_dir: str | Path) -> int:
    """The phase whose policy a run folder deploys: 3 when it holds ``phase3.pt`` (the
    fine-tuned policy), else 2."""
    return 3 if (Path(run_dir) / "phase3.pt").is_file() else 2


def load_policy(run_dir: str | Path, robot: Robot, phase: int | None = None) -> PolicyMethod:
    """The policy of a run folder (its ``phase1.pt`` and ``phase2.pt``, or ``phase3.pt``: the
    fine-tuned policy, in the same format; all checked to belong to ``robot``), with the actor
    input and action it was trained with. ``phase`` None: :func:`latest_policy_phase`."""
    from c3po.policies.checkpoint import load_checkpoint

    run_dir = Path(run_dir)
    phase = latest_policy_phase(run_dir) if phase is None else int(phase)
    checks = {"robot": robot.name, "joint_names": robot.joint_names}
    phase2 = load_checkpoint(run_dir / f"phase{phase}.pt", kind=f"phase{phase}", **checks)
    phase1 = load_checkpoint(run_dir / "phase1.pt", kind="phase1", **checks)
    return policy_from_state(policy_state(phase1.state, phase2.state), robot)


def policy_method(run_dir: str | Path, robot: Robot) -> Method:
    """Entry point of the evaluation's ``policy`` method."""
    return load_policy(run_dir, robot)
