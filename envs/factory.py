"""The one place that assembles the phase-2 environment, for training and for evaluation.

:func:`make_env` builds the base :class:`RetargetEnv` and its transform chain; evaluation
builds its environment with the same function (frozen statistics, no shuffling), and
:func:`make_inference` runs the same transform objects' code on single frames, so the paths
cannot drift apart. The chain, in order:

1. :class:`SkeletonEncoding` -> ``"z_skel"``, ``"skeleton_filtered"``;
2. :class:`SkeletonReward` (``reward_skeleton="filtered"``): the reward of Eq. 6-7 against
   psi_s(rho_s(x)) instead of the raw skeleton (paper Sec. IV-C, the filtering path);
3. :class:`CyclicState` (``critic="cyclic"``) -> ``"cyclic_state"``;
4. :class:`~c3po.envs.actor_io.ActorObservation` (any actor other than the paper's, see
   :class:`~c3po.envs.actor_io.PolicyIO`) -> ``"actor_obs"``: keypoints, history, ``q``;
5. ``VecNormV2`` (``normalize_obs``): running normalisation, in place, of the actor input and
   the critic input, statistics pooled over the N environments;
6. :class:`DiscountedReturnScaling` (``reward_scaling``);
7. :class:`CommandSmoothing` (``command_filter``): low-pass filter on the joint commands;
8. the action decoding of ``io.action``: :class:`LatentActionDecoding` (the paper: a
   normalised robot latent -> joints), ``JointActionDecoding`` or ``ResidualActionDecoding``.

:func:`make_eval_env` is :func:`make_env` with the evaluation settings (paper Table II): one
stream in the order given (pass the test frames class-interleaved), frozen statistics, no
reward scaling.

Keys for the networks (see :func:`policy_keys`): the paper's actor reads :data:`ACTOR_KEY`
(``"z_skel"`` ``[N, 7]``), every other ``"actor_obs"`` (``PolicyIO.key``); the critic reads ``"z_skel"`` (``acyclic``) or
``"cyclic_state"`` ``[N, 14]`` (``cyclic``); the action is ``"action"`` ``[N, 7]``,
``Unbounded`` (for a Gaussian PPO policy, paper Sec. III and V); one unit of it is one
phase-1 latent std around the latent mean.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.envs import Compose, ObservationNorm, TransformedEnv, VecNormV2
from torchrl.envs.utils import ExplorationType, set_exploration_type

from c3po.envs.actor_io import (
    ACTOR_OBS_KEY,
    PRIOR_KEY,
    ActorObservation,
    PolicyIO,
    make_action_decoding,
)
from c3po.envs.retarget import ACTION_KEY, Q_KEY, REWARD_KEY, SKELETON_KEY, RetargetEnv
from c3po.envs.sensor_noise import NOISE_KEY
from c3po.envs.transforms import (
    CYCLIC_KEY,
    FILTERED_KEY,
    Z_SKEL_KEY,
    CommandSmoothing,
    CyclicState,
    DiscountedReturnScaling,
    FiniteCheck,
    SkeletonEncoding,
    SkeletonReward,
)

if TYPE_CHECKING:
    from c3po.policies.phase1_models import Phase1Models
    from c3po.robots.robot import Robot

CRITICS: tuple[str, ...] = ("acyclic", "cyclic")
REWARD_SKELETONS: tuple[str, ...] = ("raw", "filtered")
ACTOR_KEY = Z_SKEL_KEY
CRITIC_KEYS: dict[str, str] = {"acyclic": Z_SKEL_KEY, "cyclic": CYCLIC_KEY}
OBS_NORM_DECAY = 0.9999
OBS_NORM_EPS = 1e-4
# VecNormV2's (and its subclass's) note that batched environments are experimental
_BATCHED_NORM_WARNING = "Support of (VecNormV2|LeanVecNorm) for containers"


def critic_key(critic: str) -> str:
    """The critic's input key for a variant (``"acyclic"`` or ``"cyclic"``, paper Fig. 5)."""
    if critic not in CRITIC_KEYS:
        raise ValueError(f"critic: expected one of {CRITICS}, got {critic!r}")
    return CRITIC_KEYS[critic]


def policy_keys(critic: str, io: PolicyIO | None = None) -> dict[str, str]:
    """``{"actor": ..., "critic": ..., "action": ...}``: the keys the networks read and write."""
    actor = (io or PolicyIO()).key
    return {"actor": actor, "critic": critic_key(critic), "action": ACTION_KEY}


