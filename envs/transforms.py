"""TorchRL transforms of the phase-2 environment (paper Sec. IV-C, Fig. 4).

Each one works at reset as well as at step, declares what it adds in the specs, and can also be
called on a plain TensorDict (``transform(td)``), which is how the inference path of
:func:`c3po.envs.factory.make_inference` reuses them frame by frame.

- :class:`SkeletonEncoding`: frozen rho_s: ``"skeleton"`` -> ``"z_skel"`` (the actor's input)
  and ``"skeleton_filtered"`` = psi_s(rho_s(x)) (the reward's filtering path).
- :class:`SkeletonReward`: re-scores ``("next", "reward")`` against another skeleton entry
  (``"skeleton_filtered"``), with the environment's reward lag.
- :class:`CyclicState`: the cyclic critic's input ``[z_skel_t, rho_r(q_t)]``.
- :class:`LatentActionDecoding`: the action side: the policy's normalised robot latent is
  decoded by the frozen psi_r into joint targets (an inverse transform).
- :class:`DiscountedReturnScaling`: reward divided by the running std of the discounted
  return (the authors' reward scaling).
- :class:`CommandSmoothing`: an optional low-pass filter on the joint commands (the authors
  smoothed the commands at evaluation only).

The frozen networks are private copies in eval mode with gradients off; ``train()`` on the
environment does not switch them back.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torch import nn
from torchrl.data import Composite, TensorSpec, Unbounded
from torchrl.envs import Transform
from torchrl.envs.transforms.rnd import RunningMeanStd

from c3po.envs.retarget import (
    ACTION_KEY,
    FRAME_KEY,
    KEYPOINTS_KEY,
    Q_KEY,
    REWARD_KEY,
    REWARD_LAGS,
    SKELETON_KEY,
    arm_reward,
)

if TYPE_CHECKING:
    from c3po.policies.networks import VAE
    from c3po.robots.robot import Robot

Z_SKEL_KEY = "z_skel"
FILTERED_KEY = "skeleton_filtered"
CYCLIC_KEY = "cyclic_state"


def frozen(module: nn.Module) -> nn.Module:
    """A private copy of ``module`` in eval mode with every parameter's gradient off."""
    module = copy.deepcopy(module).eval()
    module.requires_grad_(False)
    return module


def _param_like(module: nn.Module) -> torch.Tensor:
    return next(module.parameters())


