"""The simulated teacher: taught postures for phase 3 from the training split (docs/phase3.md).

The paper collected its phase-3 ground truth by direct teaching (Sec. IV-D): a person moved a
real robot into the posture of each skeleton frame, 512 frames per class. Without a robot, this
teacher does the same in simulation, for any robot folder:

1. it samples ``frames_per_class`` frames of each class from the prepared dataset's *training*
   split (never the test split), reproducibly by seed;
2. it poses the arms by direction fitting (:func:`c3po.reference.fitting.fit_directions`,
   multi-start Adam inside the limits, the phase-2 reward of paper Eq. 6-7 as objective);
3. with the arm joints held, it turns the joints that do not move the arm keypoints (wrists,
   head) to match what phase 2 ignores: each hand's tip and thumb directions and the head's
   direction (:mod:`c3po.teach.frames`);
4. it adds teaching noise, Gaussian on every angle (radians; hand openings excluded), and
   clamps into the limits.

By default the teacher watches the clean (noise-free) skeleton when the dataset has one (the
synthetic set does): a human teacher watches the person, not the Kinect's estimate of them, and
the Kinect noise on hands and thumbs (about 2 cm) would otherwise swamp the hand's rotation.
The file still stores the raw aligned skeleton, which is what the policy sees.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch

from c3po.envs.actor_io import seen_joints
from c3po.objectives.reward import arm_keypoints, phase2_reward
from c3po.teach.format import GroundTruth
from c3po.teach.frames import (
    RobotFrames,
    angle,
    neutral_head,
    perpendicular,
    skeleton_hands,
    skeleton_head,
)
from c3po.utils.errors import C3POError
from c3po.utils.progress import progress
from c3po.utils.threads import torch_threads

WATCH = ("auto", "clean", "raw")


@dataclass
class TeacherConfig:
    """Settings of the simulated teacher (all recorded in the file's provenance).

    Attributes:
        frames_per_class: frames sampled per class from the training split (paper: 512).
        noise: standard deviation of the teaching noise on each joint angle (rad).
        seed: seed of the frame sampling, the fitting's random starts and the noise.
        watch: the skeleton the teacher matches: ``clean`` (the noise-free one), ``raw``, or
            ``auto`` (clean when the dataset has it, else raw).
        starts: random starts of the arm fit per frame.
        iters: Adam iterations of the arm fit.
        wrist_iters: Adam iterations of the wrist and head fit.
        rest_weight: weight of the rest-pose prior on the head joints in the wrist and head fit
            (per rad^2 of a joint's distance to the zero pose, times ``1/s^2 - 1`` where ``s``
            is how far the joint turns the head direction per radian, :func:`head_visibility`):
            a nod (``s`` near 1) gets none, a turn about a near-vertical neck (``s`` about
            0.13) a strong one, so the teacher does not read large yaws off small sideways leans.
        chunk: frames fitted together.
    """

    frames_per_class: int = 512
    noise: float = 0.01
    seed: int = 0
    watch: str = "auto"
    starts: int = 6
    iters: int = 200
    wrist_iters: int = 150
    rest_weight: float = 0.1
    chunk: int = 1024

    def check(self) -> None:
        """Raise C3POError on a setting outside its range."""
        if self.frames_per_class < 1:
            raise C3POError(f"frames per class must be at least 1, got {self.frames_per_class}")
        if not (self.noise >= 0 and math.isfinite(self.noise)):
            raise C3POError(f"teaching noise must be a finite angle >= 0 (rad), got {self.noise}")
        if self.watch not in WATCH:
            raise C3POError(f"watch must be one of {', '.join(WATCH)}, got {self.watch!r}")
        if not (self.rest_weight >= 0 and math.isfinite(self.rest_weight)):
            raise C3POError(f"rest weight must be finite and >= 0, got {self.rest_weight}")
        if self.starts < 1 or self.iters < 1 or self.wrist_iters < 0 or self.chunk < 1:
            raise C3POError("starts, iters and chunk must be at least 1, wrist_iters at least 0")


def sample_training_rows(split: Any, frames_per_class: int, seed: int) -> np.ndarray:
    """Row indices into ``split``: per class (in class order) ``frames_per_class`` frames drawn
    without replacement by ``seed`` (all of a class's frames when it has fewer), each class's
    rows sorted by scene and frame."""
    rng = np.random.default_rng(seed)
    out = []
    for c in np.unique(split.cls):
        rows = np.flatnonzero(split.cls == c)
        if len(rows) > frames_per_class:
            rows = rng.choice(rows, frames_per_class, replace=False)
        out.append(rows[np.lexsort((split.frame[rows], split.scene[rows]))])
    return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)


def free_joint_mask(
    robot: Any, frames: RobotFrames, samples: int = 8, seed: int = 0
) -> torch.Tensor:
    """Joints ``[n]`` the second stage turns: they move a hand or the head but no arm
    keypoint, and are not hand openings (found from the kinematics, so any robot works)."""
    gen = torch.Generator().manual_seed(seed)
    with torch.enable_grad():
        q = robot.random_q(samples, generator=gen).requires_grad_(True)
        rot = frames.rotations(q)
        moved = torch.zeros(robot.n, dtype=torch.bool)
        if rot:
            total = sum(r.pow(2).sum() + r.sum() for r in rot.values())
            (g_rot,) = torch.autograd.grad(total, q)
            moved = g_rot.abs().sum(0) > 1e-9
    mask = moved & ~seen_joints(robot, samples, seed)
    mask[robot.joints_in("hand")] = False
    return mask


def hand_head_scores(
    frames: RobotFrames,
    q: torch.Tensor,
    skeleton: torch.Tensor,
    neutral: torch.Tensor,
    tip_q: torch.Tensor | None = None,
) -> dict[str, torch.Tensor]:
    """Angles (rad) ``[B]`` between the robot's and the skeleton's hand tips, thumbs and head.

    The thumb angle is measured about the robot hand's own tip (the human thumb direction is
    projected perpendicular to it), so it is the hand's roll error even where the robot's
    wrist cannot bend like the human's. ``tip_q`` (default ``q``) is the joint vector the tip
    angles are computed from (the fit passes one whose arm joints carry no gradient).
    """
    human = skeleton_hands(skeleton)
    tips = frames.hand_vectors(q if tip_q is None else tip_q)
    out = {}
    for side, (_, thumb_r) in frames.hand_vectors(q).items():
        tip_h, thumb_h = human[side]
        tip_r = tips[side][0]
        out[f"{side}_tip"] = angle(tip_r, tip_h)
        out[f"{side}_thumb"] = angle(thumb_r, perpendicular(thumb_h, tip_r))
    head = frames.head_vector(q, neutral)
    if head is not None:
        out["head"] = angle(head, skeleton_head(skeleton))
    return out


def head_visibility(robot: Any, frames: RobotFrames, neutral: torch.Tensor) -> torch.Tensor:
    """Per joint ``[n]``: how fast the head direction turns (rad per rad) when the joint turns
    from the zero pose; 0 for joints that do not move the head. A nod turns the Neck-to-Head
    direction by its full angle (1), a yaw about a near-vertical neck by the sine of the
    neutral direction's lean (about 0.13 on the synthetic set)."""
    q = frames.zero.clone().unsqueeze(0).requires_grad_(True)
    with torch.enable_grad():
        v = frames.head_vector(q, neutral)
        if v is None:
            return torch.zeros(robot.n)
        jac = torch.stack([torch.autograd.grad(v[0, k], q, retain_graph=True)[0][0]
                           for k in range(3)])  # fmt: skip
    return jac.norm(dim=0).detach()


def fit_hands_head(
    robot: Any,
    frames: RobotFrames,
    q_arm: torch.Tensor,
    skeleton: torch.Tensor,
    neutral: torch.Tensor,
    free: torch.Tensor,
    iters: int,
    lr: float = 0.05,
    arm_weight: float = 4.0,
    rest_weight: float = 0.0,
) -> torch.Tensor:
    """``q_arm [B, n]`` (an arm fit) refined to match the hands and the head as well.

    The ``free`` joints (wrists, head) start from the zero pose; every joint but the hand
    openings moves, by Adam inside the limits, to maximise ``arm_weight`` times the four
    segments' ``exp(-2 delta)`` (paper Eq. 6-7) plus ``exp(-2 angle)`` of each hand's tip and
    thumb and of the head. The arm term keeps the arm directions; the arm joints still turn
    where that costs nothing (a straight elbow's yaw rolls the hand, as the wrist does). Hand
    tips act on the wrist joints only, so a wrist that cannot bend never bends the forearm.
    Each free head joint's squared distance to the zero pose, weighted by ``rest_weight`` times
    ``1/s^2 - 1`` (``s`` its :func:`head_visibility`), is added to the loss: the head turns
    only as far as the direction shows. The wrists get no such prior: a hand's roll is well
    shown by its thumb, and a prior would trap large wrist turns.
    """
    q0 = q_arm.clone()
    q0[:, free] = frames.zero[free]
    if iters == 0:
        return q0
    moving = torch.ones(robot.n, dtype=torch.bool)
    moving[robot.joints_in("hand")] = False
    prior = torch.zeros(robot.n)
    if rest_weight > 0:
        seen = head_visibility(robot, frames, neutral).clamp_min(1e-3)
        head = torch.zeros(robot.n, dtype=torch.bool)
        head[robot.joints_in("head")] = True
        prior = torch.where(head & free, rest_weight * (seen.pow(-2) - 1.0), 0.0)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    frac = ((q0 - lo) / (hi - lo)).clamp(1e-4, 1.0 - 1e-4)
    z = torch.logit(frac).requires_grad_(True)
    opt = torch.optim.Adam([z], lr=lr)
    target = arm_keypoints(skeleton)

    def joints(zz: torch.Tensor) -> torch.Tensor:
        return torch.where(moving, lo + (hi - lo) * torch.sigmoid(zz), q0)

    with torch.enable_grad():
        for i in range(iters):
            for group in opt.param_groups:
                group["lr"] = lr * (0.01 + 0.99 * 0.5 * (1.0 + math.cos(math.pi * i / iters)))
            opt.zero_grad(set_to_none=True)
            q = joints(z)
            tip_q = torch.where(free, q, q.detach())
            scores = hand_head_scores(frames, q, skeleton, neutral, tip_q)
            arm = phase2_reward(target, robot.keypoints(q)) * 4.0
            rest = (prior * (q - q0).pow(2)).sum()
            loss = rest - (
                arm_weight * arm.sum() + sum(torch.exp(-2.0 * a).sum() for a in scores.values())
            )
            loss.backward()
            opt.step()
    with torch.no_grad():
        return joints(z)


def teach(
    robot: Any, prepared: Any, config: TeacherConfig | None = None, *, show_progress: bool = True
) -> GroundTruth:
    """Taught postures for ``robot`` from the training split of ``prepared`` (a
    :class:`c3po.data.prepared.PreparedData`); see the module docstring for the steps."""
    from c3po.reference.fitting import fit_directions

    config = config or TeacherConfig()
    config.check()
    split = prepared.train
    if len(split) == 0:
        raise C3POError(f"{prepared.path}: the training split holds no frames")
    watch = config.watch
    if watch == "auto":
        watch = "clean" if split.clean is not None else "raw"
    if watch == "clean" and split.clean is None:
        raise C3POError(f"{prepared.path}: no clean skeleton in this dataset (use watch raw)")
    rows = sample_training_rows(split, config.frames_per_class, config.seed)
    source = split.clean if watch == "clean" else split.x
    watched = torch.as_tensor(source[rows], dtype=torch.float32)
    neutral = neutral_head(source)
    frames = RobotFrames(robot)
    free = free_joint_mask(robot, frames)
    gen = torch.Generator().manual_seed(config.seed)
    out = []
    bar = progress(total=len(rows), desc=f"teaching {robot.name}", unit="frame",
                   enabled=show_progress)  # fmt: skip
    with bar, torch_threads(1):
        for start in range(0, len(rows), config.chunk):
            skel = watched[start : start + config.chunk]
            fit = fit_directions(robot, arm_keypoints(skel), starts=config.starts,
                                 iters=config.iters, seed=config.seed + start)  # fmt: skip
            q_fit = fit_hands_head(robot, frames, fit.q, skel, neutral, free, config.wrist_iters,
                                   rest_weight=config.rest_weight)  # fmt: skip
            out.append(q_fit)
            bar.update(len(skel))
    q = torch.cat(out) if out else torch.zeros(0, robot.n)
    if config.noise > 0:
        angular = torch.tensor([u != "fraction" for u in robot.units])
        q = q + angular * config.noise * torch.randn(q.shape, generator=gen)
    q = robot.clamp(q)
    with torch.no_grad():
        keypoints = robot.keypoints(q)
    names = [str(s) for s in prepared.scenes]
    used = np.unique(split.scene[rows])
    remap = {int(s): i for i, s in enumerate(used)}
    # the settings, with "watch" resolved (auto -> the skeleton actually watched)
    provenance = {"source": "teacher", **asdict(config), "watch": watch,
                  "data": str(prepared.path),
                  "neutral_head": [round(float(v), 6) for v in neutral]}  # fmt: skip
    return GroundTruth(
        skeleton=np.asarray(split.x[rows], dtype=np.float32),
        q=q.numpy().astype(np.float32),
        keypoints=keypoints.numpy().astype(np.float32),
        scene=np.array([remap[int(s)] for s in split.scene[rows]], dtype=np.int32),
        cls=np.asarray(split.cls[rows], dtype=np.int64),
        frame=np.asarray(split.frame[rows], dtype=np.int32),
        scenes=tuple(names[int(s)] for s in used),
        classes=tuple(prepared.classes),
        robot=robot.name,
        joint_names=tuple(robot.joint_names),
        meta={"provenance": provenance},
    )


def teacher_quality(robot: Any, gt: GroundTruth, prepared: Any | None = None) -> dict[str, Any]:
    """How well the taught postures match the skeleton: the phase-2 reward (Eq. 6-7) against
    the raw skeleton (and the clean one when ``prepared`` holds it), and the residual hand and
    head angles (degrees) against the watched skeleton, overall and per class."""
    q = torch.as_tensor(gt.q)
    kp = torch.as_tensor(gt.keypoints)
    raw = torch.as_tensor(gt.skeleton)
    out: dict[str, Any] = {
        "frames": len(gt),
        "reward_raw": float(phase2_reward(arm_keypoints(raw), kp).mean()),
    }
    watched = raw
    if prepared is not None and prepared.train.clean is not None:
        rows = _rows_of(gt, prepared)
        clean = torch.as_tensor(prepared.train.clean[rows])
        out["reward_clean"] = float(phase2_reward(arm_keypoints(clean), kp).mean())
        if gt.provenance.get("watch") == "clean":
            watched = clean
    neutral = torch.tensor(gt.provenance.get("neutral_head") or neutral_head(raw).tolist())
    frames = RobotFrames(robot)
    with torch.no_grad():
        scores = hand_head_scores(frames, q, watched, neutral)
    for name, value in scores.items():
        out[f"{name}_deg"] = float(torch.rad2deg(value).mean())
    per_class = {}
    reward = phase2_reward(arm_keypoints(raw), kp)
    for c in np.unique(gt.cls):
        sel = torch.as_tensor(gt.cls == c)
        per_class[gt.classes[int(c)]] = {
            "frames": int(sel.sum()),
            "reward_raw": float(reward[sel].mean()),
        }
    out["per_class"] = per_class
    return out


def _rows_of(gt: GroundTruth, prepared: Any) -> np.ndarray:
    """Rows of the training split holding ``gt``'s frames (by scene name and frame)."""
    split = prepared.train
    names = {str(s): i for i, s in enumerate(prepared.scenes)}
    lookup = {
        (int(s), int(f)): r for r, (s, f) in enumerate(zip(split.scene, split.frame, strict=True))
    }
    rows = []
    for s, f in zip(gt.scene, gt.frame, strict=True):
        key = (names.get(gt.scenes[int(s)], -1), int(f))
        if key not in lookup:
            raise C3POError(
                f"frame {f} of scene {gt.scenes[int(s)]!r} is not in the training split of {prepared.path}"
            )
        rows.append(lookup[key])
    return np.asarray(rows)