def _check(name: str, value: Any, allowed: tuple) -> None:
    if value not in allowed:
        raise ValueError(f"{name}: expected one of {allowed}, got {value!r}")


class LeanVecNorm(VecNormV2):
    """``VecNormV2`` (``reduce_batch_dims=True``, in place) with a leaner step: the same
    running statistics, update and normalisation, computed key by key on plain tensors instead
    of through TensorDict operations (a third of the cost of an environment step at N = 8,
    docs/bench.md). Its state, ``freeze``, sharing between processes and checkpoints are
    VecNormV2's: the step reads and updates the statistics VecNormV2 reports as its module
    state (``get_extra_state``, the live tensors), and falls back to VecNormV2's own step
    before they exist (the first reset initialises them), on missing keys and across devices."""

    def _step(self, tensordict, next_tensordict):
        stats = _stats(self)
        if not stats or not self.reduce_batch_dims or self.out_keys != self.in_keys:
            return super()._step(tensordict, next_tensordict)
        sep = self.SEP
        keys = [str(k) for k in self.in_keys]
        values = [next_tensordict.get(k, None) for k in keys]
        if any(
            v is None or v.device != stats[f"loc{sep}{k}"].device or not v.dtype.is_floating_point
            for k, v in zip(keys, values, strict=True)
        ):
            return super()._step(tensordict, next_tensordict)
        dims = tuple(range(next_tensordict.ndim))
        n = next_tensordict.batch_size.numel()
        with self.lock:
            for key, x in zip(keys, values, strict=True):
                loc, var = stats[f"loc{sep}{key}"], stats[f"var{sep}{key}"]
                count = stats[f"count{sep}{key}"]
                if not self.frozen:  # VecNormV2's stateful update with reduce_batch_dims
                    count += n
                    weight = 1 - self.decay**n if self.decay != 1.0 else n / count
                    var.lerp_(end=x.pow(2).mean(dim=dims), weight=weight)
                    loc.lerp_(end=x.mean(dim=dims), weight=weight)
                # VecNormV2's normalisation
                if self.decay < 1.0:
                    correction = (1 - (count * math.log(self.decay)).exp()).to(x.dtype)
                else:
                    correction = 1
                centred_var = (var - loc.pow(2)) / correction
                scale = centred_var.sqrt().clamp_min(self.eps)
                next_tensordict.set(key, (x - loc / correction) / scale)
        return next_tensordict


def _stats(norm: VecNormV2) -> dict:
    """VecNormV2's running statistics as its module state reports them (the live tensors, keyed
    ``loc.-|-.<key>``, ``var...``, ``count...``); empty before they exist."""
    return norm.get_extra_state() if bool(norm.initialized) else {}


def _obs_norm(
    keys: list[str], state: dict | None, decay: float, shared: dict | None = None
) -> VecNormV2:
    if state is not None:
        keys = list(state["keys"])
        decay = float(state["decay"])
    kwargs = {} if shared is None else {"shared_data": shared["data"], "lock": shared["lock"]}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_BATCHED_NORM_WARNING, category=UserWarning)
        return LeanVecNorm(
            in_keys=keys, decay=decay, eps=OBS_NORM_EPS, reduce_batch_dims=True, **kwargs
        )


class TrainingEnv(TransformedEnv):
    """The phase-2 environment with its transform chain (:func:`make_env`), resumable: after
    :func:`restore_training_state` its next reset returns the saved last observation instead of
    starting new scenes, so a collector built on it continues the interrupted rollout stream."""

    _resume: TensorDictBase | None = None

    def resume_from(self, observation: TensorDictBase) -> None:
        """Make the next reset return ``observation`` (what a reset returns: the observations
        and done flags) and leave every state as it is."""
        self._resume = observation

    def reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        pending, self._resume = self._resume, None
        if pending is not None and tensordict is None:
            return pending.clone()
        return super().reset(tensordict, **kwargs)


def _parts(env: TransformedEnv) -> list:
    """The transforms of ``env``'s chain, in order."""
    transform = env.transform
    return list(transform) if isinstance(transform, Compose) else [transform]


