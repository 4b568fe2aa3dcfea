"""BVH motion-capture files: hierarchy and motion to joint positions (docs/data.md).

A compact numpy reader, vectorised over frames: the hierarchy (``ROOT`` / ``JOINT`` / ``End
Site``, ``OFFSET``, ``CHANNELS``) is parsed line by line, the ``MOTION`` block is read as one
float array, and forward kinematics composes, per joint and for every frame at once, the
parent's transform, the joint's translation and its rotation channels in the order the file
lists them (any order, e.g. ``Zrotation Xrotation Yrotation``: the matrix is
``R(first) @ R(second) @ R(third)``, the convention of BVH). Position channels are read on any
joint: they give the joint's translation from its parent in place of its ``OFFSET``.
End sites are points named ``<joint>_end`` (the top of the head, the finger tips).

The positions stay in the file's units and axes; :mod:`c3po.data.kinect_map` maps them to the
pipeline's 25 Kinect joints in camera space.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from c3po.utils.errors import InputFileError

_AXES = {"x": 0, "y": 1, "z": 2}


def axis_rotations(axis: str, degrees: np.ndarray) -> np.ndarray:
    """Rotation matrices ``[T, 3, 3]`` about ``axis`` (``x``, ``y`` or ``z``) by ``degrees [T]``
    (right-handed, counter-clockwise looking down the axis)."""
    a = np.radians(np.asarray(degrees, dtype=np.float64))
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((len(a), 3, 3))
    i = _AXES[axis]
    j, k = (i + 1) % 3, (i + 2) % 3
    out[:, i, i] = 1.0
    out[:, j, j] = c
    out[:, k, k] = c
    out[:, j, k] = -s
    out[:, k, j] = s
    return out


@dataclass
class Motion:
    """Joint positions of a mocap clip, in the file's units and axes.

    ``names``: every joint and end site (``<joint>_end``), parents first; ``positions``: float64
    ``[T, J, 3]`` per frame; ``rest``: ``[J, 3]`` with every rotation zero and no translation
    channel (the skeleton's rest pose, from which :mod:`c3po.data.kinect_map` tells the up axis
    and the units); ``fps``: the file's frame rate; ``source``: the path; ``units``: the unit
    the file declares in metres (ASF ``:units length``), None when it declares none.
    """

    names: list[str]
    positions: np.ndarray
    rest: np.ndarray
    fps: float
    source: str
    units: float | None = None

    def index(self) -> dict[str, int]:
        """Joint name -> column of :attr:`positions`."""
        return {n: i for i, n in enumerate(self.names)}


@dataclass
class _Node:
    name: str
    parent: int
    offset: np.ndarray
    channels: list[str]
    line: int
    has_channels: bool = False


def read_bvh(path: str | os.PathLike) -> Motion:
    """Joint positions of every frame of a BVH file (module docstring).

    A one-line :class:`InputFileError` naming the file and line for a malformed hierarchy (an
    unknown keyword, a joint without ``CHANNELS``, unbalanced braces), a missing or truncated
    ``MOTION`` block (fewer frames than ``Frames:`` says), a frame line with the wrong number
    of values, or a value that is not a number.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc}") from None
    lines = text.splitlines()
    nodes, motion_line = _hierarchy(path, lines)
    frames, frame_time, first = _motion_header(path, lines, motion_line)
    width = sum(len(n.channels) for n in nodes)
    data = np.empty((frames, width))
    row, number = 0, first
    while row < frames:
        if number >= len(lines):
            raise InputFileError(
                path, f"truncated: {row} of the {frames} frames that 'Frames:' announces",
                line=number,
            )  # fmt: skip
        fields = lines[number].split()
        number += 1
        if not fields:
            continue
        if len(fields) != width:
            raise InputFileError(
                path, f"frame {row + 1}: {len(fields)} values, expected {width} (the channels "
                "of the hierarchy)", line=number,
            )  # fmt: skip
        try:
            data[row] = [float(v) for v in fields]
        except ValueError:
            bad = next(v for v in fields if not _is_float(v))
            raise InputFileError(
                path, f"frame {row + 1}: not a number: {bad[:20]!r}", line=number
            ) from None
        row += 1
    positions = _forward(nodes, data)
    rest = _forward(nodes, np.zeros((1, width)), rest=True)[0]
    return Motion([n.name for n in nodes], positions, rest, 1.0 / frame_time, str(path))


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _hierarchy(path: Path, lines: list[str]) -> tuple[list[_Node], int]:
    """The joints (parents first) and the index of the ``MOTION`` line."""
    nodes: list[_Node] = []
    stack: list[int] = []  # open nodes
    pending: tuple[str, int] | None = None  # a name waiting for its '{'
    seen_root = False
    for i, raw in enumerate(lines):
        fields = raw.split()
        if not fields:
            continue
        key = fields[0].upper()
        number = i + 1
        if key == "HIERARCHY":
            continue
        if key == "MOTION":
            if stack or pending or not nodes:
                raise InputFileError(path, "MOTION before the hierarchy is complete", line=number)
            return nodes, i
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and (seen_root or stack):
                raise InputFileError(path, "a second ROOT (one skeleton per file)", line=number)
            if key == "JOINT" and not stack:
                raise InputFileError(path, "JOINT outside a ROOT", line=number)
            if len(fields) < 2:
                raise InputFileError(path, f"{fields[0]} without a name", line=number)
            seen_root = True
            pending = (" ".join(fields[1:]), number)
        elif key == "END":
            if not stack:
                raise InputFileError(path, "End Site outside a joint", line=number)
            pending = (nodes[stack[-1]].name + "_end", -number)
        elif key == "{":
            if pending is None:
                raise InputFileError(path, "'{' without a joint", line=number)
            name, at = pending
            nodes.append(_Node(name, stack[-1] if stack else -1, np.zeros(3), [], at))
            stack.append(len(nodes) - 1)
            pending = None
        elif key == "}":
            if not stack:
                raise InputFileError(path, "unbalanced '}'", line=number)
            node = nodes[stack.pop()]
            if node.line > 0 and not node.has_channels:
                raise InputFileError(
                    path, f"joint {node.name!r} has no CHANNELS (missing channels)", line=node.line
                )
        elif key == "OFFSET":
            if not stack or len(fields) != 4:
                raise InputFileError(path, "OFFSET needs 3 numbers inside a joint", line=number)
            try:
                nodes[stack[-1]].offset = np.array([float(v) for v in fields[1:]])
            except ValueError:
                raise InputFileError(path, "OFFSET: not a number", line=number) from None
        elif key == "CHANNELS":
            if not stack or nodes[stack[-1]].line < 0:
                raise InputFileError(path, "CHANNELS outside a joint", line=number)
            try:
                count = int(fields[1])
            except (IndexError, ValueError):
                raise InputFileError(path, "CHANNELS needs a count", line=number) from None
            names = [c.lower() for c in fields[2:]]
            if len(names) != count:
                raise InputFileError(
                    path, f"CHANNELS {count} lists {len(names)} channels (missing channels)",
                    line=number,
                )  # fmt: skip
            for c in names:
                if len(c) != 9 or c[0] not in _AXES or c[1:] not in ("position", "rotation"):
                    raise InputFileError(path, f"unknown channel {c!r}", line=number)
            nodes[stack[-1]].channels = names
            nodes[stack[-1]].has_channels = True
        else:
            raise InputFileError(
                path, f"unexpected {fields[0][:20]!r} in the hierarchy", line=number
            )
    if not nodes:
        raise InputFileError(path, "no HIERARCHY (not a BVH file)")
    raise InputFileError(path, "truncated: no MOTION block after the hierarchy", line=len(lines))


