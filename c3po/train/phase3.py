"""Phase 3: fine-tuning by direct teaching (paper Sec. IV-D, Eq. 9-11, Fig. 7; docs/phase3.md).

The phase-2 reward sees the four arm segments only, so the phase-2 policy never learned the
wrists or the head. Phase 3 fine-tunes it on taught postures (a ground-truth file,
:mod:`c3po.teach`: the simulated teacher's, or a recording from a real robot) with the reward of
Eq. 9-10 (:mod:`c3po.objectives.teaching`): the distance between the commanded posture and the
taught one in the robot latent space, ``||rho_r(q) - rho_r(q_gt)||`` (``phase3.reward=latent``,
the paper), or in joint space (``joint``, the predecessor TeachMe's, which the paper says
forgets more of the phase-2 skill).

The fine-tuning continues the run's phase-2 policy with the algorithm that trained it:

- ``ppo`` (the paper's recipes): TorchRL's ``ClipPPOLoss`` with phase 2's settings except the
  actor learning rate (``phase3.actor_lr``, 2e-4) and the rollout (``phase3.frames_per_batch``,
  256), on an environment that streams the taught frames (scene by scene, shuffled) and scores
  each command with :class:`TeachingReward`; the critic continues from phase 2's. The robot is
  kinematic here (the command is the posture): the taught frames are single postures, not a
  motion a servo could follow in one 50 ms step. The observation statistics stay phase 2's
  (frozen), so the deployed input normalisation does not move;
- ``direct`` (the robots' default recipes): the same reward backpropagated through the action
  decoding (and ``rho_r``) into the actor, batches of ``phase3.frames_per_batch`` taught frames,
  Adam at ``phase3.actor_lr``. ``phase3.retain > 0`` adds the phase-2 reward on training frames
  with that weight (rehearsal, beyond the paper). An ensemble's members
  (``phase2.model.ensemble``) are fine-tuned each on its own objective, the loss the mean of
  theirs.

With ``phase3.cyclic_input`` the actor sees ``rho_s(psi_s(rho_s(x)))`` (the cyclic path of
Fig. 4, phase 3), also in the deployed policy. Joint-space actions free the joints phase 2 held
at rest (``phase2.model.hold_unseen``); they start at rest (their output rows zeroed), so the
fine-tuning starts from exactly the phase-2 commands.

A share of the taught scenes (``phase3.holdout``) is kept out of the fine-tuning; every
evaluation reports on them the phase-3 reward (noise-free), the wrist and head errors to the
ground truth (degrees, :func:`c3po.teach.frames.wrist_head_errors`), and the phase-2 evaluation
of the policy (paper Table II protocol, the same code path as every method) for the retention
of the phase-2 skill. History inputs (``phase2.model.history``) come from the frames before each
taught frame in the prepared training split when the taught frames come from it (the teacher's),
else from the file's own earlier frames of the same scene (a recording).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from c3po.envs.actor_io import PolicyIO, seen_joints, widened_columns
from c3po.utils.errors import C3POError
from c3po.utils.threads import torch_threads

if TYPE_CHECKING:
    from c3po.data.prepared import PreparedData
    from c3po.policies.phase1_models import Phase1Models
    from c3po.teach import GroundTruth
    from c3po.train.recipe import Phase2Config, Phase3Config
    from c3po.train.run import RunContext

GROUND_TRUTH_FILE = "ground_truth.npz"
# The scalars phase 3 logs (step = fine-tuning frames).
METRICS = (
    "phase3/train_reward", "phase3/reward", "phase3/reward_latent", "phase3/reward_joint",
    "phase3/reward_unseen",
    "phase3/wrist_deg", "phase3/head_deg", "phase3/eval_reward_raw", "phase3/eval_reward_clean",
    "phase3/eval_reward_filtered", "phase3/eval_commanded_raw",
)  # fmt: skip


# --------------------------------------------------------------------------------------------
# Ground truth


def ground_truth(ctx: RunContext, cfg: Phase3Config, prepared: PreparedData) -> GroundTruth:
    """The taught postures: ``phase3.data`` when given, else the built-in teacher's on the
    training split of ``prepared`` (the recipe's dataset; kept as ``ground_truth.npz`` in the
    run folder and reused while its settings match)."""
    from c3po.teach import TeacherConfig, load_ground_truth, save_ground_truth, teach

    if cfg.data is not None:
        return load_ground_truth(cfg.data, ctx.robot)
    path = ctx.run_dir / GROUND_TRUTH_FILE
    config = TeacherConfig(frames_per_class=cfg.frames_per_class, seed=ctx.seed)
    if path.is_file():
        gt = load_ground_truth(path, ctx.robot)
        made = gt.provenance
        wanted = {**dataclasses.asdict(config), "data": str(prepared.path)}
        if all(made.get(k) == v for k, v in wanted.items() if k != "watch"):
            return gt
    gt = teach(ctx.robot, prepared, config, show_progress=ctx.progress)
    save_ground_truth(path, gt)
    return gt


def split_scenes(gt: GroundTruth, holdout: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(fine-tuning rows, held-out rows) of ``gt``: a seeded ``holdout`` share of its scenes
    (at least one when ``holdout > 0`` and there are two scenes or more) held out whole."""
    if not 0.0 <= holdout < 1.0:
        raise C3POError(f"phase3.holdout must be in [0, 1), got {holdout}")
    scenes = np.unique(gt.scene)
    count = int(round(holdout * len(scenes)))
    if holdout > 0 and len(scenes) > 1:
        count = min(max(count, 1), len(scenes) - 1)
    held = np.random.default_rng(seed).permutation(scenes)[:count]
    is_held = np.isin(gt.scene, held)
    return np.flatnonzero(~is_held), np.flatnonzero(is_held)


