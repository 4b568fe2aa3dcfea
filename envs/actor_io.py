"""What the phase-2 actor sees and what its action means (the recipe's ``phase2.model`` options).

The paper's actor reads the 7-d skeleton latent and acts in the 7-d robot latent (Sec. IV-C).
:class:`PolicyIO` names the alternatives, and this module holds the transforms that implement
them, so the training environment (:func:`c3po.envs.factory.make_env`), the direct-gradient
trainer (:mod:`c3po.train.phase2`) and the deployed map (:func:`c3po.envs.factory.make_inference`)
run the same code:

- actor input (``actor_input``): ``z_skel`` (rho_s(x), the paper), ``keypoints`` (the six aligned
  arm keypoints of the raw skeleton, 18 numbers), ``filtered_keypoints`` (those of
  psi_s(rho_s(x)), the skeleton VAE's reconstruction, i.e. through the learned pose prior) or
  ``keypoints_hands`` (the arm keypoints, then the neck, head, hands, hand tips and thumbs:
  42 numbers; what phase 3 needs to read the wrists and the head);
- temporal context (``history = k``): the inputs of the last k frames too, newest first;
- closed loop (``closed_loop``): the measured joint state ``q_t`` too, as offsets from the rest
  pose in units of :func:`joint_scale`;
- action (``action``): ``latent`` (:class:`~c3po.envs.transforms.LatentActionDecoding`),
  ``joints`` (:class:`JointActionDecoding`) or ``residual`` (:class:`ResidualActionDecoding`);
- solver prior (``prior``, joint actions): a per-frame solver's command for each frame (the
  closed-form ``analytic`` solver, mink ``ik``, or ``auto``: analytic where the robot has it),
  given to the actor as ``"prior_q"`` by whoever runs the solver (the deployed policy, the
  direct trainer); its joint features lead each frame's input and the actor's output is added
  to them (:class:`~c3po.policies.actor.PriorResidual`): the actor starts as the solver and
  learns what the solver lacks (leading the servo's lag, the sensor's noise). A pair ``A+B``
  (``analytic+ik``, ``analytic+ik_reseeded``) corrects ``A``'s command and reads ``B``'s
  beside it (``"prior_q"`` is then ``[..., 2n]``, A's block first), so the actor can learn
  per frame where the second solver is the better guide;
- sensor noise (``noise_input``): how noisy the skeleton stream is
  (:class:`~c3po.envs.sensor_noise.SensorNoise`, a causal estimate from the arm keypoints' third
  differences), given as ``"sensor_noise"`` by the deployed policy and the direct trainer and
  appended to each frame's input: a noisy stream needs its commands smoothed, a clean one led;
- unseen joints (``hold_unseen``, joint-space actions): the joints that move no arm keypoint
  (:func:`seen_joints`: NAO's head, wrist yaws and hands) get no reward signal in phase 2, so
  the joint and residual actions hold them at rest instead of commanding whatever the network
  outputs there; phase 3, whose reward sees them, frees them.

The history buffer (:class:`ActorObservation`) runs on across scene boundaries, as the streams
do: the environment never resets at a scene change and the evaluation feeds the method one
continuous, class-interleaved sequence without telling it where scenes end, so a deployed
policy cannot know either. After a reset the buffer is filled with the first frame.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Composite, Unbounded
from torchrl.envs import Transform

from c3po.data.skeleton import JOINT
from c3po.envs.retarget import ACTION_KEY, Q_KEY, SKELETON_KEY
from c3po.envs.sensor_noise import NOISE_KEY
from c3po.envs.transforms import FILTERED_KEY, Z_SKEL_KEY, ActionDecoding, LatentActionDecoding
from c3po.objectives.reward import arm_keypoints

if TYPE_CHECKING:
    from c3po.policies.networks import VAE
    from c3po.robots.robot import Robot

ACTOR_INPUTS: tuple[str, ...] = (
    "z_skel", "keypoints", "filtered_keypoints", "keypoints_hands", "solver",
)  # fmt: skip
ACTIONS: tuple[str, ...] = ("latent", "joints", "residual")
#: The solver priors ``phase2.model.prior`` names (c3po.policies.solver_prior; none: no prior).
PRIORS: tuple[str, ...] = (
    "none", "auto", "analytic", "ik", "ik_reseeded", "switched", "analytic+ik",
    "analytic+ik_reseeded",
)  # fmt: skip
ACTOR_OBS_KEY = "actor_obs"
#: The solver prior's joint command ``[..., n]`` (``prior``; ``[..., 2n]`` for a pair), set by
#: the caller of the actor.
PRIOR_KEY = "prior_q"
#: The residual action's joint correction, in units of :func:`joint_scale` per action unit.
RESIDUAL_GAIN = 0.25
KEYPOINT_DIM = 18  # six arm keypoints x 3
#: The skeleton joints ``keypoints_hands`` adds to the arm keypoints: what the wrists' rotation
#: and the head's direction can be read from (neck, head, each hand, hand tip and thumb).
DETAIL_JOINTS: tuple[str, ...] = (
    "Neck", "Head", "HandLeft", "HandTipLeft", "ThumbLeft", "HandRight", "HandTipRight",
    "ThumbRight",
)  # fmt: skip
DETAIL_DIM = 3 * len(DETAIL_JOINTS)
_DETAIL_INDEX = [JOINT[name] for name in DETAIL_JOINTS]


@dataclasses.dataclass(frozen=True)
class PolicyIO:
    """The actor's input and action options (the paper's: ``z_skel``, ``latent``, 0, False;
    ``hold_unseen`` only acts on joint-space actions; ``cyclic_input`` encodes the skeleton's
    reconstruction, ``z_skel = rho_s(psi_s(rho_s(x)))``, the paper's phase-3 input)."""

    actor_input: str = "z_skel"
    action: str = "latent"
    history: int = 0
    closed_loop: bool = False
    hold_unseen: bool = True
    cyclic_input: bool = False
    prior: str = "none"
    noise_input: bool = False

    def __post_init__(self) -> None:
        if self.actor_input not in ACTOR_INPUTS:
            raise ValueError(
                f"actor_input: expected one of {ACTOR_INPUTS}, got {self.actor_input!r}"
            )
        if self.action not in ACTIONS:
            raise ValueError(f"action: expected one of {ACTIONS}, got {self.action!r}")
        if int(self.history) != self.history or self.history < 0:
            raise ValueError(f"history: expected an integer >= 0, got {self.history!r}")
        if self.prior not in PRIORS:
            raise ValueError(f"prior: expected one of {PRIORS}, got {self.prior!r}")
        if self.has_prior and (self.action != "joints" or self.actor_input == "z_skel"):
            raise ValueError(
                f"prior: a solver prior needs action=joints and a keypoint input, got "
                f"{self.action!r}, {self.actor_input!r}"
            )
        if self.actor_input == "solver" and not self.has_prior:
            raise ValueError("actor_input=solver: the actor sees a solver's commands: set prior")
        if self.noise_input and self.actor_input == "z_skel":
            raise ValueError("noise_input: needs a keypoint or solver input, not z_skel")

    @classmethod
    def of(cls, model: Any) -> PolicyIO:
        """The options of a ``ModelConfig`` (or any object with those attributes; absent
        attributes, as in checkpoints made before the options existed, take the defaults)."""
        if isinstance(model, dict):
            names = {f.name for f in dataclasses.fields(cls)}
            return cls(**{k: v for k, v in model.items() if k in names})
        return cls(**{f.name: getattr(model, f.name, f.default) for f in dataclasses.fields(cls)})

    @property
    def has_prior(self) -> bool:
        """True when the actor corrects a solver's command (``prior``)."""
        return self.prior != "none"

    @property
    def prior_solvers(self) -> tuple[str, ...]:
        """The solvers whose commands the actor reads (the one it corrects first; none without
        a prior)."""
        return tuple(self.prior.split("+")) if self.has_prior else ()

    @property
    def paper(self) -> bool:
        """True for the paper's actor (it reads ``"z_skel"`` itself, no extra transform)."""
        return self.actor_input == "z_skel" and self.history == 0 and not self.closed_loop

    @property
    def reads_encoder(self) -> bool:
        """True when the actor's input needs the skeleton VAE (``z_skel``, its reconstruction);
        the keypoint inputs read the aligned skeleton itself."""
        return self.actor_input in ("z_skel", "filtered_keypoints")

    @property
    def key(self) -> str:
        """The observation key the actor reads."""
        return Z_SKEL_KEY if self.paper else ACTOR_OBS_KEY

    def frame_dim(self, latent_dim: int, n_joints: int = 0) -> int:
        """Size of one frame's input (before history and ``q``; a prior's ``n_joints`` per
        solver first, the sensor's noise last)."""
        if self.actor_input == "z_skel":
            return latent_dim
        noise = 1 if self.noise_input else 0
        prior = n_joints * len(self.prior_solvers)
        if self.actor_input == "solver":
            return prior + noise
        detail = DETAIL_DIM if self.actor_input == "keypoints_hands" else 0
        return prior + KEYPOINT_DIM + detail + noise

    def input_dim(self, latent_dim: int, n_joints: int) -> int:
        """Size of the actor's input."""
        return self.frame_dim(latent_dim, n_joints) * (1 + self.history) + (
            n_joints if self.closed_loop else 0
        )

    def action_dim(self, latent_dim: int, n_joints: int) -> int:
        """Size of the actor's action."""
        return {"latent": latent_dim, "joints": n_joints, "residual": latent_dim + n_joints}[
            self.action
        ]