def training_state(env: TransformedEnv, rollout: TensorDictBase) -> dict:
    """Everything the next step of ``env`` depends on after ``rollout`` (the collector's last
    batch ``[N, T]``), as plain tensors (``torch.load(weights_only=True)`` safe): the
    transforms' state dict (observation and reward-scaling statistics), the state they carry
    between steps (frame history, command smoothing, running return), the streams and
    simulators (:meth:`RetargetEnv.carried_state`, their generators included) and the last
    observation, which the next rollout starts from. :func:`restore_training_state` puts it
    back on an environment built with the same settings."""
    from torchrl.envs.utils import step_mdp

    last = step_mdp(rollout[..., -1], keep_other=False, exclude_reward=True)
    # what a reset returns (the update may have written values next to the observations)
    last = last.select(*env.observation_spec.keys(True, True), *env.done_keys, strict=False)
    return {
        "transform": _copied(env.transform.state_dict()),
        "carried": [
            _copied(t.carried_state()) if hasattr(t, "carried_state") else None for t in _parts(env)
        ],  # fmt: skip
        "base": _copied(env.base_env.carried_state()),
        "observation": _copied(last.to_dict()),
    }


def restore_training_state(env: TrainingEnv, state: dict) -> None:
    """Put :func:`training_state` back on ``env`` (resume): statistics, carried state, streams
    and simulators now; the saved last observation at the next reset (a collector's first)."""
    env.transform.load_state_dict(state["transform"])
    parts = _parts(env)
    if len(parts) != len(state["carried"]):
        raise ValueError("training state: the transform chain differs from the saved one")
    for transform, carried in zip(parts, state["carried"], strict=True):
        if carried is not None:
            transform.load_carried_state(carried)
    env.base_env.load_carried_state(state["base"])
    env.resume_from(TensorDict(state["observation"], batch_size=env.batch_size, device=env.device))


def make_env(
    robot: Robot,
    models: Phase1Models,
    frames: torch.Tensor | np.ndarray,
    scenes: torch.Tensor | np.ndarray,
    frame_index: torch.Tensor | np.ndarray | None = None,
    *,
    num_envs: int = 8,
    sim: str = "servo",
    reward_skeleton: str = "filtered",
    reward_lag: int = 0,
    critic: str = "cyclic",
    normalize_obs: bool = True,
    obs_norm_state: dict | None = None,
    obs_norm_shared: dict | None = None,
    obs_norm_decay: float = OBS_NORM_DECAY,
    frozen: bool = False,
    reward_scaling: bool = False,
    gamma: float = 0.98,
    command_filter: float | None = None,
    shuffle: bool = True,
    start_q: torch.Tensor | None = None,
    seed: int | None = None,
    device: torch.device | str = "cpu",
    io: PolicyIO | None = None,
    normalize_actor: bool = True,
    servo_randomization: Any = None,
) -> TransformedEnv:
    """The phase-2 environment with its transform chain (see the module docstring).

    Args:
        robot, models: the robot and its phase-1 networks (``load_phase1``).
        frames, scenes, frame_index: aligned skeletons ``[F, 25, 3]``, their scene ids and
            positions in their scenes (e.g. a prepared split's ``x``, ``scene``, ``frame``).
        num_envs, sim, reward_lag, shuffle, start_q, seed, device: see :class:`RetargetEnv`.
        reward_skeleton: ``"filtered"`` (paper) or ``"raw"``.
        critic: ``"cyclic"`` (paper) or ``"acyclic"``; decides the critic's input key.
        normalize_obs: running normalisation of the actor and critic inputs.
        obs_norm_state: statistics from :func:`obs_norm_state` to start from (resume,
            evaluation); they also fix the normalised keys and the decay.
        obs_norm_shared: the shared statistics of another environment (:func:`share_obs_norm`)
            to normalise with and update (collector workers; VecNormV2's ``shared_data`` and
            ``lock``).
        obs_norm_decay: memory of the running statistics (``VecNormV2``'s ``decay``).
        frozen: freeze every running statistic (evaluation); see :func:`set_frozen`.
        reward_scaling: divide the reward by the running std of the discounted return
            (discount ``gamma``); leave it off to report rewards.
        command_filter: weight of the previous joint command in a low-pass filter of the
            commands (None: no filter).
        io: the actor's input and action (:class:`~c3po.envs.actor_io.PolicyIO`; None: the
            paper's ``z_skel`` -> robot latent).
        normalize_actor: with ``normalize_obs``, normalise the actor's input too (off for an
            actor that standardises its own input, e.g. one warm-started from the
            direct-gradient actor); the critic's input is normalised either way.
        servo_randomization: each environment's servo perturbation drawn from these ranges
            at each reset and new scene (``phase2.env.servo_randomization``; see
            :class:`RetargetEnv`); None: the model's servo. Training only: evaluation
            environments never take it.
    """
    io = io or PolicyIO()
    _check("reward_skeleton", reward_skeleton, REWARD_SKELETONS)
    _check("critic", critic, CRITICS)
    base = RetargetEnv(
        robot, frames, scenes, frame_index, num_envs=num_envs, sim=sim, reward_lag=reward_lag,
        shuffle=shuffle, start_q=start_q, seed=seed, device=device,
        servo_randomization=servo_randomization,
    )  # fmt: skip
    chain: list = [SkeletonEncoding(models.skeleton, models.sample, cyclic=io.cyclic_input)]
    if reward_skeleton == "filtered":
        chain.append(SkeletonReward(FILTERED_KEY))
    if critic == "cyclic":
        chain.append(CyclicState(models.robot, models.sample))
    if not io.paper:
        chain.append(ActorObservation(io, robot, models.skeleton.latent_dim))
    norm = None
    keys = ([io.key] if normalize_actor else []) + ([CYCLIC_KEY] if critic == "cyclic" else [])
    if normalize_obs and keys:
        if obs_norm_state is not None and sorted(obs_norm_state["keys"]) != sorted(keys):
            raise ValueError(
                f"obs_norm_state: statistics of {list(obs_norm_state['keys'])} do not fit "
                f"critic={critic!r} (which normalises {keys})"
            )
        norm = _obs_norm(keys, obs_norm_state, obs_norm_decay, obs_norm_shared)
        chain.append(norm)
    checked = [SKELETON_KEY, Q_KEY, io.key] + ([CYCLIC_KEY] if critic == "cyclic" else [])
    chain.append(FiniteCheck([*checked, REWARD_KEY]))
    if reward_scaling:
        chain.append(DiscountedReturnScaling(gamma))
    if command_filter is not None:
        chain.append(CommandSmoothing(command_filter))  # runs after the decoding (inverse order)
    chain.append(make_action_decoding(io, models, robot))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_BATCHED_NORM_WARNING, category=UserWarning)
        env = TrainingEnv(base, Compose(*chain))
    if norm is not None and obs_norm_state is not None:
        norm.load_state_dict(_copied(obs_norm_state["state_dict"]))
    if frozen:
        set_frozen(env, True)
    return env


