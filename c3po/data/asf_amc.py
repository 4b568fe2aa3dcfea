"""Acclaim ASF skeletons and AMC motions (the CMU and HDM05 mocap formats) to joint positions.

The ASF gives each bone a rest ``direction`` and ``length`` in the global frame, a local frame
(``axis`` angles and their order) and its degrees of freedom (``dof``); ``:hierarchy`` gives the
parents. An AMC frame gives the root's translation and rotation (``:root order``) and each bone's
dof values. Forward kinematics (vectorised over frames): a bone's local rotation is
``C @ M @ C^-1``, ``C`` the rotation of its ``axis`` and ``M`` that of its dof values (the first
listed applied first), composed with the parent's; the bone's end is its start plus the
rotated ``direction * length``. Each bone is named by its end point, which is where the next
bone starts (``lhumerus`` is the elbow, ``lwrist`` the wrist: CMU splits the forearm into
``lradius`` and ``lwrist``); ``root`` is the pelvis.

Lengths are in the ASF's ``:units length`` (CMU and HDM05: 0.45, i.e. a length of ``L`` is
``L / 0.45`` inches); :attr:`~c3po.data.bvh.Motion.units` carries it in metres. The frame rate
is 120 Hz (both databases capture at 120 Hz); ``--fps`` is not the source's rate.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from c3po.data.bvh import Motion, axis_rotations
from c3po.utils.errors import C3POError, InputFileError

#: The capture rate of CMU and HDM05 AMC files (the format does not store it).
AMC_FPS = 120.0
_INCH = 0.0254


@dataclass
class _Bone:
    name: str
    direction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis_order: str = "xyz"
    dof: list[str] = field(default_factory=list)
    parent: str = ""


@dataclass
class Skeleton:
    """An ASF skeleton: bones by name (root first, parents before children), the root's dof
    order and rest frame, and the length unit in metres."""

    bones: dict[str, _Bone]
    root_order: list[str]
    root_axis: np.ndarray
    root_axis_order: str
    root_position: np.ndarray
    unit_m: float
    source: str


def find_asf(amc: str | os.PathLike, asf: str | os.PathLike | None = None) -> Path:
    """The ASF of ``amc``: ``asf`` if given, else beside it the same stem (``walk.asf`` for
    ``walk.amc``), the subject's (``02.asf`` for CMU's ``02_05.amc``), an ASF whose stem starts
    the AMC's (HDM05's ``HDM_mm.asf`` for ``HDM_mm_..._120.amc``), or the folder's only ASF; a
    one-line error else (pass ``--asf FILE``)."""
    amc = Path(amc)
    if asf is not None:
        asf = Path(asf)
        if not asf.is_file():
            raise InputFileError(asf, "no such file (--asf)")
        return asf
    folder = amc.parent
    found = sorted(p for p in folder.iterdir() if p.suffix.lower() == ".asf")
    stem = amc.stem.lower()
    for p in found:
        if p.stem.lower() == stem:
            return p
    for p in found:
        if stem.split("_")[0] == p.stem.lower():
            return p
    starts = [p for p in found if stem.startswith(p.stem.lower() + "_")]
    if starts:
        return max(starts, key=lambda p: len(p.stem))
    if len(found) == 1:
        return found[0]
    what = f"{len(found)} .asf files and none matches" if found else "no .asf skeleton"
    raise InputFileError(amc, f"{what} beside it: give its skeleton with --asf FILE.asf")


def read_asf(path: str | os.PathLike) -> Skeleton:
    """The bones of an ASF file; a one-line :class:`InputFileError` naming the line if malformed."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc}") from None
    bones: dict[str, _Bone] = {"root": _Bone("root")}
    root_order = ["tx", "ty", "tz", "rx", "ry", "rz"]
    root_axis, root_axis_order, root_pos = np.zeros(3), "xyz", np.zeros(3)
    unit = 1.0
    section, bone = "", None
    try:
        for i, raw in enumerate(lines):
            number = i + 1
            text = raw.split("#")[0].strip()
            if not text:
                continue
            fields = text.split()
            key = fields[0].lower()
            if key.startswith(":"):
                section = key
                continue
            if section == ":units" and key == "length":
                unit = float(fields[1])
            elif section == ":root":
                if key == "order":
                    root_order = [f.lower() for f in fields[1:]]
                elif key == "axis":
                    root_axis_order = fields[1].lower()
                elif key == "position":
                    root_pos = np.array([float(v) for v in fields[1:4]])
                elif key == "orientation":
                    root_axis = np.array([float(v) for v in fields[1:4]])
            elif section == ":bonedata":
                if key == "begin":
                    bone = _Bone("")
                elif key == "end":
                    if bone is None or not bone.name:
                        raise InputFileError(path, "a bone without a name", line=number)
                    bones[bone.name] = bone
                    bone = None
                elif bone is not None:
                    if key == "name":
                        bone.name = fields[1]
                    elif key == "direction":
                        bone.direction = np.array([float(v) for v in fields[1:4]])
                    elif key == "length":
                        bone.length = float(fields[1])
                    elif key == "axis":
                        bone.axis = np.array([float(v) for v in fields[1:4]])
                        bone.axis_order = fields[4].lower() if len(fields) > 4 else "xyz"
                    elif key == "dof":
                        bone.dof = [f.lower() for f in fields[1:]]
            elif section == ":hierarchy" and key not in ("begin", "end"):
                for child in fields[1:]:
                    if child not in bones or fields[0] not in bones:
                        raise InputFileError(
                            path, f"the hierarchy names an undefined bone "
                            f"{child if child not in bones else fields[0]!r}", line=number,
                        )  # fmt: skip
                    bones[child].parent = fields[0]
    except (ValueError, IndexError):
        raise InputFileError(path, f"not a number or a missing value: {text[:40]!r}",
                             line=number) from None  # fmt: skip
    orphans = [b for b in bones if b != "root" and not bones[b].parent]
    if len(bones) == 1 or orphans:
        what = f"bones without a parent: {', '.join(orphans[:4])}" if orphans else "no bones"
        raise InputFileError(path, f"not a usable ASF skeleton ({what})")
    ordered: dict[str, _Bone] = {"root": bones["root"]}
    while len(ordered) < len(bones):
        for name, b in bones.items():
            if name not in ordered and b.parent in ordered:
                ordered[name] = b
    return Skeleton(ordered, root_order, root_axis, root_axis_order, root_pos, _INCH / unit,
                    str(path))  # fmt: skip