def joint_scale(robot: Robot) -> torch.Tensor:
    """Per-joint unit of the joint-space actions and of ``q`` in the actor's input: half the
    joint range ``[n]`` (so one unit spans from the middle of the range to a limit)."""
    lim = robot.limits.float()
    return (0.5 * (lim[:, 1] - lim[:, 0])).clamp_min(1e-3)


def seen_joints(robot: Robot, samples: int = 8, seed: int = 0) -> torch.Tensor:
    """Joints ``[n]`` (bool) that move at least one arm keypoint (LS, LE, LW, RS, RE, RW), i.e.
    that the arm reward of Eq. 6-7 sees: found from the kinematics' gradient at ``samples``
    random postures (deterministic by ``seed``), so it holds for any robot folder."""
    gen = torch.Generator().manual_seed(seed)
    with torch.enable_grad():
        q = robot.random_q(samples, generator=gen).float().requires_grad_(True)
        kp = robot.keypoints(q)
        (grad,) = torch.autograd.grad(kp.pow(2).sum() + kp.sum(), q)
    return grad.abs().sum(0) > 1e-9


def widened_columns(old: PolicyIO, new: PolicyIO, latent_dim: int, n_joints: int) -> list[int]:
    """The columns of ``new``'s actor input that hold ``old``'s, in ``old``'s order: the same
    input, or ``keypoints`` inside ``keypoints_hands`` (phase 3's widening: each frame's block
    keeps its order, the new inputs inserted before the noise estimate that ends it,
    :func:`frame_features`; a closed loop's ``q`` after the blocks)."""
    d_old, d_new = old.frame_dim(latent_dim, n_joints), new.frame_dim(latent_dim, n_joints)
    frames = old.history + 1
    tail = 1 if old.noise_input else 0
    block = list(range(d_old - tail)) + list(range(d_new - tail, d_new))
    cols = [j * d_new + c for j in range(frames) for c in block]
    rest = old.input_dim(latent_dim, n_joints) - frames * d_old
    return cols + [frames * d_new + i for i in range(rest)]