def training_rows(gt: GroundTruth, prepared: PreparedData) -> np.ndarray | None:
    """The row of each taught frame in the training split of ``prepared`` when every taught
    frame is one of its frames (same scene name, frame index and skeleton: the teacher's), so
    that a history input holds the true earlier frames; None otherwise (a recording)."""
    split = prepared.train
    index = {(str(prepared.scenes[s]), int(f)): i for i, (s, f) in
             enumerate(zip(split.scene, split.frame, strict=True))}  # fmt: skip
    rows = [index.get((gt.scenes[s], int(f)), -1) for s, f in zip(gt.scene, gt.frame, strict=True)]
    rows = np.asarray(rows, dtype=np.int64)
    if len(rows) and (rows >= 0).all() and np.allclose(split.x[rows], gt.skeleton, atol=1e-5):
        return rows
    return None


def taught_frames(gt: GroundTruth) -> dict[str, torch.Tensor]:
    """The taught frames as a frame set of their own (``skeleton``, ``scene``, ``frame``; an
    unknown frame index is the row's position): a recording's history comes from its own
    earlier frames of the same scene."""
    frame = np.where(gt.frame >= 0, gt.frame, np.arange(len(gt)))
    return {
        "skeleton": torch.as_tensor(gt.skeleton, dtype=torch.float32),
        "scene": torch.as_tensor(gt.scene, dtype=torch.int64),
        "frame": torch.as_tensor(frame, dtype=torch.int64),
    }


# --------------------------------------------------------------------------------------------
# The policy to fine-tune


@dataclasses.dataclass
class StartPolicy:
    """The run's phase-2 policy as phase 3 continues it."""

    policy: Any  # the ProbabilisticActor
    actor_net: torch.nn.Module  # its deterministic part (input -> action mean)
    critic: Any | None
    state: dict  # phase2.pt's state
    algorithm: str
    io: PolicyIO  # the fine-tuned policy's options (joints freed, cyclic input as configured)


