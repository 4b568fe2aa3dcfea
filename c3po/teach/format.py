"""The ground-truth file of taught postures (paper Sec. IV-D), its writer and its importer.

One ``.npz`` holds the frames a teacher posed the robot for (docs/phase3.md has the full
table). Per frame ``i``:

==================  =====================================================================
``skeleton``        float32 ``[N, 25, 3]`` NTU joints, metres: aligned to the torso frame
                    (paper Eq. 4-5) or in Kinect camera space, as ``skeleton_space`` says
``q``               float32 ``[N, n]`` the robot's joint vector, in the order of ``joint_names``
``keypoints``       optional float32 ``[N, 6, 3]`` the robot's LS, LE, LW, RS, RE, RW (torso
                    frame); computed from ``q`` by the robot's kinematics when absent
``scene``           int ``[N]`` index into ``scenes`` (the source scene's name)
``class``           int ``[N]`` index into ``classes`` (motion class names)
``frame``           optional int ``[N]`` frame index in the source scene (-1: unknown)
==================  =====================================================================

File level: ``robot`` (the robot's name), ``joint_names`` (``[n]`` strings), ``skeleton_space``
(``torso`` or ``camera``) and ``meta``, a JSON object with ``format_version`` and
``provenance`` (``{"source": "teacher", ...settings}`` or ``{"source": "recorded", ...}``).

:func:`load_ground_truth` checks every key, shape and value against the robot and returns a
:class:`GroundTruth` in the robot's command order with the skeleton aligned; anything wrong is a
one-line :class:`~c3po.utils.errors.InputFileError` naming the file and the key (and, for a bad value,
the frame and the joint).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from c3po.data.skeleton import JOINT_NAMES, NUM_JOINTS
from c3po.utils.errors import InputFileError

FORMAT_VERSION = 1
SPACES = ("torso", "camera")
LIMIT_TOLERANCE = 1e-4  # rad (or fraction): float32 rounding of a value on its limit
_REQUIRED = ("skeleton", "q", "scene", "class", "scenes", "classes", "robot", "joint_names",
             "skeleton_space", "meta")  # fmt: skip


@dataclass
class GroundTruth:
    """Taught postures for one robot; row ``i`` is one frame.

    ``skeleton`` is always aligned (torso frame); ``q`` is in the robot's command order.
    """

    skeleton: np.ndarray  # float32 [N, 25, 3] aligned
    q: np.ndarray  # float32 [N, n]
    keypoints: np.ndarray  # float32 [N, 6, 3]
    scene: np.ndarray  # int32 [N] into scenes
    cls: np.ndarray  # int64 [N] into classes
    frame: np.ndarray  # int32 [N], -1 where unknown
    scenes: tuple[str, ...]
    classes: tuple[str, ...]
    robot: str
    joint_names: tuple[str, ...]
    meta: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None

    def __len__(self) -> int:
        return len(self.q)

    @property
    def provenance(self) -> dict[str, Any]:
        """Where the postures come from: ``{"source": "teacher" | "recorded", ...}``."""
        return dict(self.meta.get("provenance", {}))


def save_ground_truth(path: str | os.PathLike, gt: GroundTruth) -> Path:
    """Write ``gt`` (aligned skeleton) as a ground-truth ``.npz``, atomically; returns the path."""
    from c3po.data.prepare import save_npz

    meta = dict(gt.meta)
    meta["format_version"] = FORMAT_VERSION
    save_npz(
        path,
        {
            "skeleton": np.asarray(gt.skeleton, dtype=np.float32),
            "q": np.asarray(gt.q, dtype=np.float32),
            "keypoints": np.asarray(gt.keypoints, dtype=np.float32),
            "scene": np.asarray(gt.scene, dtype=np.int32),
            "class": np.asarray(gt.cls, dtype=np.int64),
            "frame": np.asarray(gt.frame, dtype=np.int32),
            "scenes": np.asarray(gt.scenes, dtype=str),
            "classes": np.asarray(gt.classes, dtype=str),
            "robot": np.asarray(gt.robot),
            "joint_names": np.asarray(gt.joint_names, dtype=str),
            "skeleton_space": np.asarray("torso"),
            "meta": np.asarray(json.dumps(meta, sort_keys=True)),
        },
    )
    return Path(path)


def load_ground_truth(path: str | os.PathLike, robot: Any) -> GroundTruth:
    """Read and validate a ground-truth file for ``robot`` (a :class:`c3po.robots.Robot`).

    Checks: every required key present with its shape; the file's robot is ``robot``; the joint
    names are exactly the robot's (any order: columns are put into the command order); every
    value finite and every angle inside the robot's limits; indices inside ``scenes`` /
    ``classes``. A camera-space skeleton is aligned (paper Eq. 4-5, :mod:`c3po.data.align`).
    """
    path = Path(path)
    arrays = _read(path)

    def fail(key: str, message: str) -> InputFileError:
        return InputFileError(path, f"key '{key}': {message}")

    meta = _meta(arrays, fail)
    name = _scalar_str(arrays, "robot", fail)
    if name != robot.name:
        raise fail("robot", f"the file is for robot {name!r}, not {robot.name!r}")
    space = _scalar_str(arrays, "skeleton_space", fail)
    if space not in SPACES:
        raise fail("skeleton_space", f"{space!r} is neither 'torso' nor 'camera'")
    names = arrays["joint_names"]
    if names.ndim != 1 or names.dtype.kind not in "US":
        raise fail("joint_names", f"expected a list of names, got shape {names.shape}")
    names = [str(n) for n in names]
    if len(names) != robot.n:
        raise fail("joint_names", f"{len(names)} joints, robot {robot.name!r} has {robot.n}")
    for n in names:
        if n not in robot.joint_names:
            raise fail("joint_names", f"unknown joint {n!r} for robot {robot.name!r}")
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise fail("joint_names", f"joint {dup!r} appears twice")

    skeleton = _float(arrays, "skeleton", fail)
    n = len(skeleton) if skeleton.ndim else 0
    if skeleton.ndim != 3 or skeleton.shape[1:] != (NUM_JOINTS, 3):
        raise fail("skeleton", f"shape {skeleton.shape}, expected (N, 25, 3)")
    q = _float(arrays, "q", fail)
    if q.shape != (n, robot.n):
        raise fail("q", f"shape {q.shape}, expected ({n}, {robot.n}) (frames, joint_names)")
    _finite(skeleton, "skeleton", JOINT_NAMES, fail)
    _finite(q, "q", names, fail)
    q = q[:, [names.index(j) for j in robot.joint_names]]  # command order
    _within_limits(q, robot, fail)
    if "keypoints" in arrays:
        kp = _float(arrays, "keypoints", fail)
        if kp.shape != (n, 6, 3):
            raise fail("keypoints", f"shape {kp.shape}, expected ({n}, 6, 3)")
        _finite(kp, "keypoints", ("LS", "LE", "LW", "RS", "RE", "RW"), fail)
    else:
        with torch.no_grad():
            kp = robot.keypoints(torch.as_tensor(q)).numpy()
    scenes = _strings(arrays, "scenes", fail)
    classes = _strings(arrays, "classes", fail)
    scene = _index(arrays, "scene", n, len(scenes), "scenes", fail)
    cls = _index(arrays, "class", n, len(classes), "classes", fail)
    if "frame" in arrays:
        frame = arrays["frame"]
        if frame.shape != (n,) or frame.dtype.kind not in "iu":
            raise fail("frame", f"shape {frame.shape} ({frame.dtype}), expected ({n},) integers")
    else:
        frame = np.full(n, -1)
    if space == "camera":
        from c3po.data.align import align

        skeleton = align(skeleton.astype(np.float64))
    return GroundTruth(
        skeleton=skeleton.astype(np.float32), q=q.astype(np.float32),
        keypoints=kp.astype(np.float32), scene=scene.astype(np.int32), cls=cls.astype(np.int64),
        frame=frame.astype(np.int32), scenes=scenes, classes=classes, robot=name,
        joint_names=tuple(robot.joint_names), meta=meta, path=path,
    )  # fmt: skip


# ----------------------------------------------------------------------------------- helpers
def _read(path: Path) -> dict[str, np.ndarray]:
    from c3po.data.prepared import read_archive

    return read_archive(path, "ground-truth file", _REQUIRED)


def _meta(arrays: dict[str, np.ndarray], fail: Any) -> dict[str, Any]:
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError:
        raise fail("meta", "not valid JSON") from None
    if not isinstance(meta, dict):
        raise fail("meta", "expected a JSON object")
    version = meta.get("format_version")
    if not isinstance(version, int) or isinstance(version, bool):
        raise fail("meta", "no integer 'format_version'")
    if version > FORMAT_VERSION:
        raise fail(
            "meta", f"format_version {version} is newer than this c3po reads ({FORMAT_VERSION})"
        )
    provenance = meta.get("provenance")
    if not isinstance(provenance, dict) or provenance.get("source") not in ("teacher", "recorded"):
        raise fail("meta", "'provenance' must be an object with source 'teacher' or 'recorded'")
    return meta


def _scalar_str(arrays: dict[str, np.ndarray], key: str, fail: Any) -> str:
    value = arrays[key]
    if value.ndim != 0 or value.dtype.kind not in "US":
        raise fail(key, f"expected one string, got shape {value.shape} ({value.dtype})")
    return str(value)


def _strings(arrays: dict[str, np.ndarray], key: str, fail: Any) -> tuple[str, ...]:
    value = arrays[key]
    if value.ndim != 1 or (len(value) and value.dtype.kind not in "US"):
        raise fail(key, f"expected a list of names, got shape {value.shape} ({value.dtype})")
    return tuple(str(v) for v in value)


def _float(arrays: dict[str, np.ndarray], key: str, fail: Any) -> np.ndarray:
    value = arrays[key]
    if value.dtype.kind not in "fiu":
        raise fail(key, f"expected numbers, got {value.dtype}")
    return value.astype(np.float64)


def _finite(value: np.ndarray, key: str, names: Any, fail: Any) -> None:
    bad = ~np.isfinite(value)
    if bad.any():
        where = np.argwhere(bad)[0]
        raise fail(key, f"non-finite value at frame {where[0]}, {names[where[1]]!r}")


def _within_limits(q: np.ndarray, robot: Any, fail: Any) -> None:
    lim = robot.limits.double().numpy()
    low, high = q < lim[:, 0] - LIMIT_TOLERANCE, q > lim[:, 1] + LIMIT_TOLERANCE
    bad = low | high
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise fail(
            "q",
            f"frame {i}: joint {robot.joint_names[j]!r} = {q[i, j]:.4f} is outside its limits "
            f"[{lim[j, 0]:.4f}, {lim[j, 1]:.4f}]",
        )
    np.clip(q, lim[:, 0], lim[:, 1], out=q)


def _index(
    arrays: dict[str, np.ndarray], key: str, n: int, size: int, into: str, fail: Any
) -> np.ndarray:
    value = arrays[key]
    if value.shape != (n,) or value.dtype.kind not in "iu":
        raise fail(key, f"shape {value.shape} ({value.dtype}), expected ({n},) integers")
    if n and (value.min() < 0 or value.max() >= size):
        raise fail(key, f"indexes past '{into}' ({size} entries)")
    return value