def make_eval_env(
    robot: Robot,
    models: Phase1Models,
    frames: torch.Tensor | np.ndarray,
    scenes: torch.Tensor | np.ndarray,
    frame_index: torch.Tensor | np.ndarray | None = None,
    *,
    obs_norm_state: dict | None = None,
    sim: str = "servo",
    reward_skeleton: str = "filtered",
    reward_lag: int = 0,
    critic: str | None = None,
    command_filter: float | None = None,
    num_envs: int = 1,
    start_q: torch.Tensor | None = None,
    seed: int | None = 0,
    device: torch.device | str = "cpu",
    io: PolicyIO | None = None,
) -> TransformedEnv:
    """:func:`make_env` for evaluation: scenes in the order given, statistics frozen.

    The observation normalisation is on exactly when the training run had it
    (``obs_norm_state`` from :func:`obs_norm_state`, None without); the reward is unscaled.
    ``critic=None`` takes the variant the statistics were gathered with (the critic's input
    is not needed to evaluate the actor, but it is normalised with the others).
    """
    io = io or PolicyIO()
    if critic is None:
        cyclic = obs_norm_state is not None and CYCLIC_KEY in obs_norm_state["keys"]
        critic = "cyclic" if cyclic else "acyclic"
    normalize_actor = obs_norm_state is None or io.key in obs_norm_state["keys"]
    return make_env(
        robot, models, frames, scenes, frame_index, num_envs=num_envs, sim=sim,
        reward_skeleton=reward_skeleton, reward_lag=reward_lag, critic=critic,
        normalize_obs=obs_norm_state is not None, obs_norm_state=obs_norm_state, frozen=True,
        reward_scaling=False, command_filter=command_filter, shuffle=False, start_q=start_q,
        seed=seed, device=device, io=io, normalize_actor=normalize_actor,
    )  # fmt: skip


def _find(env: TransformedEnv, kind: type) -> list:
    return [t for t in _parts(env) if isinstance(t, kind)]


def set_frozen(env: TransformedEnv, frozen: bool = True) -> None:
    """Freeze (evaluation) or unfreeze every running statistic of a :func:`make_env` env."""
    for t in _find(env, VecNormV2) + _find(env, DiscountedReturnScaling):
        if frozen:
            t.freeze()
        else:
            t.unfreeze()