def load_start(ctx: RunContext, cfg: Phase3Config, models: Phase1Models) -> StartPolicy:
    """The phase-2 policy of the run with the phase-3 options (``io``: joints freed, cyclic
    input and actor input as configured; a wider input is :func:`widen_start`'s) and the held
    joints freed (their output rows zeroed, so the first commands are phase 2's)."""
    from c3po.policies.actor import actor_from_state, base_net, members
    from c3po.policies.checkpoint import load_checkpoint
    from c3po.policies.model_config import ModelConfig
    from c3po.train.phase2 import CRITIC_KEYS, make_critic

    path = ctx.checkpoint_path(2)
    if not path.is_file():
        raise C3POError(
            f"phase 3 fine-tunes the phase-2 policy: {path} not found (run phases=[1,2,3], or "
            "phase 3 in a run folder that holds phases 1 and 2)"
        )
    ckpt = load_checkpoint(path, kind="phase2", robot=ctx.robot.name,
                           joint_names=ctx.robot.joint_names)  # fmt: skip
    s = ckpt.state
    policy, net = actor_from_state(s)
    old = PolicyIO.of(s["model"])
    io = dataclasses.replace(old, hold_unseen=False, cyclic_input=cfg.cyclic_input,
                             actor_input=cfg.actor_input or old.actor_input)  # fmt: skip
    if old.hold_unseen and old.action in ("joints", "residual"):
        offset = int(models.robot_latent_mean.shape[-1]) if old.action == "residual" else 0
        held = torch.nonzero(~seen_joints(ctx.robot))[:, 0] + offset
        with torch.no_grad():
            for member in members(net):
                last = base_net(member)[-1]
                last.weight[held] = 0.0
                last.bias[held] = 0.0
    critic = None
    algorithm = str(ckpt.extra.get("summary", {}).get("algorithm", "ppo"))
    if algorithm == "ppo":
        model = ModelConfig(**s["model"])
        critic_in = int(models.skeleton.latent_dim)
        if model.critic == "cyclic":
            critic_in += int(models.robot_latent_mean.shape[-1])
        critic = make_critic(critic_in, CRITIC_KEYS[model.critic], model)
        if "critic" in s:
            critic.load_state_dict(s["critic"])
    return StartPolicy(policy, net, critic, s, algorithm, io)


def widen_start(
    start: StartPolicy, train: Any, ctx: RunContext, models: Phase1Models
) -> StartPolicy:
    """``start`` with its actor widened to ``start.io.actor_input`` (:func:`widen_input`), the
    new inputs standardised with the statistics of ``train`` (the training frames'
    :class:`~c3po.train.phase2_direct.DirectData` in the phase-3 input); ``start`` itself when the
    input is phase 2's."""
    from c3po.policies.actor import ActorMean, PriorResidual, base_net, members

    s = start.state
    old = PolicyIO.of(s["model"])
    if start.io.actor_input == old.actor_input:
        return start
    latent = int(models.skeleton.latent_dim)
    wide_members = []
    for member in members(start.actor_net):
        net = widen_input(base_net(member), old, start.io, train, ctx, models, s["standardize"])
        if isinstance(member, PriorResidual):
            net = member.rewrap(net, start.io.frame_dim(latent, ctx.robot.n))
        wide_members.append(net)
    net = wide_members[0] if len(wide_members) == 1 else ActorMean(wide_members)
    state = {**s, "actor_in": start.io.input_dim(int(models.skeleton.latent_dim), ctx.robot.n)}
    return dataclasses.replace(start, policy=_policy_around(start, net), actor_net=net, state=state)


def _policy_around(start: StartPolicy, net: torch.nn.Module) -> Any:
    """A Gaussian policy around the actor ``net`` that replaces ``start``'s (its own modules,
    not copied), with ``start.policy``'s parameters wherever the two agree in name and shape
    (the log-std)."""
    from c3po.policies.actor import make_policy
    from c3po.policies.model_config import ModelConfig

    policy = make_policy(net, start.state["action_dim"], ModelConfig(**start.state["model"]))
    shapes = policy.state_dict()
    policy.load_state_dict({k: v for k, v in start.policy.state_dict().items()
                            if k in shapes and v.shape == shapes[k].shape}, strict=False)  # fmt: skip
    return policy


