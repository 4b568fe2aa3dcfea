"""Small hand-made skeletons for the data tests (independent of the synthetic generator)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from c3po.data.ntu import Body, SkeletonFile, write_skeleton
from c3po.data.skeleton import JOINT

# A standing person in the torso frame (x forward, y left, z up; SpineMid at the origin), metres.
_POSE = {
    "SpineBase": (0.0, 0.0, -0.25), "SpineMid": (0.0, 0.0, 0.0), "Neck": (0.0, 0.0, 0.32),
    "Head": (0.02, 0.0, 0.45), "SpineShoulder": (0.0, 0.0, 0.27),
    "ShoulderLeft": (0.0, 0.18, 0.25), "ElbowLeft": (0.0, 0.20, -0.03),
    "WristLeft": (0.02, 0.20, -0.28), "HandLeft": (0.03, 0.20, -0.35),
    "HandTipLeft": (0.04, 0.20, -0.42), "ThumbLeft": (0.07, 0.18, -0.34),
    "HipLeft": (0.0, 0.09, -0.30), "KneeLeft": (0.02, 0.09, -0.72),
    "AnkleLeft": (0.0, 0.09, -1.12), "FootLeft": (0.10, 0.09, -1.17),
}  # fmt: skip


def standing_pose() -> np.ndarray:
    """float64 [25, 3] rest pose in the torso frame; the right side mirrors the left."""
    pose = np.zeros((25, 3))
    for name, p in _POSE.items():
        pose[JOINT[name]] = p
        if name.endswith("Left"):
            pose[JOINT[name[:-4] + "Right"]] = (p[0], -p[1], p[2])
    return pose


# Torso frame -> Kinect camera space for a performer facing the sensor: forward is -Z,
# the performer's left is -X (X grows to the sensor's left), up is +Y. det = +1.
FACING_CAMERA = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])


def motion(n_frames: int = 40, seed: int = 0, jitter: float = 0.003) -> np.ndarray:
    """Camera-space joints [T, 25, 3]: the left arm waves up and down, plus sensor jitter."""
    rng = np.random.default_rng(seed)
    base = standing_pose()
    out = np.empty((n_frames, 25, 3))
    ls = JOINT["ShoulderLeft"]
    arm = [JOINT[n] for n in ("ElbowLeft", "WristLeft", "HandLeft", "HandTipLeft", "ThumbLeft")]
    for t in range(n_frames):
        pose = base.copy()
        a = 0.8 * np.sin(2 * np.pi * t / n_frames)  # rotation of the arm about the x axis
        c, s = np.cos(a), np.sin(a)
        rot = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        pose[arm] = (pose[arm] - pose[ls]) @ rot.T + pose[ls]
        out[t] = pose @ FACING_CAMERA.T + np.array([0.1, 0.2, 3.0])
    return out + rng.normal(scale=jitter, size=out.shape)


def bodies(joints: np.ndarray, body_id: int = 72057594037931101) -> list[list[Body]]:
    """One-body frames holding ``joints`` [T, 25, 3]."""
    return SkeletonFile.from_positions(joints, body_id=body_id).frames


def write_scene(folder: Path, stem: str, frames: list[list[Body]]) -> Path:
    path = folder / f"{stem}.skeleton"
    write_skeleton(path, SkeletonFile(frames, stem))
    return path
