"""Hand and head orientations of a robot and of a skeleton, and the wrist/head errors (docs/phase3.md).

The phase-2 reward (paper Eq. 6-7) sees only the four arm segments; phase 3 corrects what it
ignores (paper Sec. IV-D): the rotation of the hands and the direction of the head. This module
gives both sides of that comparison.

Robot side (:class:`RobotFrames`, batched torch kinematics of the robot's own MJCF):

- a hand's body is the deepest body on that arm's chain, at or below the wrist keypoint, that a
  command joint outside the ``hand`` group moves (NAO: the WristYaw link; Baxter: the w2 link;
  C-3PO: the WristPitch link); its *tip* is the direction of the forearm (wrist minus elbow
  keypoint) at the zero pose, and its *thumb* is the direction the thumb would point at the zero
  pose if the palm faced the body's midline (the human "handshake" hand: a forward arm has its
  thumb up, a hanging arm its thumb forward). Both are fixed vectors of the hand body.
- the head's body is the deepest body that a ``head`` joint moves; its direction is the human's
  neutral Neck-to-Head direction carried along by the head's rotation away from the zero pose.

Skeleton side (NTU joints, torso frame): the hand's tip is ``Hand - Wrist``, its thumb the part
of ``Thumb - Wrist`` perpendicular to the tip; the head's direction is ``Head - Neck``.

Errors reported against a ground truth (degrees, :func:`wrist_head_errors`): the wrist error is
the rotation angle between the two poses' hand orientations (relative to the torso; the mean of
both hands), the head error the same for the head body. Zero means the same hand (head)
orientation; they include whatever the arm joints contribute to the hand's orientation.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import torch

from c3po.data.skeleton import JOINT
from c3po.robots.kinematics import TorchFK

_EPS = 1e-9
_SIDES = ("left", "right")
#: NTU joints of each hand: wrist, hand, thumb.
HAND_JOINTS = {
    "left": (JOINT["WristLeft"], JOINT["HandLeft"], JOINT["ThumbLeft"]),
    "right": (JOINT["WristRight"], JOINT["HandRight"], JOINT["ThumbRight"]),
}
NECK, HEAD = JOINT["Neck"], JOINT["Head"]


def unit(v: torch.Tensor) -> torch.Tensor:
    """``v / |v|`` along the last axis (norm floored, never NaN)."""
    return v / v.norm(dim=-1, keepdim=True).clamp_min(_EPS)


def perpendicular(v: torch.Tensor, axis: torch.Tensor) -> torch.Tensor:
    """The part of ``v`` perpendicular to the unit vector ``axis``, normalised."""
    return unit(v - (v * axis).sum(-1, keepdim=True) * axis)


def angle(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Angle (rad) between vectors along the last axis; finite gradients everywhere."""
    cross = torch.linalg.cross(a, b, dim=-1)
    return torch.atan2(torch.sqrt((cross * cross).sum(-1) + 1e-20), (a * b).sum(-1))


def rotation_angle(r1: torch.Tensor, r2: torch.Tensor) -> torch.Tensor:
    """Geodesic angle (rad) between rotations ``[..., 3, 3]``."""
    cos = ((r1.transpose(-1, -2) @ r2).diagonal(dim1=-2, dim2=-1).sum(-1) - 1.0) / 2.0
    return torch.arccos(cos.clamp(-1.0, 1.0))


def skeleton_hands(skeleton: torch.Tensor) -> dict[str, tuple[torch.Tensor, torch.Tensor]]:
    """Per side, the human hand's (tip, thumb) unit vectors ``[..., 3]`` from aligned joints."""
    out = {}
    for side, (wrist, hand, thumb) in HAND_JOINTS.items():
        tip = unit(skeleton[..., hand, :] - skeleton[..., wrist, :])
        out[side] = (tip, perpendicular(skeleton[..., thumb, :] - skeleton[..., wrist, :], tip))
    return out


def skeleton_head(skeleton: torch.Tensor) -> torch.Tensor:
    """The human head's direction ``[..., 3]``: unit(Head - Neck), aligned joints."""
    return unit(skeleton[..., HEAD, :] - skeleton[..., NECK, :])


def neutral_head(skeletons: torch.Tensor | np.ndarray) -> torch.Tensor:
    """The neutral head direction ``[3]``: the component-wise median of :func:`skeleton_head`
    over many frames (a person's head at rest leans forward of the neck a little)."""
    x = torch.as_tensor(np.asarray(skeletons), dtype=torch.float64)
    return unit(skeleton_head(x).median(dim=0).values).float()