def keep_arms(start: StartPolicy, phase2: StartPolicy, ctx: RunContext,
              models: Phase1Models) -> StartPolicy:  # fmt: skip
    """``start`` (the actor phase 3 fine-tunes) as a :func:`~c3po.policies.actor.keep_joints`
    actor (``phase3.keep_arms``): a frozen copy of the phase-2 actor ``phase2`` commands the
    joints that move an arm keypoint, ``start``'s actor the others; the state records the
    phase-2 actor's input size and options (``"kept"``), which rebuild it on loading."""
    from c3po.policies.actor import keep_joints

    s = phase2.state
    old = PolicyIO.of(s["model"])
    cols = widened_columns(old, start.io, int(models.skeleton.latent_dim), ctx.robot.n)
    kept = copy.deepcopy(phase2.actor_net)  # widening shares layers with the phase-2 actor
    net = keep_joints(start.actor_net, kept, seen_joints(ctx.robot), cols)
    state = {**start.state, "kept": {"actor_in": int(s["actor_in"]), "model": dict(s["model"])}}
    return dataclasses.replace(start, policy=_policy_around(start, net), actor_net=net,
                               state=state)  # fmt: skip


def widen_input(
    net: torch.nn.Sequential, old: PolicyIO, new: PolicyIO, train: Any, ctx: RunContext,
    models: Phase1Models, standardized: bool,
) -> torch.nn.Sequential:  # fmt: skip
    """The actor ``net`` for the input ``new.actor_input`` (``keypoints_hands``) from a
    ``keypoints`` actor: the same function of the arm keypoints (their weights moved to their
    columns of the wider input), the new inputs' weights 0 and their standardisation from the
    training frames (``train``, their DirectData in the ``new`` input). History frames and
    ``q`` keep their places in each frame's block."""
    from c3po.policies.actor import Standardize

    if old.actor_input != "keypoints" or new.actor_input != "keypoints_hands" or not standardized:
        raise C3POError(
            f"phase3.actor_input={new.actor_input}: widens a direct-trained actor of "
            f"phase2.model.actor_input=keypoints only (this run's: {old.actor_input}"
            f"{'' if standardized else ', trained by PPO'})"
        )
    latent, n = int(models.skeleton.latent_dim), ctx.robot.n
    cols = widened_columns(old, new, latent, n)
    mean, std = train.input_stats(n)
    mean[cols], std[cols] = net[0].mean, net[0].std
    first = net[1]
    wide = torch.nn.Linear(new.input_dim(latent, n), first.out_features)
    with torch.no_grad():
        wide.weight.zero_()
        wide.weight[:, cols] = first.weight
        wide.bias.copy_(first.bias)
    return torch.nn.Sequential(Standardize(mean, std), wide, *list(net)[2:])


# --------------------------------------------------------------------------------------------
# Evaluation


class TaughtFrames:
    """The taught frames as the actor and the reward see them: actor inputs (rows ``rows`` of
    :class:`~c3po.train.phase2_direct.DirectData` ``data`` on the context ``frames``), taught joints
    and their robot latents."""

    def __init__(self, gt: GroundTruth, frames: dict[str, torch.Tensor], data: Any,
                 rows: np.ndarray, models: Phase1Models, robot: Any) -> None:  # fmt: skip
        self.frames = frames  # the context frames: the training split's or the taught ones
        self.data = data  # their DirectData in the phase-3 input
        self.rows = torch.as_tensor(rows, dtype=torch.int64)
        self.q = torch.as_tensor(gt.q, dtype=torch.float32)
        self.robot_vae = models.robot
        self.unseen = ~seen_joints(robot)
        with torch.no_grad():
            self.z = models.robot.latent(self.q, sample=False)

    def obs(self, taught: torch.Tensor) -> torch.Tensor:
        """The actor's raw input for taught rows ``[B]`` (open loop)."""
        return self.data.static_obs(self.rows[taught])

    def space(self, reward: str, q: torch.Tensor) -> torch.Tensor:
        """Joint vectors ``[..., n]`` in the space of the phase-3 reward: the robot latent
        (``latent``), all joints (``joint``) or the joints phase 2 cannot see (``unseen``)."""
        if reward == "latent":
            return self.robot_vae.latent(q, sample=False)
        return q[..., self.unseen] if reward == "unseen" else q

    def target(self, reward: str, taught: torch.Tensor) -> torch.Tensor:
        return self.z[taught] if reward == "latent" else self.space(reward, self.q[taught])