class _FrozenVAE(Transform):
    """Holds one frozen VAE as ``self.vae`` and keeps it in eval mode."""

    def __init__(self, vae: VAE, **keys: list[NestedKey]) -> None:
        super().__init__(**keys)
        self.vae = frozen(vae)

    def train(self, mode: bool = True) -> _FrozenVAE:
        super().train(mode)
        self.vae.eval()
        return self

    def _to_vae(self, x: torch.Tensor) -> torch.Tensor:
        ref = _param_like(self.vae)
        return x.to(device=ref.device, dtype=ref.dtype)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Apply to a plain TensorDict (outside an environment)."""
        return self._call(tensordict)

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return self._call(tensordict_reset)


def encode_skeleton(
    vae: VAE, skeleton: torch.Tensor, *, sample: bool = False, cyclic: bool = False
) -> tuple[torch.Tensor, torch.Tensor]:
    """Skeletons ``[..., 25, 3]`` -> (``z_skel [..., 7]``, ``psi_s(rho_s(x)) [..., 25, 3]``):
    ``z_skel = rho_s(x)``, or ``rho_s(psi_s(rho_s(x)))`` with ``cyclic`` (see
    :class:`SkeletonEncoding`)."""
    flat = skeleton.reshape(*skeleton.shape[:-2], -1)
    z = vae.latent(flat, sample=sample)
    filtered = vae.decode(z)
    if cyclic:
        z = vae.latent(filtered, sample=sample)
    return z, filtered.reshape(skeleton.shape)


class SkeletonEncoding(_FrozenVAE):
    """Frozen rho_s on the aligned skeleton: writes ``"z_skel"`` and ``"skeleton_filtered"``.

    ``z_skel = rho_s(x)`` ``[..., 7]`` is the actor's observation (paper Sec. IV-C);
    ``skeleton_filtered = psi_s(z_skel)`` ``[..., 25, 3]`` is the denoised skeleton of the
    reward's filtering path. ``sample`` uses a reparameterised sample instead of the encoder
    mean (the authors' choice; it draws from the global torch generator). ``cyclic``: the
    cyclic path of phase 3 (paper Sec. IV-D), ``z_skel = rho_s(psi_s(rho_s(x)))``, the code of
    the reconstructed skeleton (``skeleton_filtered`` stays ``psi_s(rho_s(x))``).
    """

    def __init__(
        self,
        skeleton_vae: VAE,
        sample: bool = False,
        *,
        cyclic: bool = False,
        in_key: NestedKey = SKELETON_KEY,
        latent_key: NestedKey = Z_SKEL_KEY,
        filtered_key: NestedKey = FILTERED_KEY,
    ) -> None:
        super().__init__(skeleton_vae, in_keys=[in_key], out_keys=[latent_key, filtered_key])
        self.sample = bool(sample)
        self.cyclic = bool(cyclic)

    @torch.no_grad()
    def encode(self, skeleton: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``[..., 25, 3]`` -> (rho_s(x) ``[..., 7]``, psi_s(rho_s(x)) ``[..., 25, 3]``)."""
        z, filtered = encode_skeleton(
            self.vae, self._to_vae(skeleton), sample=self.sample, cyclic=self.cyclic
        )
        return z.to(skeleton.device), filtered.to(skeleton.device, skeleton.dtype)

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        z, filtered = self.encode(tensordict.get(self.in_keys[0]))
        tensordict.set(self.out_keys[0], z)
        tensordict.set(self.out_keys[1], filtered)
        return tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        x = observation_spec[self.in_keys[0]]
        batch = x.shape[:-2]
        observation_spec[self.out_keys[0]] = Unbounded(
            (*batch, self.vae.latent_dim), dtype=torch.float32, device=x.device
        )
        observation_spec[self.out_keys[1]] = Unbounded(x.shape, dtype=x.dtype, device=x.device)
        return observation_spec


class CyclicState(_FrozenVAE):
    """The cyclic critic's input ``"cyclic_state" = [z_skel_t, rho_r(q_t)]`` ``[..., 14]``.

    ``q_t`` is the measured joint state in the same observation (the result of the previous
    action), so the entry exists at reset and under ``("next", ...)`` and a bootstrapping value
    estimator can evaluate it at t+1 (paper Sec. IV-C: ``s_{t+1} = z^s_{t+1} u rho_r(x^rj_{t+1})``).
    Place it after :class:`SkeletonEncoding` and before any normalisation of ``"z_skel"``.
    """

    def __init__(
        self,
        robot_vae: VAE,
        sample: bool = False,
        *,
        latent_key: NestedKey = Z_SKEL_KEY,
        q_key: NestedKey = Q_KEY,
        out_key: NestedKey = CYCLIC_KEY,
    ) -> None:
        super().__init__(robot_vae, in_keys=[latent_key, q_key], out_keys=[out_key])
        self.sample = bool(sample)

    @torch.no_grad()
    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        z_skel = tensordict.get(self.in_keys[0])
        q = tensordict.get(self.in_keys[1])
        z_robot = self.vae.latent(self._to_vae(q), sample=self.sample).to(z_skel)
        tensordict.set(self.out_keys[0], torch.cat([z_skel, z_robot], dim=-1))
        return tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        z = observation_spec[self.in_keys[0]]
        size = z.shape[-1] + self.vae.latent_dim
        observation_spec[self.out_keys[0]] = Unbounded(
            (*z.shape[:-1], size), dtype=z.dtype, device=z.device
        )
        return observation_spec


class ActionDecoding:
    """What every action-side transform shares (mixed in before its ``Transform`` base): the
    policy's action is decoded to joint targets by :meth:`joints` (differentiable, defined by
    the subclass) on the way in; nothing flows outwards."""

    invertible = True

    def joints(self, action: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    @torch.no_grad()
    def decode(self, action: torch.Tensor) -> torch.Tensor:
        """The policy's action ``[..., a]`` -> clamped joint targets ``[..., n]`` (rad)."""
        return self.joints(action.float())

    def _inv_apply_transform(self, action: torch.Tensor) -> torch.Tensor:
        return self.decode(action)

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict  # the action only flows inwards

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return tensordict_reset

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """A plain TensorDict with its action decoded (what the environment would do), through
        the transform's public inverse (a shallow copy of ``tensordict``)."""
        return self.inv(tensordict)

    def transform_action_spec(self, action_spec: TensorSpec) -> TensorSpec:
        """The policy's action: ``Unbounded [..., action_dim]`` (a Gaussian policy)."""
        key = self.in_keys_inv[0]

        def leaf(spec: TensorSpec) -> TensorSpec:
            return Unbounded(
                (*spec.shape[:-1], self.action_dim), dtype=torch.float32, device=spec.device
            )

        if not isinstance(action_spec, Composite):
            return leaf(action_spec)
        if key in action_spec.keys(True, True):
            action_spec[key] = leaf(action_spec[key])
        return action_spec


class LatentActionDecoding(ActionDecoding, _FrozenVAE):
    """The action side: policy latent -> joint targets, by the frozen psi_r (an inverse transform).

    The policy's ``"action"`` ``[..., 7]`` is a robot latent in units of the phase-1 latent
    statistics: ``z = latent_mean + latent_std * action`` (so a unit Gaussian policy covers
    the robot-motion manifold from the start); ``psi_r(z)`` is clamped to the joint limits and
    handed to the base environment as its ``"action"`` ``[..., n]``. The outer action spec is
    ``Unbounded`` (the paper's policy is Gaussian).
    """

    def __init__(
        self,
        robot_vae: VAE,
        latent_mean: torch.Tensor,
        latent_std: torch.Tensor,
        robot: Robot,
        *,
        action_key: NestedKey = ACTION_KEY,
    ) -> None:
        super().__init__(
            robot_vae, in_keys=[], out_keys=[], in_keys_inv=[action_key], out_keys_inv=[action_key]
        )
        dim = self.vae.latent_dim
        mean = torch.as_tensor(latent_mean, dtype=torch.float32).reshape(-1)
        std = torch.as_tensor(latent_std, dtype=torch.float32).reshape(-1)
        if mean.shape != (dim,) or std.shape != (dim,):
            raise ValueError(
                f"latent_mean / latent_std: expected {dim} values each, "
                f"got {tuple(mean.shape)} and {tuple(std.shape)}"
            )
        if robot.n != self.vae.spec.in_dim:
            raise ValueError(
                f"robot VAE decodes {self.vae.spec.in_dim} joints but {robot.name} has {robot.n}"
            )
        self.register_buffer("latent_mean", mean)
        self.register_buffer("latent_std", std)
        self.register_buffer("low", robot.limits[:, 0].clone())
        self.register_buffer("high", robot.limits[:, 1].clone())

    @property
    def action_dim(self) -> int:
        """Size of the policy's action (the latent size)."""
        return int(self.vae.latent_dim)

    def joints(self, action: torch.Tensor) -> torch.Tensor:
        """Normalised latent ``[..., 7]`` -> clamped joint targets ``[..., n]`` (rad), with
        gradients (the direct-gradient actor trains through it)."""
        z = self.latent_mean + self.latent_std * self._to_vae(action)
        q = self.vae.decode(z)
        return torch.minimum(torch.maximum(q, self.low), self.high).to(action.device)


class SkeletonReward(Transform):
    """Recompute ``("next", "reward")`` (Eq. 6-7) against ``skeleton_key``, e.g. the filtered one.

    With lag 0 the robot keypoints after the step are scored against the entry of the frame the
    policy saw (the root of the step's input); with lag 1 against the next frame's entry (under
    ``"next"``). ``reward_lag=None`` takes the lag of the base :class:`RetargetEnv`, so both
    rewards pair frames the same way. Put it after :class:`SkeletonEncoding`.
    """

    def __init__(
        self,
        skeleton_key: NestedKey = FILTERED_KEY,
        reward_lag: int | None = None,
        *,
        keypoints_key: NestedKey = KEYPOINTS_KEY,
        reward_key: NestedKey = REWARD_KEY,
    ) -> None:
        if reward_lag is not None and reward_lag not in REWARD_LAGS:
            raise ValueError(f"reward_lag: expected 0, 1 or None, got {reward_lag!r}")
        super().__init__(in_keys=[skeleton_key, keypoints_key], out_keys=[reward_key])
        self._lag = reward_lag

    @property
    def reward_lag(self) -> int:
        if self._lag is None:
            parent = self.parent
            base = getattr(parent, "base_env", parent)
            if base is None or not hasattr(base, "reward_lag"):
                raise RuntimeError("SkeletonReward: reward_lag=None needs a RetargetEnv parent")
            self._lag = int(base.reward_lag)
        return self._lag

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        source = tensordict if self.reward_lag == 0 else next_tensordict
        skeleton = source.get(self.in_keys[0])
        keypoints = next_tensordict.get(self.in_keys[1])
        reward = next_tensordict.get(self.out_keys[0])
        value = arm_reward(skeleton, keypoints).unsqueeze(-1)
        next_tensordict.set(self.out_keys[0], value.to(reward))
        return next_tensordict

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict  # nothing to score at reset


class DiscountedReturnScaling(Transform):
    """Reward divided by the running std of the discounted return (the authors' scaling).

    Per environment ``R <- gamma * R + r`` (zeroed at resets and after a done); the running
    variance of ``R`` over all environments and steps (TorchRL's ``RunningMeanStd``, in the
    state dict) scales the reward: ``r / sqrt(var + eps)``, optionally clipped to ``+-clip``.
    :meth:`freeze` stops the statistics (evaluation). Put it last in the reward chain.
    """

    def __init__(
        self,
        gamma: float = 0.98,
        eps: float = 1e-8,
        clip: float | None = None,
        *,
        reward_key: NestedKey = REWARD_KEY,
    ) -> None:
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {gamma}")
        super().__init__(in_keys=[reward_key], out_keys=[reward_key])
        self.gamma = float(gamma)
        self.eps = float(eps)
        self.clip = None if clip is None else float(clip)
        self.stats = RunningMeanStd(shape=())
        self.frozen = False
        self._returns: torch.Tensor | None = None

    def freeze(self) -> DiscountedReturnScaling:
        """Stop updating the statistics."""
        self.frozen = True
        return self

    def unfreeze(self) -> DiscountedReturnScaling:
        """Resume updating the statistics."""
        self.frozen = False
        return self

    def carried_state(self) -> dict:
        """The running discounted return of each environment (its statistics are in the state
        dict); :meth:`load_carried_state` puts it back (resume)."""
        return {"returns": None if self._returns is None else self._returns.clone()}

    def load_carried_state(self, state: dict) -> None:
        returns = state["returns"]
        self._returns = None if returns is None else returns.clone()

    @property
    def scale(self) -> torch.Tensor:
        """The current divisor ``sqrt(var + eps)``."""
        return (self.stats.var + self.eps).sqrt()

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        reward = next_tensordict.get(self.in_keys[0])
        if self._returns is None or self._returns.shape != reward.shape:
            self._returns = torch.zeros_like(reward, dtype=torch.float32)
        returns = self._returns.to(reward.device) * self.gamma + reward.float()
        if not self.frozen:
            self.stats.update(returns.to(self.stats.var.device))
        scaled = reward / self.scale.to(reward.device, reward.dtype)
        if self.clip is not None:
            scaled = scaled.clamp(-self.clip, self.clip)
        done = next_tensordict.get("done", None)
        if done is not None:
            returns = torch.where(done.reshape(returns.shape), 0.0, returns)
        self._returns = returns
        next_tensordict.set(self.out_keys[0], scaled)
        return next_tensordict

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        if self._returns is not None:
            mask = tensordict.get("_reset", None) if tensordict is not None else None
            if mask is None:
                self._returns = torch.zeros_like(self._returns)
            else:
                self._returns = torch.where(
                    mask.reshape(self._returns.shape).to(self._returns.device),
                    0.0,
                    self._returns,
                )
        return tensordict_reset


class CommandSmoothing(Transform):
    """Low-pass filter on the joint commands: ``c_t = w * c_{t-1} + (1 - w) * a_t``.

    An action-side transform between :class:`LatentActionDecoding` and the base environment
    (list it *before* the decoding: inverse transforms run from the last to the first). The
    first command after a reset passes unchanged. ``previous_weight`` is ``w``.
    """

    invertible = True

    def __init__(self, previous_weight: float = 0.9, *, action_key: NestedKey = ACTION_KEY) -> None:
        if not 0.0 <= previous_weight < 1.0:
            raise ValueError(f"previous_weight must be in [0, 1), got {previous_weight}")
        super().__init__(
            in_keys=[], out_keys=[], in_keys_inv=[action_key], out_keys_inv=[action_key]
        )
        self.previous_weight = float(previous_weight)
        self._previous: torch.Tensor | None = None
        self._fresh: torch.Tensor | None = None  # [...] true where no command has passed yet

    def clear(self) -> None:
        """Forget the last command: the next one passes unchanged."""
        self._previous = None
        self._fresh = None

    def carried_state(self) -> dict:
        """The last command and the rows with none yet (resume)."""
        return {"previous": self._previous, "fresh": self._fresh}

    def load_carried_state(self, state: dict) -> None:
        self._previous, self._fresh = state["previous"], state["fresh"]

    def _inv_apply_transform(self, action: torch.Tensor) -> torch.Tensor:
        batch = action.shape[:-1]
        if self._previous is None or self._previous.shape != action.shape:
            self._previous = action.detach().clone()
            self._fresh = torch.ones(batch, dtype=torch.bool, device=action.device)
        w = self.previous_weight
        smoothed = w * self._previous.to(action) + (1.0 - w) * action
        out = torch.where(self._fresh.to(action.device)[..., None], action, smoothed)
        self._previous = out.detach().clone()
        self._fresh = torch.zeros_like(self._fresh)
        return out

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        if self._fresh is not None:
            mask = tensordict.get("_reset", None) if tensordict is not None else None
            if mask is None:
                self._fresh = torch.ones_like(self._fresh)
            else:
                self._fresh = self._fresh | mask.reshape(self._fresh.shape).to(self._fresh.device)
        return tensordict_reset


class FiniteCheck(Transform):
    """Stop at the first observation or reward that holds NaN or inf, naming its key.

    Checked at reset and at every step, before the policy sees the values, so a corrupt frame
    or a diverging network stops training with one line instead of a traceback from deep in
    the simulator (or, worse, silently).
    """

    def __init__(self, keys: list[NestedKey]) -> None:
        super().__init__(in_keys=[], out_keys=[])
        self.keys = list(keys)

    def _check(self, tensordict: TensorDictBase, where: str) -> TensorDictBase:
        from c3po.utils.errors import C3POError

        present = [(k, v) for k in self.keys if (v := tensordict.get(k, None)) is not None]
        if not present:
            return tensordict
        # one reduction and one read per step (one host synchronisation on a device); the
        # key is looked for only when something is wrong
        if bool(torch.stack([torch.isfinite(v).all() for _, v in present]).all()):
            return tensordict
        for key, value in present:
            if not torch.isfinite(value).all():
                rows = (~torch.isfinite(value.reshape(*tensordict.batch_size, -1))).any(-1)
                envs = torch.nonzero(rows.reshape(-1))[:, 0].tolist()
                name = "/".join(key) if isinstance(key, tuple) else key
                raise C3POError(
                    f"phase 2: non-finite values (NaN or inf) in {where} {name!r} of "
                    f"environment {envs[0]}; training stopped (check the data, or lower the "
                    "learning rates)"
                )
        return tensordict

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self._check(tensordict, "observation")

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return self._check(tensordict_reset, "observation")


class TeachingReward(Transform):
    """The phase-3 reward of Eq. 9-10 in place of the environment's (paper Sec. IV-D).

    ``("next", "reward") = exp(-max(e, 0))`` with ``e = ||f(q_{t+1}) - f(q_gt)|| + N(0, var)``:
    ``q_{t+1}`` the joint state after the action, ``q_gt`` the taught joints of the frame the
    policy saw (``"frame_id"``, a row of ``q_taught``), ``f = rho_r`` (the frozen robot encoder
    mean, ``robot_vae`` given: the paper's latent reward) or the identity (None: the joint-space
    reward), on the joints of ``joints`` only (``[n]`` bool; None: all). The noise draws from its
    own generator (``seed``).
    """

    def __init__(
        self,
        q_taught: torch.Tensor,
        robot_vae: VAE | None,
        *,
        joints: torch.Tensor | None = None,
        noise_var: float = 1e-3,
        seed: int | None = None,
    ) -> None:
        super().__init__(in_keys=[], out_keys=[])
        q_taught = torch.as_tensor(q_taught, dtype=torch.float32)
        self.vae = None if robot_vae is None else frozen(robot_vae)
        self.joints = None if joints is None else torch.as_tensor(joints, dtype=torch.bool)
        self.noise_var = float(noise_var)
        self.generator = torch.Generator()
        if seed is not None:
            self.generator.manual_seed(int(seed))
        with torch.no_grad():
            self.register_buffer("target", self._space(q_taught))

    @torch.no_grad()
    def _space(self, q: torch.Tensor) -> torch.Tensor:
        if self.vae is None:
            return q if self.joints is None else q[..., self.joints]
        ref = _param_like(self.vae)
        return self.vae.latent(q.to(ref), sample=False)

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        from c3po.objectives.teaching import teaching_reward

        rows = tensordict.get(FRAME_KEY).reshape(-1).cpu()
        q = next_tensordict.get(Q_KEY)
        pred = self._space(q.reshape(-1, q.shape[-1]))
        reward = teaching_reward(pred, self.target[rows], self.noise_var, self.generator)
        next_tensordict.set(REWARD_KEY, reward.reshape(*q.shape[:-1], 1).to(q))
        return next_tensordict