def _euler(angles: np.ndarray, order: str) -> np.ndarray:
    """``[T, 3, 3]`` of ``angles [T, 3]`` (degrees about x, y, z) applied in ``order`` (e.g.
    ``xyz``: x first, so ``Rz @ Ry @ Rx``)."""
    out = np.broadcast_to(np.eye(3), (len(angles), 3, 3)).copy()
    for axis in order:
        out = axis_rotations(axis, angles[:, "xyz".index(axis)]) @ out
    return out


def read_amc(
    path: str | os.PathLike, asf: str | os.PathLike | None = None, fps: float = AMC_FPS
) -> Motion:
    """Joint positions of an AMC motion with its ASF skeleton (:func:`find_asf`).

    One-line :class:`InputFileError` s: no ASF found, a bone of the AMC that the ASF lacks, a
    value count that does not match the bone's dof, a value that is not a number, no frame.
    """
    path = Path(path)
    skel = read_asf(find_asf(path, asf))
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc}") from None
    names = list(skel.bones)
    cols = {n: i for i, n in enumerate(names)}
    widths = {
        n: (len(skel.root_order) if n == "root" else len(b.dof)) for n, b in skel.bones.items()
    }
    frames: list[np.ndarray] = []
    current: np.ndarray | None = None
    for i, raw in enumerate(lines):
        text = raw.strip()
        if not text or text.startswith("#") or text.startswith(":"):
            continue
        fields = text.split()
        if len(fields) == 1 and fields[0].isdigit():
            current = np.zeros((len(names), 6))
            frames.append(current)
            continue
        if current is None:
            raise InputFileError(path, f"values before the first frame number: {text[:30]!r}",
                                 line=i + 1)  # fmt: skip
        name = fields[0]
        if name not in cols:
            raise InputFileError(
                path, f"bone {name!r} is not in the skeleton {Path(skel.source).name}",
                line=i + 1,
            )  # fmt: skip
        if len(fields) - 1 != widths[name]:
            raise InputFileError(
                path, f"bone {name!r}: {len(fields) - 1} values, its dof in "
                f"{Path(skel.source).name} has {widths[name]}", line=i + 1,
            )  # fmt: skip
        try:
            current[cols[name], : widths[name]] = [float(v) for v in fields[1:]]
        except ValueError:
            raise InputFileError(path, f"not a number: {text[:40]!r}", line=i + 1) from None
    if not frames:
        raise InputFileError(path, "holds no frame")
    data = np.stack(frames)  # [T, bones, 6]
    positions = _forward(skel, data)
    rest = _forward(skel, np.zeros((1, len(names), 6)), rest=True)[0]
    return Motion(names, positions, rest, float(fps), str(path), units=skel.unit_m)


def _dof_rotation(dof: list[str], values: np.ndarray) -> np.ndarray:
    """The rotation ``[T, 3, 3]`` of ``values [T, len(dof)]`` for the rotational dof in order."""
    out = np.broadcast_to(np.eye(3), (len(values), 3, 3)).copy()
    for k, d in enumerate(dof):
        if d in ("rx", "ry", "rz"):
            out = axis_rotations(d[1], values[:, k]) @ out
    return out


def _forward(skel: Skeleton, data: np.ndarray, rest: bool = False) -> np.ndarray:
    """Bone end points ``[T, B, 3]`` (the root: its position) of AMC values ``data [T, B, 6]``."""
    t = len(data)
    rot: dict[str, np.ndarray] = {}
    end: dict[str, np.ndarray] = {}
    for b, (name, bone) in enumerate(skel.bones.items()):
        if name == "root":
            order = skel.root_order
            values = data[:, 0, : len(order)]
            trans = np.tile(skel.root_position, (t, 1))
            if not rest:
                for k, d in enumerate(order):
                    if d in ("tx", "ty", "tz"):
                        trans[:, "xyz".index(d[1])] += values[:, k]
            c = _euler(skel.root_axis[None], skel.root_axis_order)[0]
            m = _dof_rotation(order, values if not rest else np.zeros_like(values))
            rot[name] = c @ m @ c.T
            end[name] = trans
            continue
        if not bone.parent:
            raise C3POError(f"{skel.source}: bone {name!r} has no parent")
        c = _euler(bone.axis[None], bone.axis_order)[0]
        m = _dof_rotation(bone.dof, data[:, b, : len(bone.dof)])
        rot[name] = rot[bone.parent] @ (c @ m @ c.T)
        # a bone's rest direction is global: rotate it by the motion, not by the rest frames
        offset = bone.direction * bone.length
        end[name] = end[bone.parent] + np.einsum("tij,j->ti", rot[name], offset)
    return np.stack([end[n] for n in skel.bones], axis=1)