def make_commander(start: StartPolicy, inference: Any, decoding: Any,
                   net: torch.nn.Module | None = None):  # fmt: skip
    """``obs [B, d] -> joint commands [B, n]``: the deterministic actor (or ``net``, one of an
    ensemble's members) on raw actor inputs, through the deployed normalisation (if any) and
    action decoding; differentiable in the actor's weights (the direct fine-tuning trains
    through it)."""
    from tensordict import TensorDict

    key = start.io.key
    net = start.actor_net if net is None else net

    def commands(obs: torch.Tensor) -> torch.Tensor:
        if inference.obs_norm is not None:
            obs = inference.obs_norm(TensorDict({key: obs}, batch_size=obs.shape[:1])).get(key)
        return decoding.joints(net(obs))

    return commands


def taught_scalars(taught: TaughtFrames, rows: torch.Tensor, q: torch.Tensor, robot: Any,
                   reward: str) -> dict[str, float]:  # fmt: skip
    """Noise-free phase-3 rewards (latent, joint, unseen) and wrist/head errors of commands ``q``
    for taught rows ``rows``."""
    from c3po.objectives import teaching_reward
    from c3po.teach.frames import wrist_head_errors

    with torch.no_grad():
        out = {
            f"phase3/reward_{space}": float(
                teaching_reward(taught.space(space, q), taught.target(space, rows), 0.0).mean()
            )
            for space in ("latent", "joint", "unseen")
        }
        out["phase3/reward"] = out[f"phase3/reward_{reward}"]
        for name, values in wrist_head_errors(robot, q, taught.q[rows]).items():
            out[f"phase3/{name}"] = float(values.mean())
    return out


# --------------------------------------------------------------------------------------------
# The runner


def run(ctx: RunContext) -> dict[str, Any]:
    """Phase-3 runner for :func:`c3po.train.run.train`: fine-tune the run's phase-2 policy on the
    taught postures, evaluate, write ``phase3.pt`` (the same policy format as ``phase2.pt``)."""
    from c3po.policies.phase1_models import load_phase1
    from c3po.train.phase1 import open_prepared, training_frames
    from c3po.train.phase2_direct import DirectData

    cfg3: Phase3Config = ctx.config(3)
    cfg2: Phase2Config = ctx.config(2)
    if not ctx.checkpoint_path(1).is_file():
        raise C3POError(f"phase 3 needs the phase-1 networks: {ctx.checkpoint_path(1)} not found")
    models = load_phase1(ctx.checkpoint_path(1), ctx.robot)
    for p in list(models.robot.parameters()) + list(models.skeleton.parameters()):
        p.requires_grad_(False)
    prepared = open_prepared(ctx.recipe.data)
    with torch_threads(cfg2.num_threads):
        start = load_start(ctx, cfg3, models)
        phase2 = start
        frames = training_frames(ctx.recipe, prepared)
        # one view of the training frames: the widening's statistics, the taught frames'
        # context (the teacher's), the rehearsal
        train = DirectData(frames, models, start.io, cfg2.env.reward_skeleton, ctx.robot)
        start = widen_start(start, train, ctx, models)
        if cfg3.keep_arms:
            start = keep_arms(start, phase2, ctx, models)
        gt = ground_truth(ctx, cfg3, prepared)
        tune, held = (torch.as_tensor(r) for r in split_scenes(gt, cfg3.holdout, ctx.seed))
        if len(tune) == 0:
            raise C3POError(f"phase 3: no taught frame left to fine-tune on ({len(gt)} frames)")
        rows = training_rows(gt, prepared)
        if rows is None:
            context = taught_frames(gt)
            # taught postures hold no clean skeleton beside the sensor's: theirs is the target
            target = cfg2.env.reward_skeleton
            target = "raw" if target == "clean" and "clean" not in context else target
            taught = TaughtFrames(
                gt, context, DirectData(context, models, start.io, target, ctx.robot),
                np.arange(len(gt)), models, ctx.robot,
            )  # fmt: skip
        else:
            taught = TaughtFrames(gt, frames, train, rows, models, ctx.robot)
        print(f"phase 3: {len(tune):,} taught frames to fine-tune on, {len(held):,} held out "
              f"({start.algorithm}, reward {cfg3.reward})", flush=True)  # fmt: skip
        return _fine_tune(ctx, cfg2, cfg3, models, start, taught, tune, held, train)


