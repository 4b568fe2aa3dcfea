"""Skeleton alignment to the robot torso frame (paper Eq. 4-5).

Camera-space Kinect joints ``p`` become ``R^T (p - p_SpineMid)`` where the columns of ``R`` are
the torso axes expressed in camera space:

- ``u = unit(SpineBase - SpineMid)`` points down the spine;
- ``y = v = unit(ShoulderLeft - ShoulderRight)`` points to the performer's left (the authors'
  code uses left minus right; the paper's text says right minus left, which would mirror);
- ``x = unit(u x v)`` points forward (out of the chest);
- ``z = x x y`` points up (towards the head).

Choices where the paper is silent: ``u x v`` is normalised (the authors did not, a ~1 % scale
error whenever the spine is not perpendicular to the shoulder line) so ``R`` is a proper rotation
(orthonormal, det +1: no reflection, hence no left/right mirroring); the spine only fixes the
tilt about the shoulder axis, the shoulder line is exactly the y axis; positions stay in metres
(no scaling). A degenerate frame (coincident shoulders, or a spine parallel to the shoulders)
yields a finite, arbitrary frame rather than NaN.

One implementation serves numpy arrays and torch tensors (any leading batch shape, torch
differentiable); :func:`align_torch` is the tensor entry point used by batched retargeting.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from c3po.data.skeleton import JOINT

SPINE_BASE = JOINT["SpineBase"]
SPINE_MID = JOINT["SpineMid"]
SHOULDER_LEFT = JOINT["ShoulderLeft"]
SHOULDER_RIGHT = JOINT["ShoulderRight"]
_EPS = 1e-9  # metres; below this a direction is undefined


def _is_torch(x: Any) -> bool:
    return type(x).__module__.startswith("torch")


def unit(a: Any) -> Any:
    """``a / |a|`` along the last axis, with the norm floored at _EPS (never NaN)."""
    if _is_torch(a):
        n = a.norm(dim=-1, keepdim=True).clamp_min(_EPS)
    else:
        n = np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), _EPS)
    return a / n


def _cross(a: Any, b: Any) -> Any:
    if _is_torch(a):
        import torch

        return torch.linalg.cross(a, b, dim=-1)
    return np.cross(a, b)


def _stack_columns(x: Any, y: Any, z: Any) -> Any:
    if _is_torch(x):
        import torch

        return torch.stack((x, y, z), dim=-1)
    return np.stack((x, y, z), axis=-1)


def torso_rotation(joints: Any) -> Any:
    """Rotation ``R [..., 3, 3]`` whose columns are the torso x, y, z axes in camera space.

    ``joints``: ``[..., 25, 3]`` camera-space positions (numpy or torch). ``R`` is orthonormal with
    determinant +1, so ``R^T`` maps camera-space vectors into the torso frame.
    """
    u = joints[..., SPINE_BASE, :] - joints[..., SPINE_MID, :]
    y = unit(joints[..., SHOULDER_LEFT, :] - joints[..., SHOULDER_RIGHT, :])
    x = unit(_cross(u, y))
    z = _cross(x, y)
    return _stack_columns(x, y, z)


def align(joints: Any) -> Any:
    """Joints ``[..., 25, 3]`` in the torso frame: SpineMid at the origin, x forward, y left, z up.

    Accepts numpy arrays (float32 or float64; the result keeps the dtype) and torch tensors.
    """
    rot = torso_rotation(joints)
    centred = joints - joints[..., SPINE_MID : SPINE_MID + 1, :]
    # Row vectors: (R^T p)^T = p^T R.
    return centred @ rot


def align_torch(joints: Any) -> Any:
    """:func:`align` for torch tensors (numpy input is converted); differentiable, batched."""
    import torch

    if not isinstance(joints, torch.Tensor):
        joints = torch.as_tensor(np.asarray(joints))
    return align(joints)