class RobotFrames:
    """Torso-frame orientations of a robot's hand and head bodies (see the module docstring).

    Args:
        robot: a loaded :class:`c3po.robots.Robot`.

    Attributes:
        hands: per side the MuJoCo body id of the hand, or absent when the arm has none.
        head: body id of the head, or None when the robot has no head joint.
        tip, thumb: per side the hand's tip and thumb vectors in the hand body's frame.
    """

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        model = robot._raw_model
        self._model = model
        qpos = [int(model.jnt_qposadr[_joint_id(model, n)]) for n in robot.joint_names]
        group_of: dict[int, set[str]] = {}  # body id -> groups of the command joints on it
        for joint in robot.spec.joints:
            body = int(model.jnt_bodyid[_joint_id(model, joint.name)])
            group_of.setdefault(body, set()).add(joint.group)
        kp_bodies = [_keypoint_body(model, robot.spec.keypoints[k]) for k in ("LW", "RW")]
        self.hands: dict[str, int] = {}
        for side, wrist_body in zip(_SIDES, kp_bodies, strict=True):
            body = _deepest(model, wrist_body, group_of, exclude={"hand", "head"})
            if body is not None:
                self.hands[side] = body
        head_bodies = [b for b, groups in group_of.items() if "head" in groups]
        self.head = max(head_bodies, key=lambda b: _depth(model, b)) if head_bodies else None
        self._bodies = list(self.hands.values()) + ([self.head] if self.head is not None else [])
        points = []
        for body in self._bodies:
            points += [(body, np.zeros(3))] + [(body, np.eye(3)[k]) for k in range(3)]
        self._fk = TorchFK(model, qpos, int(robot.torso_body), points) if points else None
        zero = robot.clamp(torch.zeros(robot.n))
        self.zero = zero
        rot0 = self.rotations(zero)
        kp0 = robot.keypoints(zero)
        self.tip: dict[str, torch.Tensor] = {}
        self.thumb: dict[str, torch.Tensor] = {}
        for k, side in enumerate(_SIDES):
            if side not in self.hands:
                continue
            tip = unit(kp0[3 * k + 2] - kp0[3 * k + 1])
            medial = torch.tensor([0.0, -1.0 if side == "left" else 1.0, 0.0])
            palm = perpendicular(medial, tip)
            if palm.norm() < 0.5:  # forearm along the shoulder line: take "up" as the palm side
                palm = perpendicular(torch.tensor([0.0, 0.0, 1.0]), tip)
            thumb = (
                torch.linalg.cross(palm, tip) if side == "left" else torch.linalg.cross(tip, palm)
            )
            r = rot0[side]
            self.tip[side] = r.T @ tip
            self.thumb[side] = r.T @ unit(thumb)
        self.head_zero = rot0.get("head")

    def rotations(self, q: torch.Tensor) -> dict[str, torch.Tensor]:
        """Per frame body (``left``, ``right``, ``head``) its rotation ``[..., 3, 3]`` relative
        to the torso (columns: the body's axes in the torso frame)."""
        if self._fk is None:
            return {}
        pts = self._fk(q)  # [..., 4 * bodies, 3]
        names = list(self.hands) + (["head"] if self.head is not None else [])
        out = {}
        for i, name in enumerate(names):
            origin = pts[..., 4 * i, :]
            out[name] = torch.stack([pts[..., 4 * i + 1 + k, :] - origin for k in range(3)], -1)
        return out

    def hand_vectors(self, q: torch.Tensor) -> dict[str, tuple[torch.Tensor, torch.Tensor]]:
        """Per side the robot hand's (tip, thumb) unit vectors ``[..., 3]`` in the torso frame."""
        rot = self.rotations(q)
        return {s: (rot[s] @ self.tip[s], rot[s] @ self.thumb[s]) for s in self.hands}

    def head_vector(self, q: torch.Tensor, neutral: torch.Tensor) -> torch.Tensor | None:
        """The direction ``neutral [3]`` (torso frame at the zero pose) carried along by the
        head's rotation at ``q``: the robot's counterpart of :func:`skeleton_head`."""
        if self.head is None:
            return None
        local = self.head_zero.T @ neutral.to(self.head_zero.dtype)
        return self.rotations(q)["head"] @ local.to(q.dtype)


def wrist_head_errors(robot: Any, q: torch.Tensor, q_gt: torch.Tensor) -> dict[str, torch.Tensor]:
    """Per frame wrist and head errors in degrees between joint vectors ``q`` and ``q_gt``.

    ``wrist_deg [N]``: the rotation angle between the hand orientations (relative to the torso),
    mean of the two hands; ``head_deg [N]``: the same for the head. A robot without hands (head)
    gives no ``wrist_deg`` (``head_deg``) entry.
    """
    frames = RobotFrames(robot)
    with torch.no_grad():
        a, b = frames.rotations(q.float()), frames.rotations(q_gt.float())
    out = {}
    if frames.hands:
        per_hand = [rotation_angle(a[s], b[s]) for s in frames.hands]
        out["wrist_deg"] = torch.rad2deg(torch.stack(per_hand).mean(0))
    if frames.head is not None:
        out["head_deg"] = torch.rad2deg(rotation_angle(a["head"], b["head"]))
    return out


def _joint_id(model: mujoco.MjModel, name: str) -> int:
    return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name))


def _keypoint_body(model: mujoco.MjModel, name: str) -> int:
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    if sid >= 0:
        return int(model.site_bodyid[sid])
    return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name))


def _depth(model: mujoco.MjModel, body: int) -> int:
    depth = 0
    while body != 0:
        body = int(model.body_parentid[body])
        depth += 1
    return depth


def _is_below(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body != 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return ancestor == 0


def _deepest(
    model: mujoco.MjModel, start: int, group_of: dict[int, set[str]], exclude: set[str]
) -> int | None:
    """The deepest body at or below ``start`` holding a command joint of a group not in
    ``exclude``; ``start`` itself when none below it does."""
    found = [b for b, groups in group_of.items() if groups - exclude and _is_below(model, b, start)]
    if not found:
        return start
    return max(found, key=lambda b: _depth(model, b))
