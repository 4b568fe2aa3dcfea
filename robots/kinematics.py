"""Batched, differentiable forward kinematics in torch, built from a compiled ``MjModel``.

Only the bodies on the chains from the world to the torso body and to the keypoint bodies are
kept. Each body's transform relative to its parent is the constant ``(body_pos, body_quat)``
followed by its hinge joints, rotated about ``jnt_axis`` through ``jnt_pos`` by
``qpos - qpos0`` exactly as ``mj_kinematics`` does. Keypoints are returned in the torso body
frame. Joints outside the command vector are held at ``qpos0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import torch


def _quat_to_mat(quat: np.ndarray) -> np.ndarray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=np.float64))
    return mat.reshape(3, 3)


@dataclass
class _Body:
    parent: int  # index into the kept-body list, -1 for the world
    rot: np.ndarray  # [3, 3] constant rotation relative to the parent
    pos: np.ndarray  # [3]
    joints: list[tuple[int, np.ndarray, np.ndarray]]  # (command column or -1, axis, anchor)


class TorchFK:
    """Keypoint forward kinematics ``q [..., n] -> [..., K, 3]`` in the torso frame.

    Args:
        model: the compiled MuJoCo model.
        qpos_index: qpos address of each command joint (length n).
        torso_body: body id of the torso frame.
        points: ``(body id, local offset [3])`` per keypoint (a site or a body origin).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        qpos_index: list[int],
        torso_body: int,
        points: list[tuple[int, np.ndarray]],
    ) -> None:
        column_of_qpos = {adr: col for col, adr in enumerate(qpos_index)}
        needed: set[int] = set()
        for body in [torso_body] + [b for b, _ in points]:
            while body != 0:
                needed.add(body)
                body = int(model.body_parentid[body])
        order = sorted(needed)  # MuJoCo numbers parents before children
        index = {b: i for i, b in enumerate(order)}
        self._bodies: list[_Body] = []
        for b in order:
            joints = []
            for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
                jtype = model.jnt_type[j]
                adr = int(model.jnt_qposadr[j])
                if jtype == mujoco.mjtJoint.mjJNT_HINGE:
                    joints.append(
                        (
                            column_of_qpos.get(adr, -1),
                            model.jnt_axis[j].copy(),
                            model.jnt_pos[j].copy(),
                        )
                    )
                elif adr in column_of_qpos:
                    raise ValueError(f"command joint at qpos {adr} is not a hinge")
                # non-command slide/ball/free joints stay at qpos0: identity for a fixed base
            parent = int(model.body_parentid[b])
            self._bodies.append(
                _Body(
                    parent=index.get(parent, -1),
                    rot=_quat_to_mat(model.body_quat[b]),
                    pos=model.body_pos[b].copy(),
                    joints=joints,
                )
            )
        # The angle offset qpos0 of every command joint (mj_kinematics rotates by q - qpos0).
        self._qpos0 = np.array([model.qpos0[a] for a in qpos_index], dtype=np.float64)
        self._torso = index[torso_body]
        self._points = [(index[b], np.asarray(off, dtype=np.float64)) for b, off in points]
        self.n = len(qpos_index)
        self._cache: dict[tuple[torch.dtype, torch.device], dict[str, torch.Tensor]] = {}

    def _constants(self, dtype: torch.dtype, device: torch.device) -> dict[str, torch.Tensor]:
        key = (dtype, device)
        if key not in self._cache:

            def t(x: np.ndarray) -> torch.Tensor:
                return torch.as_tensor(np.asarray(x), dtype=dtype, device=device)

            consts: dict[str, torch.Tensor] = {"qpos0": t(self._qpos0)}
            for i, body in enumerate(self._bodies):
                consts[f"rot{i}"] = t(body.rot)
                consts[f"pos{i}"] = t(body.pos)
                for k, (_, axis, anchor) in enumerate(body.joints):
                    kx = np.array(
                        [[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]
                    )
                    consts[f"K{i}_{k}"] = t(kx)
                    consts[f"KK{i}_{k}"] = t(kx @ kx)
                    consts[f"anchor{i}_{k}"] = t(anchor)
            consts["offsets"] = t(np.stack([off for _, off in self._points]))
            self._cache[key] = consts
        return self._cache[key]

    def __call__(self, q: torch.Tensor) -> torch.Tensor:
        if q.shape[-1] != self.n:
            raise ValueError(f"expected q[..., {self.n}], got shape {tuple(q.shape)}")
        if not q.is_floating_point():
            q = q.to(torch.get_default_dtype())
        c = self._constants(q.dtype, q.device)
        batch = q.shape[:-1]
        angles = q - c["qpos0"]
        sin, cos = torch.sin(angles), torch.cos(angles)
        eye = torch.eye(3, dtype=q.dtype, device=q.device)
        rots: list[torch.Tensor] = []  # world rotation of each kept body [..., 3, 3]
        poss: list[torch.Tensor] = []  # world position [..., 3]
        for i, body in enumerate(self._bodies):
            if body.parent < 0:
                rot = c[f"rot{i}"].expand(*batch, 3, 3)
                pos = c[f"pos{i}"].expand(*batch, 3)
            else:
                prot, ppos = rots[body.parent], poss[body.parent]
                rot = prot @ c[f"rot{i}"]
                pos = ppos + (prot @ c[f"pos{i}"].unsqueeze(-1)).squeeze(-1)
            for k, (col, _, _) in enumerate(body.joints):
                if col < 0:
                    continue
                s = sin[..., col, None, None]
                co = cos[..., col, None, None]
                local = eye + s * c[f"K{i}_{k}"] + (1.0 - co) * c[f"KK{i}_{k}"]
                anchor = c[f"anchor{i}_{k}"]
                # pos' = (pos + R a) - R L a : rotating about the anchor keeps it fixed
                ra = (rot @ anchor.unsqueeze(-1)).squeeze(-1)
                rot = rot @ local
                pos = pos + ra - (rot @ anchor.unsqueeze(-1)).squeeze(-1)
            rots.append(rot)
            poss.append(pos)
        pts = torch.stack(
            [
                poss[b] + (rots[b] @ c["offsets"][k].unsqueeze(-1)).squeeze(-1)
                for k, (b, _) in enumerate(self._points)
            ],
            dim=-2,
        )  # [..., K, 3] world
        trot, tpos = rots[self._torso], poss[self._torso]
        return (pts - tpos.unsqueeze(-2)) @ trot  # R^T (p - x), row-vector form