def q_features(q: torch.Tensor, rest: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    """The measured joint state as the actor sees it: ``(q - rest) / scale``; ``q [..., k n]``
    holds ``k`` joint vectors side by side (a solver pair's commands), each taken so."""
    n = rest.shape[-1]
    blocks = q.unflatten(-1, (q.shape[-1] // n, n))
    return ((blocks - rest.to(q)) / scale.to(q)).flatten(-2)


def stack_history(features: torch.Tensor, past: torch.Tensor) -> torch.Tensor:
    """This frame's ``features [..., d]`` before the ``past [..., k, d]`` frames' (newest
    first): ``[..., k + 1, d]``, the frames of the actor's input; its first ``k`` rows are the
    next frame's ``past``."""
    return torch.cat([features.unsqueeze(-2), past], -2)


def frame_features(
    actor_input: str,
    z: torch.Tensor,
    skeleton: torch.Tensor,
    filtered: torch.Tensor,
    prior: torch.Tensor | None = None,
    noise: torch.Tensor | None = None,
) -> torch.Tensor:
    """One frame's actor input ``[..., d]`` from rho_s(x) ``[..., 7]``, the aligned skeleton
    ``[..., 25, 3]`` and psi_s(rho_s(x)) ``[..., 25, 3]``; with a solver prior, its joint
    features (:func:`q_features` of the solver's command) lead the input; the sensor's noise
    ``[..., 1]`` (:mod:`c3po.envs.sensor_noise`), where given, ends it."""
    if actor_input == "z_skel":
        return z
    tail = [] if noise is None else [noise.to(skeleton)]
    if actor_input == "solver":
        if prior is None:
            raise ValueError("actor_input=solver: the actor needs the solver's commands")
        return torch.cat([prior.to(skeleton), *tail], -1)
    source = filtered if actor_input == "filtered_keypoints" else skeleton
    kp = arm_keypoints(source)
    parts = [kp.reshape(*kp.shape[:-2], KEYPOINT_DIM)]
    if actor_input == "keypoints_hands":
        detail = skeleton[..., _DETAIL_INDEX, :]
        parts.append(detail.reshape(*detail.shape[:-2], DETAIL_DIM))
    if prior is not None:
        parts.insert(0, prior.to(parts[0]))
    return torch.cat(parts + tail, -1)


class ActorObservation(Transform):
    """The actor's input ``"actor_obs"`` ``[..., d (1 + k) (+ n)]``: this frame's features, the
    last ``k`` frames' (newest first) and, closed loop, the measured ``q`` (see the module
    docstring). Stateful: it keeps the last ``k + 1`` frames' features per batch row; a reset
    (all rows, or the rows of ``"_reset"``) and :meth:`clear` forget them. Place it after
    :class:`~c3po.envs.transforms.SkeletonEncoding` and before any normalisation of
    ``"z_skel"``.
    """

    def __init__(self, io: PolicyIO, robot: Robot, latent_dim: int) -> None:
        super().__init__(
            in_keys=[Z_SKEL_KEY, SKELETON_KEY, FILTERED_KEY, Q_KEY], out_keys=[ACTOR_OBS_KEY]
        )
        self.io = io
        self.latent_dim = int(latent_dim)
        self.register_buffer("rest", robot.rest.float().clone())
        self.register_buffer("scale", joint_scale(robot))
        self._frames: torch.Tensor | None = None  # [..., k + 1, d]: the last input, newest first
        self._fresh: torch.Tensor | None = None  # [...] rows whose history starts again

    @property
    def dim(self) -> int:
        return self.io.input_dim(self.latent_dim, int(self.rest.shape[0]))

    def clear(self) -> None:
        """Forget the history: the next frame fills it."""
        self._frames, self._fresh = None, None

    def carried_state(self) -> dict:
        """The history of each row and the rows whose history starts again (resume)."""
        return {"frames": self._frames, "fresh": self._fresh}

    def load_carried_state(self, state: dict) -> None:
        self._frames, self._fresh = state["frames"], state["fresh"]

    def observe(
        self, features: torch.Tensor, q: torch.Tensor | None, push: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Append this frame's ``features [..., d]`` to the history and return the input.

        ``push`` (``[...]`` bool, None: all) names the rows whose frame is new; the others
        keep their history and input (a partial reset re-reads the rows it did not reset).
        """
        k = self.io.history
        parts = [features]
        if k:
            batch = features.shape[:-1]
            if self._frames is None or self._frames.shape[:-2] != batch:
                self._frames = features.detach().unsqueeze(-2).expand(*batch, k + 1, -1).clone()
                self._fresh = torch.zeros(batch, dtype=torch.bool, device=features.device)
            frames = self._frames.to(features)
            fresh = self._fresh.to(features.device)
            new = stack_history(features, frames[..., :-1, :])
            new = torch.where(fresh[..., None, None], features.unsqueeze(-2).expand_as(new), new)
            if push is not None:
                push = push.reshape(batch).to(features.device)
                new = torch.where(push[..., None, None], new, frames)
                fresh = fresh & ~push
            else:
                fresh = torch.zeros_like(fresh)
            self._frames, self._fresh = new.detach(), fresh
            parts = [new.flatten(-2)]
        if self.io.closed_loop:
            if q is None:
                raise ValueError("closed_loop: the actor needs the measured joint state q")
            parts.append(q_features(q.to(features), self.rest, self.scale))
        return torch.cat(parts, -1)

    def observe_sequence(self, features: torch.Tensor) -> torch.Tensor:
        """:meth:`observe` for ``T`` consecutive frames of ONE stream at once (open loop):
        ``features [T, d]`` -> inputs ``[T, d (1 + k)]``, the same values as ``T`` calls of
        :meth:`observe` on ``features[t : t + 1]``, and the same history kept afterwards."""
        if self.io.closed_loop:
            raise ValueError("closed_loop: the actor needs the measured joint state every frame")
        k = self.io.history
        if k == 0 or len(features) == 0:
            return features
        fresh = self._frames is None or self._frames.shape[:-2] != (1,) or bool(self._fresh.any())
        if fresh:
            past = features[:1].expand(k, -1)
        else:
            past = self._frames[0, :k].to(features).flip(0)  # oldest first
        ext = torch.cat([past, features], 0)  # [T + k, d]
        windows = ext.unfold(0, k + 1, 1)  # [T, d, k + 1]: ext[t .. t + k], oldest first
        inputs = windows.flip(-1).transpose(-1, -2).flatten(-2)  # newest first
        self._frames = ext[-(k + 1) :].flip(0).unsqueeze(0).detach().clone()
        self._fresh = torch.zeros(1, dtype=torch.bool, device=features.device)
        return inputs

    def _features(self, tensordict: TensorDictBase) -> torch.Tensor:
        prior = None
        if self.io.has_prior:
            if PRIOR_KEY not in tensordict.keys():
                raise ValueError(
                    f"prior={self.io.prior}: the actor needs the solver's {PRIOR_KEY!r}"
                )
            prior = q_features(tensordict.get(PRIOR_KEY).float(), self.rest, self.scale)
        noise = None
        if self.io.noise_input:
            if NOISE_KEY not in tensordict.keys():
                raise ValueError(f"noise_input: the actor needs the stream's {NOISE_KEY!r}")
            noise = tensordict.get(NOISE_KEY).float()
        return frame_features(
            self.io.actor_input,
            tensordict.get(Z_SKEL_KEY),
            tensordict.get(SKELETON_KEY),
            tensordict.get(FILTERED_KEY),
            prior,
            noise,
        ).float()

    @torch.no_grad()
    def _call(self, tensordict: TensorDictBase, push: torch.Tensor | None = None) -> TensorDictBase:
        obs = self.observe(self._features(tensordict), tensordict.get(Q_KEY, None), push)
        tensordict.set(ACTOR_OBS_KEY, obs)
        return tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Apply to a plain TensorDict (one frame per batch row, in temporal order)."""
        return self._call(tensordict)

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        mask = tensordict.get("_reset", None) if tensordict is not None else None
        if self._fresh is None:
            return self._call(tensordict_reset)
        if mask is None:
            self._fresh = torch.ones_like(self._fresh)
            return self._call(tensordict_reset)
        mask = mask.reshape(self._fresh.shape).to(self._fresh.device)
        self._fresh = self._fresh | mask
        return self._call(tensordict_reset, push=mask)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        z = observation_spec[Z_SKEL_KEY]
        observation_spec[ACTOR_OBS_KEY] = Unbounded(
            (*z.shape[:-1], self.dim), dtype=torch.float32, device=z.device
        )
        return observation_spec


class _JointSpace:
    """Joint-space helpers shared by the joint and residual actions: rest pose, unit, limits."""

    def _joint_buffers(self, robot: Robot, free: torch.Tensor | None) -> None:
        self.register_buffer("rest", robot.rest.float().clone())
        self.register_buffer("scale", joint_scale(robot))
        self.register_buffer("low", robot.limits[:, 0].float().clone())
        self.register_buffer("high", robot.limits[:, 1].float().clone())
        # 1 for the joints the action moves, 0 for those held at rest (``hold_unseen``)
        gate = torch.ones(robot.n) if free is None else torch.as_tensor(free).float()
        self.register_buffer("gate", gate.clone())

    def _offset(self, a: torch.Tensor) -> torch.Tensor:
        """Joint offsets ``[..., n]`` from actions in joint units, held joints zeroed."""
        return self.scale.to(a) * self.gate.to(a) * a

    def _clamp(self, q: torch.Tensor) -> torch.Tensor:
        return torch.minimum(torch.maximum(q, self.low.to(q)), self.high.to(q))


class JointActionDecoding(_JointSpace, ActionDecoding, Transform):
    """``action = joints``: the action ``[..., n]`` is the joint targets as offsets from the
    rest pose in units of :func:`joint_scale`: ``q = clamp(rest + scale * a)``; the joints
    outside ``free`` (``[n]`` bool, None: all free) stay at rest whatever the action. An
    inverse transform, like :class:`~c3po.envs.transforms.LatentActionDecoding`."""

    def __init__(
        self, robot: Robot, *, free: torch.Tensor | None = None, action_key: NestedKey = ACTION_KEY
    ) -> None:
        super().__init__(
            in_keys=[], out_keys=[], in_keys_inv=[action_key], out_keys_inv=[action_key]
        )
        self._joint_buffers(robot, free)

    @property
    def action_dim(self) -> int:
        return int(self.rest.shape[0])

    def joints(self, action: torch.Tensor) -> torch.Tensor:
        """Action ``[..., n]`` -> clamped joint targets ``[..., n]`` (differentiable)."""
        return self._clamp(self.rest.to(action) + self._offset(action))


class ResidualActionDecoding(_JointSpace, LatentActionDecoding):
    """``action = residual``: the action ``[..., 7 + n]`` is a normalised robot latent (decoded
    by the frozen psi_r as in :class:`~c3po.envs.transforms.LatentActionDecoding`) followed by
    a joint-space correction in units of ``RESIDUAL_GAIN * joint_scale``:
    ``q = clamp(psi_r(mean + std * a[:7]) + gain * scale * a[7:])``. The latent keeps the
    posture on the learned manifold; the correction reaches what the 7-d latent cannot (on the
    joints of ``free``, None: all)."""

    def __init__(
        self,
        robot_vae: VAE,
        latent_mean: torch.Tensor,
        latent_std: torch.Tensor,
        robot: Robot,
        *,
        free: torch.Tensor | None = None,
        action_key: NestedKey = ACTION_KEY,
        gain: float = RESIDUAL_GAIN,
    ) -> None:
        super().__init__(robot_vae, latent_mean, latent_std, robot, action_key=action_key)
        self._joint_buffers(robot, free)
        self.gain = float(gain)

    @property
    def action_dim(self) -> int:
        return int(self.vae.latent_dim) + int(self.rest.shape[0])

    def joints(self, action: torch.Tensor) -> torch.Tensor:
        """Action ``[..., 7 + n]`` -> clamped joint targets ``[..., n]`` (differentiable)."""
        d = self.vae.latent_dim
        z = self.latent_mean + self.latent_std * self._to_vae(action[..., :d])
        posture = self.vae.decode(z).to(action)
        return self._clamp(posture + self.gain * self._offset(action[..., d:]))


def make_action_decoding(io: PolicyIO, models: Any, robot: Robot) -> Transform:
    """The action-side transform of ``io.action`` for a run's phase-1 ``models``."""
    free = seen_joints(robot) if io.hold_unseen else None
    if io.action == "joints":
        return JointActionDecoding(robot, free=free)
    args = (models.robot, models.robot_latent_mean, models.robot_latent_std, robot)
    if io.action == "residual":
        return ResidualActionDecoding(*args, free=free)
    return LatentActionDecoding(*args)
