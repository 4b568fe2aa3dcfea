"""The direct-gradient actor of phase 2 (``phase2.algorithm=direct``, and PPO's warm start).

The reward of Eq. 6-7 is backpropagated through the action decoding (the frozen psi_r for a
latent action), the joint clamp and the robot's differentiable kinematics into the actor
network, over the training frames. The actor's input and action are those of the recipe's
``phase2.model`` (:class:`~c3po.envs.actor_io.PolicyIO`), computed by the same functions and
transforms as the environment's, and its input is standardised with the training frames'
statistics (a :class:`~c3po.policies.actor.Standardize` first layer).

Two modes (``phase2.direct.window``):

- ``0``: frame by frame, kinematic (the commanded pose is scored): what the input and action
  space allow when the optimiser is exact and the robot tracks perfectly;
- ``W >= 2``: windows of ``W`` consecutive frames of one scene, played through
  :class:`~c3po.envs.servo_model.ServoModel` (the servo's lag and rate limit), the reached
  poses scored, gradients through time. The robot starts each window at rest at its first
  command (as the evaluation starts), and a closed-loop actor sees the model's joint state.
  With ``phase2.direct.servo_randomization``, a share of the windows play through a servo that
  differs from the model, one draw per window (velocity limits and gain scaled, commands
  arriving late: :class:`~c3po.envs.servo_model.PerturbedServo`, the simulator's
  :class:`~c3po.robots.sim.ServoPerturbation`), from a generator of its own, so that the
  windows and their order stay those of the run without it.

History inputs come from the earlier frames of the same scene (the first frame repeated at a
scene's start); the environment's streams instead run on into the next scene, which the
actor meets at one frame in a scene's length.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from torch import nn

from c3po.baselines.base import Method
from c3po.envs.actor_io import (
    PolicyIO,
    frame_features,
    joint_scale,
    make_action_decoding,
    q_features,
)
from c3po.envs.sensor_noise import scene_noise
from c3po.envs.servo_model import draw_servo  # re-exported: phase2_direct.draw_servo

if TYPE_CHECKING:
    from c3po.policies.model_config import ModelConfig
    from c3po.policies.phase1_models import Phase1Models
    from c3po.robots import Robot
    from c3po.train.recipe import Phase2Config
    from c3po.train.run import RunContext


def history_rows(scene: torch.Tensor, frame: torch.Tensor, history: int) -> torch.Tensor:
    """``[F, 1 + k]``: each row's own index, then those of its ``k`` predecessors in its scene
    (newest first; a scene's first frame stands in for frames before it)."""
    order = torch.as_tensor(np.lexsort((frame.numpy(), scene.numpy())), dtype=torch.int64)
    sorted_scene = scene[order]
    prev_sorted = torch.arange(len(order)) - 1
    prev_sorted[0] = 0
    first = torch.ones(len(order), dtype=torch.bool)
    first[1:] = sorted_scene[1:] != sorted_scene[:-1]
    prev_sorted[first] = torch.nonzero(first)[:, 0]
    prev = torch.empty_like(order)
    prev[order] = order[prev_sorted]
    cols = [torch.arange(len(order))]
    for _ in range(history):
        cols.append(prev[cols[-1]])
    return torch.stack(cols, 1)


def window_starts(
    scene: torch.Tensor, frame: torch.Tensor, length: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """(``order``: the rows sorted by scene and frame, ``starts``: the positions in ``order``
    where ``length`` consecutive frames of one scene begin)."""
    order = torch.as_tensor(np.lexsort((frame.numpy(), scene.numpy())), dtype=torch.int64)
    s = scene[order]
    if len(order) < length:
        return order, torch.zeros(0, dtype=torch.int64)
    same = s[length - 1 :] == s[: len(s) - length + 1]
    return order, torch.nonzero(same)[:, 0]


def scene_subset(
    frames: dict[str, torch.Tensor], max_frames: int | None, seed: int
) -> dict[str, torch.Tensor]:
    """``frames`` cut to at most ``max_frames`` frames of whole scenes (drawn with ``seed``; a
    first scene longer than the cap is kept whole); all of them for None or a larger cap."""
    if max_frames is None or len(frames["scene"]) <= max_frames:
        return frames
    scenes, counts = torch.unique(frames["scene"], return_counts=True)
    order = torch.randperm(len(scenes), generator=torch.Generator().manual_seed(seed))
    total = torch.cumsum(counts[order], 0)
    keep = scenes[order[: max(1, int((total <= max_frames).sum()))]]
    rows = torch.isin(frames["scene"], keep)
    return {k: v[rows] for k, v in frames.items()}


def _method_types(method: Method) -> list[type]:
    """The classes of ``method`` and of the methods it is built from (its attributes, at any
    depth), each once, in the order they are met."""
    kinds: list[type] = []
    seen: set[int] = set()
    todo = [method]
    while todo:
        part = todo.pop(0)
        if id(part) in seen:
            continue
        seen.add(id(part))
        if type(part) not in kinds:
            kinds.append(type(part))
        todo += [v for v in vars(part).values() if isinstance(v, Method)]
    return kinds


def solver_commands(prior: str, robot: Robot, frames: dict[str, torch.Tensor]) -> torch.Tensor:
    """The solver prior's command ``[F, n]`` for each training frame: the solver
    (:func:`~c3po.policies.solver_prior.prior_method`) run over each scene in frame order from a
    reset, as the deployed policy runs it over a stream. A sequential solver's commands (IK's)
    are cached (``$C3PO_CACHE``), keyed by the frames, the robot's joints and kinematics and the
    solver's source. A pair ``A+B``: ``[F, 2n]``, A's commands then B's."""
    import hashlib
    import inspect

    from c3po.data.default import cache_root
    from c3po.policies.solver_prior import prior_method
    from c3po.utils.atomic import atomic_path

    if "+" in prior:  # a pair: each solver's commands made (and cached) as its own
        return torch.cat([solver_commands(p, robot, frames) for p in prior.split("+")], -1)
    method = prior_method(prior, robot)
    x, scene, frame = frames["skeleton"], frames["scene"], frames["frame"]
    digest = hashlib.sha1()
    for part in (x, scene, frame, robot.limits, robot.keypoints(robot.rest.float()[None])):
        digest.update(part.detach().cpu().contiguous().numpy().tobytes())
    digest.update(" ".join(robot.joint_names).encode())
    for kind in _method_types(method):  # a switched solver's or a reseeded IK's parts too
        digest.update(inspect.getsource(kind).encode())
    path = cache_root() / "priors" / f"{robot.name}-{method.name}-{digest.hexdigest()[:16]}.pt"
    if method.sequential and path.is_file():
        return torch.load(path)
    order = torch.as_tensor(np.lexsort((frame.numpy(), scene.numpy())), dtype=torch.int64)
    bounds = torch.nonzero(scene[order][1:] != scene[order][:-1])[:, 0] + 1
    out = torch.empty(len(x), robot.n)
    for rows in torch.tensor_split(order, bounds):
        method.reset()
        out[rows] = method.solve(x[rows]).float()
    if method.sequential:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            torch.save(out, tmp)
    return out


class DirectData:
    """The training frames as the direct-gradient actor sees them (see the module docstring);
    with a solver prior (``io.prior``, needs ``robot``) the solver's commands are part of each
    frame's input (:func:`solver_commands`)."""

    def __init__(self, frames: dict[str, torch.Tensor], models: Phase1Models, io: PolicyIO,
                 reward_skeleton: str, robot: Robot | None = None) -> None:  # fmt: skip
        from c3po.envs.transforms import encode_skeleton
        from c3po.objectives import arm_keypoints

        x = frames["skeleton"]
        with torch.no_grad():
            z, filtered = encode_skeleton(models.skeleton, x, cyclic=io.cyclic_input)
        self.io = io
        prior = None
        if io.has_prior:
            if robot is None:
                raise ValueError(f"prior={io.prior}: DirectData needs the robot to run the solver")
            with torch.no_grad():
                q = solver_commands(io.prior, robot, frames)
            prior = q_features(q, robot.rest.float(), joint_scale(robot))
        noise = scene_noise(x, frames["scene"], frames["frame"]) if io.noise_input else None
        self.features = frame_features(io.actor_input, z, x, filtered, prior, noise).float()
        self.hist = history_rows(frames["scene"], frames["frame"], io.history)
        if reward_skeleton == "clean" and "clean" not in frames:
            from c3po.utils.errors import C3POError

            raise C3POError(
                "phase2.env.reward_skeleton=clean: the training split holds no clean skeleton "
                "(a dataset prepared from a virtual Kinect folder, the synthetic set or mocap has one)"
            )
        target = {"filtered": filtered, "clean": frames.get("clean")}.get(reward_skeleton, x)
        self.target = arm_keypoints(target)
        self.scene, self.frame = frames["scene"], frames["frame"]

    def __len__(self) -> int:
        return len(self.features)

    def to(self, device: torch.device) -> DirectData:
        """The actor's inputs and the reward targets on ``device`` (the rows stay on the CPU)."""
        self.features, self.target = self.features.to(device), self.target.to(device)
        return self

    def static_obs(self, rows: torch.Tensor) -> torch.Tensor:
        """The actor's input without ``q`` for frames ``rows`` ``[B]`` -> ``[B, d (1 + k)]``."""
        return self.features[self.hist[rows]].flatten(-2)

    def input_stats(self, n_joints: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and std of the actor's input (``q`` offsets: already in joint units, 0 and 1)."""
        k = self.io.history + 1
        mean = self.features.mean(0).repeat(k)
        std = self.features.std(0).clamp_min(1e-4).repeat(k)
        if self.io.closed_loop:
            mean = torch.cat([mean, torch.zeros(n_joints)])
            std = torch.cat([std, torch.ones(n_joints)])
        return mean, std


def fit_direct(
    ctx: RunContext, cfg: Phase2Config, models: Phase1Models, *, log: bool = True
) -> nn.Module:
    """Train the direct-gradient actor network of the recipe; returns it (a
    :class:`~c3po.policies.actor.Standardize` layer first, inside a
    :class:`~c3po.policies.actor.PriorResidual` with a solver prior; with
    ``phase2.model.ensemble=k`` an :class:`~c3po.policies.actor.ActorMean` of ``k`` such actors,
    trained one after the other from the seeds ``seed``, ``seed + 1``, ...). ``log``:
    ``train/reward`` per epoch (the first member's)."""
    import dataclasses

    from c3po.policies.actor import ActorMean
    from c3po.train.phase1 import training_frames

    io = PolicyIO.of(cfg.model)
    frames = scene_subset(training_frames(ctx.recipe), cfg.direct.max_frames, ctx.seed)
    data = DirectData(frames, models, io, cfg.env.reward_skeleton, ctx.robot)
    device = torch.device(ctx.recipe.device)  # trained there, returned on the CPU
    decoding = make_action_decoding(io, models, ctx.robot)
    if device.type != "cpu":  # a copy: the decoder is the run's phase-1 network
        decoding = copy.deepcopy(decoding).to(device)
    for p in list(models.robot.parameters()) + list(models.skeleton.parameters()):
        p.requires_grad_(False)
    k = cfg.model.ensemble
    one = dataclasses.replace(cfg.model, ensemble=1)
    nets = [_fit_member(ctx, cfg, one, models, data, decoding, ctx.seed + i, log=log and i == 0,
                        label="" if k == 1 else f" {i + 1}/{k}") for i in range(k)]  # fmt: skip
    return nets[0] if k == 1 else ActorMean(nets)


def _fit_member(
    ctx: RunContext, cfg: Phase2Config, model: ModelConfig, models: Phase1Models,
    data: DirectData, decoding: Any, seed: int, *, log: bool, label: str,
) -> nn.Module:  # fmt: skip
    """One direct-gradient actor of the options ``model`` trained on ``data`` through the
    action ``decoding`` from ``seed`` (its initial weights, windows, servo draws and
    prototypes); returned on the CPU."""
    from c3po.policies.actor import base_net, make_actor_net
    from c3po.train.loggers import log_metrics
    from c3po.utils.progress import progress

    robot, d = ctx.robot, cfg.direct
    device = torch.device(ctx.recipe.device)
    latent_dim = int(models.robot_latent_mean.shape[-1])
    with torch.random.fork_rng(devices=[]):  # the same start whatever ran before (warm start)
        torch.manual_seed(seed)
        net = make_actor_net(
            data.io.input_dim(models.skeleton.latent_dim, robot.n),
            data.io.action_dim(latent_dim, robot.n), model, standardize=True,
        )  # fmt: skip
    mean, std = data.input_stats(robot.n)
    base_net(net)[0].mean.copy_(mean)
    base_net(net)[0].std.copy_(std)
    familiar = getattr(net, "familiar", None)
    if familiar is not None:  # the solver's commands lead each frame's features
        familiar.fit(data.features[:, : robot.n].cpu(), seed=seed)
    net, data = net.to(device), data.to(device)
    optim = torch.optim.Adam(net.parameters(), lr=d.lr)
    gen = torch.Generator().manual_seed(seed)
    step = _window_step if d.window else _frame_step
    randomization = d.servo_randomization if d.window and d.servo_randomization.active else None
    servo_gen = torch.Generator().manual_seed(seed + SERVO_SEED_OFFSET)
    batches = list(_batches(data, d, cfg.env.reward_lag, gen, count_only=True))
    bar = progress(total=d.epochs * len(batches), desc=f"phase 2 (direct{label})", unit="batch",
                   enabled=ctx.progress)  # fmt: skip
    try:
        for epoch in range(d.epochs):
            total, frames = 0.0, 0
            for batch in _batches(data, d, cfg.env.reward_lag, gen):
                extra = {}
                if randomization is not None:
                    extra["servo"] = draw_servo(randomization, len(batch[1]), servo_gen)
                reward = step(net, decoding, robot, data, batch, cfg.env.reward_lag, d.window,
                              **extra)  # fmt: skip
                optim.zero_grad(set_to_none=True)
                (-reward.mean()).backward()
                optim.step()
                total += float(reward.detach().sum())
                frames += reward.numel()
                bar.update(1)
            if log:
                log_metrics(ctx.logger, {"train/reward": total / max(frames, 1)}, step=epoch + 1)
    finally:
        bar.close()
    return net.cpu()


# the servo draws' generator: the run's seed plus this, apart from the windows' generator
SERVO_SEED_OFFSET = 7919


def _batches(data: DirectData, d: Any, lag: int, gen: torch.Generator, count_only: bool = False):
    """Frame rows ``[B]`` (per-frame mode) or window start positions ``[B / W]``, one epoch."""
    if not d.window:
        n = len(data)
        perm = torch.arange(n) if count_only else torch.randperm(n, generator=gen)
        for start in range(0, n, d.batch_size):
            yield perm[start : start + d.batch_size]
        return
    order, starts = window_starts(data.scene, data.frame, d.window + lag)
    if len(starts) == 0:
        from c3po.utils.errors import C3POError

        raise C3POError(
            f"phase2.direct.window: no scene of the training split has {d.window + lag} frames"
        )
    per_batch = max(1, d.batch_size // d.window)
    count = min(len(starts), max(per_batch, math.ceil(len(data) / d.window)))
    perm = torch.arange(len(starts)) if count_only else torch.randperm(len(starts), generator=gen)
    chosen = starts[perm[:count]]
    for start in range(0, count, per_batch):
        yield order, chosen[start : start + per_batch]


def _frame_step(
    net, decoding, robot: Robot, data: DirectData, rows, lag: int, window: int
) -> torch.Tensor:
    from c3po.objectives import phase2_reward

    q = decoding.joints(net(data.static_obs(rows)))
    return phase2_reward(data.target[rows], robot.keypoints(q))


def _window_step(
    net, decoding, robot: Robot, data: DirectData, batch, lag: int, window: int,
    servo: tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None = None,
) -> torch.Tensor:  # fmt: skip
    """Rewards ``[B, W]`` of windows played through the servo model (see the module docstring);
    ``servo``: per window, the velocity and gain scales and the latency of a perturbed servo
    (:func:`draw_servo`; None: the model's)."""
    return window_rewards(
        lambda obs: decoding.joints(net(obs)), robot, data, batch, lag, window, servo
    )


def window_rewards(
    act, robot: Robot, data: DirectData, batch, lag: int, window: int,
    servo: tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None = None,
) -> torch.Tensor:  # fmt: skip
    """Rewards ``[B, W]`` of the windows ``batch`` (``(order, starts)``, as :func:`_batches`
    gives them) played through the servo model, ``act``: actor inputs ``[B, d]`` -> joint
    commands ``[B, n]``; ``servo`` as :func:`_window_step`'s (phase 3's rehearsal uses it too)."""
    from c3po.envs.servo_model import PerturbedServo, ServoModel
    from c3po.objectives import phase2_reward

    order, starts = batch
    device = data.features.device
    servo_model = ServoModel(robot).to(device)
    positions = starts[:, None] + torch.arange(window)  # [B, W]
    rows = order[positions]
    if not data.io.closed_loop:  # the commands do not depend on q: one batched actor call
        commands = act(data.static_obs(rows.reshape(-1)))
        commands = commands.reshape(len(starts), window, -1)
    rest, scale = robot.rest.float().to(device), joint_scale(robot).to(device)
    q_seen = rest.expand(len(starts), robot.n)  # what a closed-loop actor sees at frame 0
    q, reached, perturbed = None, [], None
    for j in range(window):
        if data.io.closed_loop:
            obs = torch.cat([data.static_obs(rows[:, j]), q_features(q_seen, rest, scale)], -1)
            cmd = act(obs)
        else:
            cmd = commands[:, j]
        if q is None:
            q = cmd.detach()  # at rest at the first command, as the evaluation starts
            if servo is not None:
                perturbed = PerturbedServo(servo_model, q, *servo)
        q = servo_model(q, cmd) if perturbed is None else perturbed.step(cmd)
        q_seen = q
        reached.append(q)
    q_all = torch.stack(reached, 1)  # [B, W, n]
    target = data.target[order[positions + lag]]
    return phase2_reward(target, robot.keypoints(q_all))