def _motion_header(path: Path, lines: list[str], at: int) -> tuple[int, float, int]:
    """``(frames, frame time, index of the first frame line)`` after ``MOTION`` at ``at``."""
    values: dict[str, str] = {}
    i = at + 1
    while i < len(lines) and len(values) < 2:
        text = lines[i].strip()
        i += 1
        if not text:
            continue
        key, _, value = text.partition(":")
        key = key.strip().lower()
        if key not in ("frames", "frame time"):
            raise InputFileError(path, f"expected 'Frames:' and 'Frame Time:', got {text[:30]!r}",
                                 line=i)  # fmt: skip
        values[key] = value.strip()
    if len(values) < 2:
        raise InputFileError(path, "truncated: MOTION without 'Frames:' and 'Frame Time:'", line=i)
    try:
        frames, dt = int(values["frames"]), float(values["frame time"])
    except ValueError:
        raise InputFileError(path, "'Frames:' or 'Frame Time:' is not a number", line=i) from None
    if frames < 1 or not dt > 0:
        raise InputFileError(path, f"{frames} frames of {dt} s: nothing to read", line=i)
    return frames, dt, i


def _forward(nodes: list[_Node], data: np.ndarray, rest: bool = False) -> np.ndarray:
    """Positions ``[T, J, 3]`` of ``nodes`` from channel values ``data [T, C]``; ``rest``: no
    position channel (the offsets only)."""
    t = len(data)
    rot = np.empty((len(nodes), t, 3, 3))
    pos = np.empty((len(nodes), t, 3))
    col = 0
    for j, node in enumerate(nodes):
        local_r = np.broadcast_to(np.eye(3), (t, 3, 3)).copy()
        trans = np.broadcast_to(node.offset, (t, 3)).copy()
        moved = False
        for c in node.channels:
            axis = c[0]
            if c.endswith("rotation"):
                local_r = local_r @ axis_rotations(axis, data[:, col])
            elif not rest:
                if not moved:
                    trans[:] = 0.0
                    moved = True
                trans[:, _AXES[axis]] = data[:, col]
            col += 1
        if node.parent < 0:
            rot[j], pos[j] = local_r, trans
        else:
            p = node.parent
            rot[j] = rot[p] @ local_r
            pos[j] = pos[p] + np.einsum("tij,tj->ti", rot[p], trans)
    return pos.transpose(1, 0, 2)