def _fine_tune(ctx, cfg2, cfg3, models, start, taught, tune, held, train) -> dict[str, Any]:
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from c3po.envs.actor_io import make_action_decoding
    from c3po.envs.factory import make_inference
    from c3po.policies.deployed import make_policy_method
    from c3po.train.loggers import log_metrics, trim_scalars
    from c3po.train.phase2 import eval_scalars, evaluate_policy, evaluation_stream
    from c3po.utils.progress import progress

    trim_scalars(ctx.run_dir, METRICS, after_step=0)
    obs_norm = start.state["obs_norm"]
    inference = make_inference(models, ctx.robot, start.policy, obs_norm, io=start.io)
    decoding = make_action_decoding(start.io, models, ctx.robot)
    commands = make_commander(start, inference, decoding)
    stream = evaluation_stream(ctx, cfg2.eval.frames, models)
    report = held if len(held) else tune
    evals: list[dict] = []

    def evaluate_now(frames: int) -> dict[str, float]:
        with torch.no_grad():
            scalars = taught_scalars(taught, report, commands(taught.obs(report)), ctx.robot,
                                     cfg3.reward)  # fmt: skip
            method = make_policy_method(ctx.robot, inference, sim=cfg2.env.sim)
            with set_exploration_type(ExplorationType.DETERMINISTIC):
                result = eval_scalars(evaluate_policy(method, ctx, stream, cfg2))
        scalars |= {f"phase3/{k.replace('/', '_')}": v for k, v in result.items()
                    if k != "eval/reward_std"}  # fmt: skip
        evals.append({"frames": frames, **scalars})
        log_metrics(ctx.logger, scalars, step=frames)
        return scalars

    steps = max(1, math.ceil(cfg3.frames / cfg3.frames_per_batch))
    every = max(1, math.ceil(steps / max(cfg3.evals, 1)))
    evaluate_now(0)
    bar = progress(total=steps * cfg3.frames_per_batch, desc="phase 3", unit="frame",
                   enabled=ctx.progress)  # fmt: skip
    try:
        if start.algorithm == "ppo":
            _train_ppo(
                ctx, cfg2, cfg3, models, start, taught, tune, steps, every, evaluate_now, bar
            )
        else:
            from c3po.policies.actor import members

            # an ensemble's members each on its own objective, as separate runs would be
            # (fine-tuning their mean as one actor did worse: docs/phase2.md, "Ensemble")
            each = [make_commander(start, inference, decoding, m) for m in members(start.actor_net)]
            # kept arms: the phase-2 reward, which sees the arms only, has nothing to rehearse
            rehearsal = train if cfg3.retain > 0 and not cfg3.keep_arms else None
            _train_direct(ctx, cfg3, start, taught, tune, each, rehearsal, steps, every,
                          evaluate_now, bar, cfg2)  # fmt: skip
    finally:
        bar.close()
    if evals[-1]["frames"] != steps * cfg3.frames_per_batch:
        evaluate_now(steps * cfg3.frames_per_batch)
    return _finish(ctx, cfg3, start, evals, len(tune), len(held))