def obs_norm_state(env: TransformedEnv) -> dict | None:
    """The observation statistics of a :func:`make_env` env (None without normalisation).

    A dict of tensors and plain values (``torch.save``-able): the normalised keys, the decay
    and ``VecNormV2``'s state dict. Pass it to :func:`make_env` or :func:`make_inference`.
    """
    found = _find(env, VecNormV2)
    if not found:
        return None
    norm = found[0]
    state = _copied(norm.state_dict())  # a snapshot: the live statistics keep moving
    return {"keys": [str(k) for k in norm.in_keys], "decay": norm.decay, "state_dict": state}


def share_obs_norm(env: TransformedEnv) -> dict | None:
    """The running statistics of a :func:`make_env` env moved to shared memory, for the
    environments of collector worker processes (``make_env(obs_norm_shared=...)``): one set of
    statistics that every worker updates and the training process reads (checkpoints,
    evaluation). None without normalisation.

    Returns ``{"data": TensorDict(loc=..., var=..., count=...), "lock": ...}``, VecNormV2's
    ``shared_data`` and ``lock``. The env's own transform loads the shared copy of its state
    (``load_state_dict``) and takes the lock, so it updates the same tensors. Statistics of no
    frame yet start from one reset of ``env``, as with a single-process collector, whose first
    reset does the same.
    """
    found = _find(env, VecNormV2)
    if not found:
        return None
    norm = found[0]
    counts = [v for k, v in _stats(norm).items() if k.startswith("count")]
    if not any(int(c) for c in counts):
        env.reset()
    state = _copied(norm.state_dict())
    data = TensorDict(state["_extra_state"]).unflatten_keys(VecNormV2.SEP).share_memory_()
    norm.load_state_dict(state)  # the same tensors, now in shared memory
    # a lock of the start method TorchRL's collectors use for their workers (spawn)
    norm.lock = torch.multiprocessing.get_context("spawn").Lock()
    return {"data": data, "lock": norm.lock}


def _copied(tree: Any) -> Any:
    """``tree`` with every tensor cloned (nested dicts of tensors, as in a state dict)."""
    if torch.is_tensor(tree):
        return tree.detach().clone()
    if isinstance(tree, dict):
        return type(tree)((k, _copied(v)) for k, v in tree.items())
    return tree


