"""Reference motions: keyframe playback through the servo, augmentation into Phase-1 data, and
automatic keyframes fitted to the canonical human motions (docs/robots.md, "Reference motions").

A keyframe sets the commanded target (joints it omits take the rest value), reached by linear
interpolation over ``move`` seconds from the previous target, then held for ``hold`` seconds;
each sequence starts from the rest pose. Playing the targets through the servo model at 20 Hz
gives the recording, which lags the targets like the authors' V-REP recordings did. The noise
added to the cycled recordings is that of the paper's robot-motion data (Sec. IV-B).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch
import yaml

from c3po.data.skeleton import CLASSES, CONTROL_DT
from c3po.data.synth import canonical_motion
from c3po.objectives.reward import arm_keypoints
from c3po.reference.fitting import fit_directions
from c3po.robots.spec import Keyframe, MotionsSpec
from c3po.utils.atomic import write_text
from c3po.utils.errors import C3POError

if TYPE_CHECKING:
    from c3po.robots.robot import Robot

NOISE_KINDS: tuple[str, ...] = ("gaussian", "uniform")


def keyframe_targets(robot: Robot, keyframes: tuple[Keyframe, ...] | list[Keyframe]) -> np.ndarray:
    """Commanded targets ``[T, n]`` at 20 Hz (first row: the rest pose), clamped to limits."""
    rest = robot.rest.double().numpy()
    lo, hi = robot.limits.double().numpy().T
    rows = [rest]
    previous = rest
    for frame in keyframes:
        target = rest.copy()
        for name, value in frame.q.items():
            target[robot.joint_names.index(name)] = value
        target = np.clip(target, lo, hi)
        steps = max(1, int(round(frame.move / CONTROL_DT)))
        for s in range(1, steps + 1):
            rows.append(previous + (target - previous) * (s / steps))
        rows.extend([target] * int(round(frame.hold / CONTROL_DT)))
        previous = target
    return np.stack(rows)


def record_keyframes(
    robot: Robot, motions: MotionsSpec, sim: str = "servo"
) -> dict[str, np.ndarray]:
    """Play every class's keyframes through the simulator at 20 Hz; ``{class: [T, n]}`` rad.

    All classes run together as one batch; each recording starts at rest at the rest pose.
    """
    names = [c for c in CLASSES if c in motions.classes]
    if not names:
        return {}
    targets = [keyframe_targets(robot, motions.classes[c]) for c in names]
    length = max(len(t) for t in targets)
    padded = np.stack([np.concatenate([t, np.repeat(t[-1:], length - len(t), 0)]) for t in targets])
    simulator = robot.simulator(batch=len(names), sim=sim, seed=0)
    q = simulator.reset(q=robot.rest)
    out = np.empty((len(names), length, robot.n), dtype=np.float32)
    out[:, 0] = q.numpy()
    for k in range(1, length):
        out[:, k] = simulator.step(torch.from_numpy(padded[:, k]).float()).numpy()
    # MuJoCo joint limits are soft: clip the few 1e-7 rad excursions so recordings obey limits
    lo, hi = robot.limits.numpy().T
    out = np.clip(out, lo, hi)
    return {c: out[i, : len(targets[i])].copy() for i, c in enumerate(names)}


def augment(
    robot: Robot,
    recordings: dict[str, np.ndarray],
    frames_per_class: int = 20000,
    noise: str = "gaussian",
    scale: float = 0.05,
    seed: int = 0,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Cycle each recording to ``frames_per_class`` frames and add joint noise.

    ``noise="gaussian"``: sigma ``scale`` rad (the authors' code); ``"uniform"``: +-``scale``
    (the paper). Hand joints get no noise; results are clamped to the limits. Returns
    ``(q [M, n] float32, class ids [M] int64)``, classes in ``CLASSES`` order.
    """
    if noise not in NOISE_KINDS:
        raise C3POError(f"noise: expected one of {', '.join(NOISE_KINDS)}, got {noise!r}")
    if frames_per_class < 1:
        raise C3POError(f"frames_per_class: must be >= 1, got {frames_per_class}")
    gen = torch.Generator().manual_seed(seed)
    noisy = torch.ones(robot.n, dtype=torch.bool)
    noisy[robot.joints_in("hand")] = False
    qs, ids = [], []
    for cid, cls in enumerate(CLASSES):
        if cls not in recordings:
            continue
        rec = torch.as_tensor(recordings[cls], dtype=torch.float32)
        q = rec[torch.arange(frames_per_class) % len(rec)]
        if noise == "gaussian":
            eps = torch.randn(q.shape, generator=gen) * scale
        else:
            eps = (2.0 * torch.rand(q.shape, generator=gen) - 1.0) * scale
        qs.append(robot.clamp(q + eps * noisy))
        ids.append(torch.full((frames_per_class,), cid, dtype=torch.int64))
    if not qs:
        raise C3POError(f"robot {robot.name!r}: no reference motions to augment")
    return torch.cat(qs), torch.cat(ids)


def canonical_arm_keypoints(cls: str) -> np.ndarray:
    """The arm keypoints ``[T, 6, 3]`` of class ``cls``'s canonical human motion at 20 Hz."""
    seq = np.asarray(canonical_motion(cls, fps=1.0 / CONTROL_DT), dtype=np.float64)
    return arm_keypoints(seq)