def _train_direct(ctx, cfg3, start, taught, tune, each, rehearsal, steps, every,
                  evaluate_now, bar, cfg2=None) -> None:  # fmt: skip
    """The direct-gradient fine-tuning (see the module docstring) of the commanders ``each``
    (one per ensemble member; the loss is the mean of theirs); ``rehearsal``: the training
    frames whose phase-2 reward ``phase3.retain`` weighs in (None: no rehearsal), frame by
    frame on the commanded poses or, with ``phase3.retain_servo``, on windows through the
    servo model as phase 2 trains (``cfg2``: the run's phase-2 options)."""
    from c3po.objectives import phase2_reward, teaching_reward
    from c3po.train.loggers import log_metrics

    gen = torch.Generator().manual_seed(ctx.seed)
    optim = torch.optim.Adam(start.actor_net.parameters(), lr=cfg3.actor_lr)
    batch = cfg3.frames_per_batch
    windows = None
    if cfg3.retain_servo and rehearsal is not None:
        windows = _RehearsalWindows(ctx, cfg2, rehearsal, batch)
    for step in range(1, steps + 1):
        rows = tune[torch.randint(len(tune), (batch,), generator=gen)]
        obs = taught.obs(rows)
        loss, reward = 0.0, 0.0
        for commands in each:
            own = teaching_reward(taught.space(cfg3.reward, commands(obs)),
                                  taught.target(cfg3.reward, rows), cfg3.teacher_noise,
                                  gen)  # fmt: skip
            loss, reward = loss - own.mean() / len(each), reward + own / len(each)
        if windows is not None:
            loss = loss - cfg3.retain * windows.rewards(each, gen).mean()
        elif rehearsal is not None:
            back = torch.randint(len(rehearsal), (batch,), generator=gen)
            target, obs2 = rehearsal.target[back], rehearsal.static_obs(back)
            for commands in each:
                q2 = commands(obs2)
                loss = loss - cfg3.retain * phase2_reward(
                    target, ctx.robot.keypoints(q2)
                ).mean() / len(each)
        optim.zero_grad(set_to_none=True)
        loss.backward()
        optim.step()
        bar.update(batch)
        log_metrics(ctx.logger, {"phase3/train_reward": float(reward.detach().mean())},
                    step=step * batch)  # fmt: skip
        if step % every == 0 or step == steps:
            evaluate_now(step * batch)