class RetargetPolicy(nn.Module):
    """Aligned skeletons ``[B, 25, 3]`` -> joint targets ``[B, n]``, frame by frame.

    The same path as the environment: :class:`SkeletonEncoding` -> the actor's input
    (:class:`~c3po.envs.actor_io.ActorObservation` for every actor but the paper's) -> its
    normalisation (``ObservationNorm`` from the training statistics) -> the actor, with
    deterministic actions -> the action decoding. Build it with :func:`make_inference`.

    With a history (``io.history > 0``) consecutive calls are consecutive frames (the batch
    rows are independent streams) until :meth:`reset`; a closed-loop actor
    (``io.closed_loop``) needs the measured joint state ``q [B, n]`` with every frame.
    """

    def __init__(
        self,
        encoding: SkeletonEncoding,
        obs_norm: ObservationNorm | None,
        actor: TensorDictModuleBase,
        decoding: nn.Module,
        smoothing: CommandSmoothing | None = None,
        observation: ActorObservation | None = None,
    ) -> None:
        super().__init__()
        self.encoding = encoding
        self.obs_norm = obs_norm
        self.actor = actor
        self.decoding = decoding
        self.smoothing = smoothing
        self.observation = observation

    @property
    def io(self) -> PolicyIO:
        """The actor's input and action options."""
        return PolicyIO() if self.observation is None else self.observation.io

    def reset(self) -> None:
        """Start a new sequence: the command filter (if any) forgets the last command and the
        history (if any) its frames."""
        if self.smoothing is not None:
            self.smoothing.clear()
        if self.observation is not None:
            self.observation.clear()

    @property
    def batches_time(self) -> bool:
        """True when :meth:`sequence` can take a whole open-loop sequence in one call."""
        return self.smoothing is None and not self.io.closed_loop

    @torch.no_grad()
    def sequence(
        self, skeletons: torch.Tensor, prior: torch.Tensor | None = None,
        noise: torch.Tensor | None = None,
    ) -> torch.Tensor:  # fmt: skip
        """Joint targets ``[T, n]`` for ``T`` consecutive frames ``[T, 25, 3]`` of one stream
        in one batched pass: the same values as ``T`` calls of :meth:`forward` on single frames
        (the history carried across calls until :meth:`reset`); open loop, without smoothing
        (:attr:`batches_time`). ``prior``: the solver's commands ``[T, n]`` of an actor with a
        solver prior (``io.prior``), ``noise``: the stream's noise estimate ``[T, 1]``
        (``io.noise_input``)."""
        if not self.batches_time:
            raise ValueError("sequence: a closed-loop or smoothed policy runs frame by frame")
        td = TensorDict({SKELETON_KEY: skeletons}, batch_size=skeletons.shape[:1])
        if prior is not None:
            td.set(PRIOR_KEY, torch.as_tensor(prior, dtype=torch.float32))
        if noise is not None:
            td.set(NOISE_KEY, torch.as_tensor(noise, dtype=torch.float32))
        td = self.encoding(td)
        if self.observation is not None:
            features = self.observation._features(td)
            td.set(ACTOR_OBS_KEY, self.observation.observe_sequence(features))
        if self.obs_norm is not None:
            td = self.obs_norm(td)
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            td = self.actor(td)
        return self.decoding(td).get(ACTION_KEY)

    @torch.no_grad()
    def forward(
        self, skeleton: torch.Tensor, q: torch.Tensor | None = None,
        prior: torch.Tensor | None = None, noise: torch.Tensor | None = None,
    ) -> torch.Tensor:  # fmt: skip
        """Joint targets ``[B, n]`` for one frame of ``B`` streams ``[B, 25, 3]``; ``q``: the
        measured joint state (closed loop), ``prior``: the solver's commands (``io.prior``),
        ``noise``: each stream's noise estimate ``[B, 1]`` (``io.noise_input``)."""
        values = {SKELETON_KEY: skeleton}
        if prior is not None:
            values[PRIOR_KEY] = torch.as_tensor(prior, dtype=torch.float32)
        if noise is not None:
            values[NOISE_KEY] = torch.as_tensor(noise, dtype=torch.float32)
        if q is not None:
            values[Q_KEY] = torch.as_tensor(q, dtype=torch.float32).reshape(
                *skeleton.shape[:-2], -1
            )
        td = TensorDict(values, batch_size=skeleton.shape[:-2])
        td = self.encoding(td)
        if self.observation is not None:
            td = self.observation(td)
        if self.obs_norm is not None:
            td = self.obs_norm(td)
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            td = self.actor(td)
        td = self.decoding(td)
        if self.smoothing is not None:
            td = self.smoothing.inv(td)
        return td.get(ACTION_KEY)


def make_inference(
    models: Phase1Models,
    robot: Robot,
    actor: TensorDictModuleBase,
    obs_norm_state: dict | None = None,
    command_filter: float | None = None,
    io: PolicyIO | None = None,
) -> RetargetPolicy:
    """The deployed retargeting map (see :class:`RetargetPolicy`).

    ``actor`` reads ``io.key`` and writes ``"action"`` (e.g. the ``ProbabilisticActor``
    trained on :func:`make_env`); ``obs_norm_state`` is :func:`obs_norm_state` of the training
    environment (None when it ran without normalisation; the actor's input is normalised when
    its key is among the statistics); ``command_filter`` as in :func:`make_env` (consecutive
    calls are consecutive frames; :meth:`RetargetPolicy.reset`); ``io`` the actor's input and
    action (None: the paper's).
    """
    io = io or PolicyIO()
    key = io.key
    encoding = SkeletonEncoding(models.skeleton, models.sample, cyclic=io.cyclic_input)
    norm = None
    if obs_norm_state is not None and key in obs_norm_state["keys"]:
        running = _obs_norm([], obs_norm_state, OBS_NORM_DECAY)
        with warnings.catch_warnings():  # a standalone copy: nothing to share between workers
            warnings.filterwarnings("ignore", message="VecNorm wasn't initialized")
            running.load_state_dict(_copied(obs_norm_state["state_dict"]))
        norm = ObservationNorm(
            loc=running.loc[key].clone(),
            scale=running.scale[key].clone(),
            in_keys=[key],
            standard_normal=True,
            eps=running.eps,
        )
    observation = None
    if not io.paper:
        observation = ActorObservation(io, robot, models.skeleton.latent_dim)
    decoding = make_action_decoding(io, models, robot)
    smoothing = None if command_filter is None else CommandSmoothing(command_filter)
    return RetargetPolicy(encoding, norm, actor, decoding, smoothing, observation)