def auto_keyframes(
    robot: Robot,
    human: dict[str, np.ndarray] | None = None,
    via_points: int = 8,
    fps: float = 1.0 / CONTROL_DT,
    iters: int = 150,
    starts: int = 8,
    seed: int = 0,
    continuity_tol: float = 0.02,
    classes: Sequence[str] = CLASSES,
) -> MotionsSpec:
    """Reference keyframes obtained by fitting the robot to a human template of each class.

    ``human`` maps class names to arm-keypoint sequences ``[T, 6, 3]`` (or full 25-joint
    skeletons ``[T, 25, 3]``) in the aligned torso frame at ``fps``; by default the canonical
    sequences of :func:`c3po.data.synth.canonical_motion` for ``classes``. Each sequence is
    subsampled to ``via_points`` frames, all fitted at once with
    :func:`~c3po.reference.fitting.fit_directions`; along each
    sequence the keyframe is the start solution nearest to the previous keyframe among those
    within ``continuity_tol`` of the best reward (the first keyframe is measured from the rest
    pose), so that the keyframes move continuously, then polished by a single-start fit from
    there. The timing follows the human sequence.
    """
    if human is None:
        human = {cls: canonical_arm_keypoints(cls) for cls in classes}
    seqs: dict[str, np.ndarray] = {}
    for cls, seq in human.items():
        if cls not in CLASSES:
            raise C3POError(f"unknown class {cls!r} (expected {', '.join(CLASSES)})")
        seq = np.asarray(seq, dtype=np.float64)
        if seq.ndim != 3 or seq.shape[1] not in (6, 25) or seq.shape[2] != 3:
            raise C3POError(f"{cls}: expected a [T, 6, 3] or [T, 25, 3] sequence, got {seq.shape}")
        seqs[cls] = arm_keypoints(seq) if seq.shape[1] == 25 else seq
    names = [c for c in CLASSES if c in seqs]
    picks = {
        c: np.unique(np.linspace(0, len(seqs[c]) - 1, max(2, via_points)).round().astype(int))
        for c in names
    }
    # Every via-point of every class is fitted in one multi-start batch; then, along each
    # sequence, the start closest to the previous keyframe is taken among the near-best ones.
    target = torch.as_tensor(np.concatenate([seqs[c][picks[c]] for c in names])).float()
    fit = fit_directions(robot, target, starts=starts, iters=iters, seed=seed)
    solutions: dict[str, list[torch.Tensor]] = {}
    row = 0
    for c in names:
        chosen: list[torch.Tensor] = []
        previous = robot.rest
        for _ in picks[c]:
            cand, rew = fit.candidates[row], fit.candidate_rewards[row]
            near_best = rew >= rew.max() - continuity_tol
            distance = (cand - previous).abs().max(dim=-1).values
            pick = torch.where(near_best, distance, torch.inf).argmin()
            chosen.append(cand[pick])
            previous = cand[pick]
            row += 1
        solutions[c] = chosen
    # Polish the chosen solutions from where they are (one start: stays in the same basin).
    chosen_q = torch.stack([q for c in names for q in solutions[c]])
    polished = fit_directions(robot, target, starts=1, iters=iters, init=chosen_q, seed=seed).q
    row = 0
    for c in names:
        solutions[c] = list(polished[row : row + len(solutions[c])])
        row += len(solutions[c])
    classes = {}
    for c in names:
        times = picks[c] / fps
        frames = []
        for k, q in enumerate(solutions[c]):
            move = 0.6 if k == 0 else float(times[k] - times[k - 1])
            hold = 0.3 if k == len(solutions[c]) - 1 else 0.0
            qd = {name: float(v) for name, v in zip(robot.joint_names, q.tolist(), strict=True)}
            frames.append(Keyframe(q=qd, move=move, hold=hold))
        classes[c] = tuple(frames)
    rest = {name: float(v) for name, v in zip(robot.joint_names, robot.rest.tolist(), strict=True)}
    return MotionsSpec(path=None, rest=rest, classes=classes)


def motions_to_yaml(robot: Robot, motions: MotionsSpec, units: str = "deg") -> str:
    """The ``motions.yaml`` text of ``motions`` (angles rounded to 0.1 degree / 1e-4 rad)."""
    factor, digits = (180.0 / math.pi, 1) if units == "deg" else (1.0, 4)

    def angles(q: dict[str, float]) -> dict[str, float]:
        return {name: round(q[name] * factor, digits) for name in robot.joint_names if name in q}

    data = {
        "units": units,
        "rest": angles(motions.rest),
        "classes": {
            cls: [
                {"q": angles(f.q), "move": round(f.move, 3), "hold": round(f.hold, 3)}
                for f in frames
            ]
            for cls, frames in motions.classes.items()
        },
    }
    header = f"# Reference keyframes of {robot.name}, generated by c3po robots keyframes\n"
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def write_motions(path: str | Path, robot: Robot, motions: MotionsSpec, units: str = "deg") -> Path:
    """Write ``motions.yaml`` atomically (temp file + rename); returns the path.

    The file reads back with :func:`c3po.robots.spec.parse_motions_yaml` (docs/robots.md)."""
    path = Path(path)
    text = motions_to_yaml(robot, motions, units)
    return write_text(path, text)