class _RehearsalWindows:
    """``phase3.retain_servo``: the rehearsal's windows of the training frames, played through
    the servo model as phase 2 plays them (``phase2.direct.window`` frames, the reward lag,
    ``phase2.direct.servo_randomization``), ``batch // window`` windows per step."""

    def __init__(self, ctx, cfg2, data, batch: int) -> None:
        from c3po.train.phase2_direct import SERVO_SEED_OFFSET, window_starts

        d = cfg2.direct
        self.robot, self.data = ctx.robot, data
        self.window, self.lag = d.window, cfg2.env.reward_lag
        self.order, self.starts = window_starts(data.scene, data.frame, d.window + self.lag)
        if len(self.starts) == 0:
            raise C3POError(
                f"phase3.retain_servo: no scene of the training split has {d.window + self.lag} "
                "frames"
            )
        self.count = max(1, batch // d.window)
        self.randomization = d.servo_randomization if d.servo_randomization.active else None
        self.servo_gen = torch.Generator().manual_seed(ctx.seed + SERVO_SEED_OFFSET)

    def rewards(self, each, gen: torch.Generator) -> torch.Tensor:
        """Rewards ``[count, window]`` of one step's windows, the mean over the commanders
        ``each`` (the same windows and servo draws for every one)."""
        from c3po.train.phase2_direct import draw_servo, window_rewards

        pick = self.starts[torch.randint(len(self.starts), (self.count,), generator=gen)]
        servo = None
        if self.randomization is not None:
            servo = draw_servo(self.randomization, self.count, self.servo_gen)
        return torch.stack([
            window_rewards(commands, self.robot, self.data, (self.order, pick), self.lag,
                           self.window, servo)
            for commands in each
        ]).mean(0)  # fmt: skip


def _train_ppo(ctx, cfg2, cfg3, models, start, taught, tune, steps, every, evaluate_now,
               bar) -> None:  # fmt: skip
    """PPO fine-tuning on the taught frames (see the module docstring)."""
    from torchrl.collectors import Collector

    from c3po.envs.factory import make_env
    from c3po.envs.transforms import TeachingReward
    from c3po.train.loggers import log_metrics
    from c3po.train.phase2 import _ppo_update, make_update, quiet_torchrl

    quiet_torchrl()
    ppo = dataclasses.replace(cfg2.ppo, frames_per_batch=cfg3.frames_per_batch,
                              actor_lr=cfg3.actor_lr, critic_lr=cfg3.critic_lr)  # fmt: skip
    rows = taught.rows[tune]
    frames = taught.frames
    obs_norm = start.state["obs_norm"]
    num_envs = math.gcd(cfg2.env.num_envs, ppo.frames_per_batch)
    env = make_env(
        ctx.robot, models, frames["skeleton"][rows], frames["scene"][rows], frames["frame"][rows],
        num_envs=num_envs, sim="kinematic", reward_skeleton="raw", critic=cfg2.model.critic,
        normalize_obs=obs_norm is not None, obs_norm_state=obs_norm, frozen=True,
        seed=ctx.seed, io=start.io, normalize_actor=obs_norm is not None
        and start.io.key in obs_norm["keys"],
    )  # fmt: skip
    reward = TeachingReward(
        taught.q[tune], models.robot if cfg3.reward == "latent" else None,
        joints=taught.unseen if cfg3.reward == "unseen" else None,
        noise_var=cfg3.teacher_noise, seed=ctx.seed,
    )  # fmt: skip
    env.append_transform(reward)
    # the simulation on the CPU, the networks, loss and rollouts on the recipe's device (a copy
    # of the networks there, whose weights the CPU policy takes before each evaluation)
    device = torch.device(ctx.recipe.device)
    on_device = device.type != "cpu"
    policy = copy.deepcopy(start.policy).to(device) if on_device else start.policy
    critic = copy.deepcopy(start.critic).to(device) if on_device else start.critic
    loss, optim, buffer = make_update(policy, critic, ppo, device)
    collector = Collector(env, policy, frames_per_batch=ppo.frames_per_batch,
                          total_frames=steps * ppo.frames_per_batch, env_device="cpu",
                          policy_device=device, storing_device=device,
                          auto_register_policy_transforms=False)  # fmt: skip

    def sync() -> None:
        if on_device:
            start.policy.load_state_dict(policy.state_dict())
            start.critic.load_state_dict(critic.state_dict())

    try:
        for step, data in enumerate(collector, start=1):
            stats = _ppo_update(data, loss, optim, buffer, policy, critic, ppo)
            collector.update_policy_weights_()
            bar.update(data.numel())
            row = {"phase3/train_reward": float(data["next", "reward"].mean())}
            log_metrics(ctx.logger, row | {k.replace("train/", "phase3/"): v for k, v in
                                           stats.items()}, step=step * ppo.frames_per_batch)  # fmt: skip
            if step % every == 0 or step == steps:
                sync()
                evaluate_now(step * ppo.frames_per_batch)
    finally:
        collector.shutdown()
        sync()


def _finish(ctx, cfg3, start, evals, n_tune: int, n_held: int) -> dict[str, Any]:
    """``phase3.pt`` (the fine-tuned policy in ``phase2.pt``'s format) and the summary."""
    state = {k: v for k, v in start.state.items() if k != "critic"}
    state["policy"] = start.policy.state_dict()
    state["model"] = {**start.state["model"], "hold_unseen": start.io.hold_unseen,
                      "cyclic_input": start.io.cyclic_input,
                      "actor_input": start.io.actor_input}  # fmt: skip
    if start.critic is not None:
        state["critic"] = start.critic.state_dict()
    before, after = evals[0], evals[-1]

    def strip(row: dict) -> dict:
        return {k.removeprefix("phase3/"): v for k, v in row.items() if k != "frames"}

    figures = {
        "algorithm": start.algorithm,
        "reward": cfg3.reward,
        "tune_frames": n_tune,
        "heldout_frames": n_held,
        "before": strip(before),
        "after": strip(after),
        "evals": evals,
    }
    ctx.save_phase(3, state, figures)
    return figures


def phase3_figures(run_dir: str | Path) -> dict[str, Any]:
    """The summary figures of a run's ``phase3.pt``."""
    from c3po.policies.checkpoint import load_checkpoint

    return dict(load_checkpoint(Path(run_dir) / "phase3.pt", kind="phase3").extra["summary"])
