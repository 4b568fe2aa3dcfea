"""Mocap skeletons to the pipeline's 25 Kinect v2 joints in camera space (docs/data.md).

A mocap reader (:mod:`c3po.data.bvh`, :mod:`c3po.data.asf_amc`) gives named joint positions in
the file's units and axes. This module

1. picks the joint-name table of the skeleton (:data:`TABLES`: CMU BVH in its MotionBuilder and
   3ds Max releases, CMU-DAZ, Mixamo, LAFAN1, Reallusion Character Creator, CMU/HDM05 ASF
   bones), or takes the user's ``--joint-map FILE.yaml`` (Kinect joint -> mocap joint name),
   and reads one position per Kinect joint; the joints a table leaves out are derived
   (:func:`derive`);
2. scales to metres: the unit the file declares (ASF), the one given (``--units``), or the one
   that makes the rest-pose skeleton a human height (:func:`detect_unit`);
3. turns the skeleton's up axis (Y-up or Z-up, from the rest pose's spine) to the camera's y,
   and places the performer facing the camera (on average over the clip) about 3 m away: its
   left hand on the camera's -x
   side (Kinect camera space: x to the sensor's left, y up, z away from the sensor), the side
   where a synthetic performer's left hand is (c3po.data.synth).

Only names decide which side is left, so a performer's left arm stays the robot's left arm.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from c3po.data.bvh import Motion
from c3po.data.skeleton import FPS, JOINT, JOINT_NAMES, NUM_JOINTS
from c3po.utils.errors import C3POError, InputFileError

#: The Kinect joints every skeleton must give (the rest are derived when absent).
REQUIRED: tuple[str, ...] = (
    "SpineBase", "SpineShoulder", "Head",
    "ShoulderLeft", "ElbowLeft", "WristLeft", "ShoulderRight", "ElbowRight", "WristRight",
    "HipLeft", "KneeLeft", "AnkleLeft", "HipRight", "KneeRight", "AnkleRight",
)  # fmt: skip

#: Length units in metres, as ``--units`` names them. ``cmu``: the CMU/HDM05 ASF unit
#: (1/0.45 inch), which the CMU BVH releases keep.
UNITS: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254, "cmu": 0.0254 / 0.45}
#: The rest-pose height (lowest to highest point along the up axis) the unit detection aims at.
TYPICAL_HEIGHT_M = 1.6
#: The distance (m) from the camera at which the performer is placed, and the camera's height
#: above the floor (the floor is at y = -CAMERA_HEIGHT_M).
DISTANCE_M = 3.0
CAMERA_HEIGHT_M = 1.0


def _sides(table: dict[str, tuple[str, ...]]) -> dict[str, tuple[str, ...]]:
    """``table`` with its ``{L}``/``{R}``-templated ``...Left`` entries doubled to both sides."""
    out: dict[str, tuple[str, ...]] = {}
    for key, names in table.items():
        if key.endswith("Left"):
            for side, long, short, letter in (
                ("Left", "Left", "l", "L"),
                ("Right", "Right", "r", "R"),
            ):
                out[key[:-4] + side] = tuple(n.format(Side=long, s=short, S=letter) for n in names)
        else:
            out[key] = names
    return out


#: Kinect joint -> candidate mocap joint names (the first present wins), per naming.
#: ``{Side}`` is ``Left``/``Right``, ``{s}`` ``l``/``r``, ``{S}`` ``L``/``R``; ``X_end`` is the end
#: site of joint ``X``. BVH names are joint *starts* (``LeftArm`` is the shoulder); ASF names are
#: bone *ends* (``lhumerus`` is the elbow).
TABLES: dict[str, dict[str, tuple[str, ...]]] = {
    # CMU BVH, MotionBuilder-friendly release (cgspeed): Hips, LowerBack, Spine, Spine1, Neck...
    "cmu": _sides({
        "SpineBase": ("Hips",), "SpineMid": ("Spine",), "SpineShoulder": ("Neck",),
        "Neck": ("Neck1",), "Head": ("Head",),
        "ShoulderLeft": ("{Side}Arm",), "ElbowLeft": ("{Side}ForeArm",),
        "WristLeft": ("{Side}Hand",), "HandLeft": ("{Side}HandIndex1", "{Side}FingerBase"),
        "HandTipLeft": ("{Side}HandIndex1_end", "{Side}FingerBase_end"),
        "ThumbLeft": ("{S}Thumb_end",),
        "HipLeft": ("{Side}UpLeg",), "KneeLeft": ("{Side}Leg",), "AnkleLeft": ("{Side}Foot",),
        "FootLeft": ("{Side}ToeBase",),
    }),
    # CMU BVH, 3ds Max-friendly release (cgspeed): Hips, lowerback, Chest, Chest2, lowerneck...
    "cmu-3dsmax": _sides({
        "SpineBase": ("Hips",), "SpineMid": ("Chest",), "SpineShoulder": ("lowerneck",),
        "Neck": ("Neck",), "Head": ("Head",),
        "ShoulderLeft": ("{Side}Shoulder",), "ElbowLeft": ("{Side}Elbow",),
        "WristLeft": ("{Side}Wrist",), "HandLeft": ("{S}Fingers",),
        "HandTipLeft": ("{S}Fingers_end",), "ThumbLeft": ("{S}Thumb_end",),
        "HipLeft": ("{Side}Hip",), "KneeLeft": ("{Side}Knee",), "AnkleLeft": ("{Side}Ankle",),
        "FootLeft": ("{Side}Toe",),
    }),
    # CMU BVH with DAZ / Poser names: hip, abdomen, chest, neck, head, lCollar, lShldr...
    "cmu-daz": _sides({
        "SpineBase": ("hip",), "SpineMid": ("abdomen",), "SpineShoulder": ("neck",),
        "Head": ("head",),
        "ShoulderLeft": ("{s}Shldr",), "ElbowLeft": ("{s}ForeArm",), "WristLeft": ("{s}Hand",),
        "HandLeft": ("{s}Mid1",), "HandTipLeft": ("{s}Mid2_end", "{s}Mid3_end", "{s}Mid2"),
        "ThumbLeft": ("{s}Thumb2_end", "{s}Thumb3_end", "{s}Thumb2"),
        "HipLeft": ("{s}Thigh",), "KneeLeft": ("{s}Shin",), "AnkleLeft": ("{s}Foot",),
        "FootLeft": ("{s}Toe", "{s}Foot_end"),
    }),
    # Mixamo (names after any "mixamorig:" prefix): Hips, Spine, Spine1, Spine2, Neck, Head...
    "mixamo": _sides({
        "SpineBase": ("Hips",), "SpineMid": ("Spine1",), "SpineShoulder": ("Neck",),
        "Head": ("Head",),
        "ShoulderLeft": ("{Side}Arm",), "ElbowLeft": ("{Side}ForeArm",),
        "WristLeft": ("{Side}Hand",), "HandLeft": ("{Side}HandMiddle1",),
        "HandTipLeft": ("{Side}HandMiddle4", "{Side}HandMiddle3_end", "{Side}HandMiddle3"),
        "ThumbLeft": ("{Side}HandThumb4", "{Side}HandThumb3_end", "{Side}HandThumb3"),
        "HipLeft": ("{Side}UpLeg",), "KneeLeft": ("{Side}Leg",), "AnkleLeft": ("{Side}Foot",),
        "FootLeft": ("{Side}ToeBase",),
    }),
    # LAFAN1 (Ubisoft La Forge): Hips, Spine, Spine1, Spine2, Neck, Head, LeftShoulder...
    "lafan1": _sides({
        "SpineBase": ("Hips",), "SpineMid": ("Spine1",), "SpineShoulder": ("Neck",),
        "Head": ("Head",),
        "ShoulderLeft": ("{Side}Arm",), "ElbowLeft": ("{Side}ForeArm",),
        "WristLeft": ("{Side}Hand",), "HandTipLeft": ("{Side}Hand_end",),
        "HipLeft": ("{Side}UpLeg",), "KneeLeft": ("{Side}Leg",), "AnkleLeft": ("{Side}Foot",),
        "FootLeft": ("{Side}Toe",),
    }),
    # Reallusion Character Creator / iClone / ActorCore (CC3+ rig): CC_Base_Hip, CC_Base_Waist,
    # CC_Base_Spine01, CC_Base_Spine02, CC_Base_NeckTwist01, CC_Base_L_Clavicle...
    "character-creator": _sides({
        "SpineBase": ("CC_Base_Hip",), "SpineMid": ("CC_Base_Spine01",),
        "SpineShoulder": ("CC_Base_NeckTwist01",), "Neck": ("CC_Base_NeckTwist02",),
        "Head": ("CC_Base_Head",),
        "ShoulderLeft": ("CC_Base_{S}_Upperarm",), "ElbowLeft": ("CC_Base_{S}_Forearm",),
        "WristLeft": ("CC_Base_{S}_Hand",), "HandLeft": ("CC_Base_{S}_Mid1",),
        "HandTipLeft": ("CC_Base_{S}_Mid3_end", "CC_Base_{S}_Mid3"),
        "ThumbLeft": ("CC_Base_{S}_Thumb3_end", "CC_Base_{S}_Thumb3"),
        "HipLeft": ("CC_Base_{S}_Thigh",), "KneeLeft": ("CC_Base_{S}_Calf",),
        "AnkleLeft": ("CC_Base_{S}_Foot",), "FootLeft": ("CC_Base_{S}_ToeBase",),
    }),
    # CMU / HDM05 ASF bones, each named by its end point: root, lowerback, upperback, thorax...
    "cmu-asf": _sides({
        "SpineBase": ("root",), "SpineMid": ("lowerback",), "SpineShoulder": ("thorax",),
        "Neck": ("lowerneck",), "Head": ("upperneck",),
        "ShoulderLeft": ("{s}clavicle",), "ElbowLeft": ("{s}humerus",),
        "WristLeft": ("{s}wrist",), "HandLeft": ("{s}hand",), "HandTipLeft": ("{s}fingers",),
        "ThumbLeft": ("{s}thumb",),
        "HipLeft": ("{s}hipjoint",), "KneeLeft": ("{s}femur",), "AnkleLeft": ("{s}tibia",),
        "FootLeft": ("{s}foot",),
    }),
}  # fmt: skip


def strip_namespace(name: str) -> str:
    """``Hips`` for ``mixamorig:Hips`` (and ``mixamorig1:Hips``, ``Armature|Hips``)."""
    return name.replace("|", ":").rsplit(":", 1)[-1]


def _resolve(table: dict[str, tuple[str, ...]], names: dict[str, int]) -> dict[str, int] | None:
    """Kinect joint -> column for ``table`` over ``names`` (mocap name -> column); None when a
    :data:`REQUIRED` joint has no name there."""
    out = {}
    for key, candidates in table.items():
        col = next((names[c] for c in candidates if c in names), None)
        if col is not None:
            out[key] = col
    return out if all(k in out for k in REQUIRED) else None


def choose_table(
    motion: Motion, joint_map: dict[str, str] | None = None
) -> tuple[str, dict[str, int]]:
    """``(naming, Kinect joint -> column of motion.positions)``: the user's ``joint_map``, else
    the table of :data:`TABLES` that covers every :data:`REQUIRED` joint and most of the rest.
    A one-line error listing the needed joints and ``--joint-map`` when none does."""
    names = {strip_namespace(n): i for i, n in enumerate(motion.names)}
    names.update({n: i for i, n in enumerate(motion.names)})
    if joint_map is not None:
        missing = [k for k in REQUIRED if k not in joint_map]
        if missing:
            raise C3POError(f"--joint-map: no entry for {', '.join(missing)} (needed: "
                            f"{', '.join(REQUIRED)})")  # fmt: skip
        out = {}
        for key, name in joint_map.items():
            if name not in names:
                raise InputFileError(motion.source, f"--joint-map: {key}: no joint {name!r} in "
                                     "the skeleton")  # fmt: skip
            out[key] = names[name]
        return "joint-map", out
    best: tuple[int, str, dict[str, int]] | None = None
    for naming, table in TABLES.items():
        found = _resolve(table, names)
        if found is not None and (best is None or len(found) > best[0]):
            best = (len(found), naming, found)
    if best is None:
        shown = ", ".join(list(names)[:6])
        raise InputFileError(
            motion.source, f"unknown skeleton (joints {shown}, ...): none of the namings "
            f"{', '.join(TABLES)} fits; map its joints {', '.join(REQUIRED)} with --joint-map "
            "FILE.yaml (docs/data.md, 'Motion-capture files')",
        )  # fmt: skip
    return best[1], best[2]


def read_joint_map(path: str | os.PathLike) -> dict[str, str]:
    """A ``--joint-map`` YAML: a mapping of Kinect joint names (docs/data.md) to mocap joint
    names; a one-line error for another shape or an unknown Kinect joint."""
    import yaml

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise InputFileError(
            path, f"cannot read the joint map: {' '.join(str(exc).split())}"
        ) from None
    if not isinstance(data, dict) or not all(isinstance(v, str) for v in data.values()):
        raise InputFileError(path, "a joint map is a mapping 'KinectJoint: mocap joint name'")
    unknown = [k for k in data if k not in JOINT]
    if unknown:
        raise InputFileError(path, f"unknown Kinect joint {unknown[0]!r} (one of "
                             f"{', '.join(JOINT_NAMES)})")  # fmt: skip
    return {str(k): v for k, v in data.items()}


def derive(j: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Every Kinect joint from the mapped ones ``j`` (name -> ``[T, 3]``), the absent ones made:

    - SpineMid: the midpoint of SpineBase and SpineShoulder;
    - Neck: the midpoint of SpineShoulder and Head;
    - Hand: the midpoint of the wrist and HandTip when that is known, else the wrist plus 0.3
      times the elbow-to-wrist vector (8 cm for a 27 cm forearm);
    - HandTip: the hand plus the wrist-to-hand vector; Thumb: the hand;
    - Foot: the ankle.
    """
    out = dict(j)
    out.setdefault("SpineMid", 0.5 * (j["SpineBase"] + j["SpineShoulder"]))
    out.setdefault("Neck", 0.5 * (j["SpineShoulder"] + j["Head"]))
    for side in ("Left", "Right"):
        wrist, elbow = out[f"Wrist{side}"], out[f"Elbow{side}"]
        if f"Hand{side}" not in out:
            tip = out.get(f"HandTip{side}")
            out[f"Hand{side}"] = (
                0.5 * (wrist + tip) if tip is not None else wrist + 0.3 * (wrist - elbow)
            )
        hand = out[f"Hand{side}"]
        out.setdefault(f"HandTip{side}", hand + (hand - wrist))
        out.setdefault(f"Thumb{side}", hand.copy())
        out.setdefault(f"Foot{side}", out[f"Ankle{side}"].copy())
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _facing_left(joints: dict[str, np.ndarray], up: np.ndarray) -> np.ndarray | None:
    """The performer's mean left direction (unit, level): per frame the sum of the hip and
    shoulder lines (left minus right) made level and unit, averaged over the frames; the first
    frame's where the mean is short (a performer turning round through the clip). None where
    no frame has one."""
    left = (joints["HipLeft"] - joints["HipRight"]) + (
        joints["ShoulderLeft"] - joints["ShoulderRight"]
    )
    left = left - (left @ up)[:, None] * up
    norm = np.linalg.norm(left, axis=-1)
    ok = np.isfinite(norm) & (norm > 1e-9)
    if not ok.any():
        return None
    unit = left[ok] / norm[ok, None]
    mean = unit.mean(axis=0)
    if np.linalg.norm(mean) < 0.3:
        return unit[0]
    return _unit(mean)


def up_axis(rest: np.ndarray, cols: dict[str, int]) -> np.ndarray:
    """The skeleton's up axis (a unit vector along +-X, +-Y or +-Z of the file): the axis
    nearest to its rest pose's SpineBase -> SpineShoulder direction."""
    spine = rest[cols["SpineShoulder"]] - rest[cols["SpineBase"]]
    k = int(np.argmax(np.abs(spine)))
    axis = np.zeros(3)
    axis[k] = 1.0 if spine[k] >= 0 else -1.0
    return axis


def detect_unit(rest: np.ndarray, up: np.ndarray) -> tuple[str, float]:
    """``(name, metres)`` of the :data:`UNITS` entry that makes the rest pose's extent along
    ``up`` nearest (in ratio) to :data:`TYPICAL_HEIGHT_M`."""
    height = float(np.ptp(rest @ up))
    if not height > 0:
        raise C3POError("the skeleton has no height in its rest pose: give --units")
    name = min(UNITS, key=lambda u: abs(math.log(height * UNITS[u] / TYPICAL_HEIGHT_M)))
    return name, UNITS[name]


def to_kinect(
    motion: Motion, units: str | None = None, joint_map: dict[str, str] | None = None
) -> tuple[np.ndarray, dict[str, object]]:
    """Camera-space joints ``[T, 25, 3]`` (metres, NTU order) of ``motion`` and what was chosen
    (``naming``, ``units``, ``metres_per_unit``, ``up``): module docstring.

    ``units``: a :data:`UNITS` name, else the file's declared unit, else :func:`detect_unit`.
    The performer faces the camera (its forward direction, from the hip and shoulder lines and
    averaged over the clip, along the camera's -z; the first frame's for a clip that turns
    round), its mean root position over the clip at x = 0 and
    z = :data:`DISTANCE_M`, its lowest foot point at y = -:data:`CAMERA_HEIGHT_M`.
    """
    naming, cols = choose_table(motion, joint_map)
    up = up_axis(motion.rest, cols)
    if units is not None:
        if units not in UNITS:
            raise C3POError(f"--units: one of {', '.join(UNITS)}, got {units!r}")
        unit_name, scale = units, UNITS[units]
    elif motion.units is not None:
        unit_name, scale = "declared", motion.units
    else:
        unit_name, scale = detect_unit(motion.rest, up)
    p = motion.positions * scale
    joints = derive({k: p[:, c] for k, c in cols.items()})
    # facing: the performer's left (hip and shoulder lines, level), averaged over the clip
    left = _facing_left(joints, up)
    if left is None:
        raise InputFileError(motion.source, "no left-right direction in any frame (hips and "
                             "shoulders coincide)")  # fmt: skip
    forward = np.cross(left, up)
    # rows: camera x = -left, camera y = up, camera z = -forward (facing the camera)
    rot = np.stack([-left, up, -forward])
    out = np.empty((len(p), NUM_JOINTS, 3))
    for name, k in JOINT.items():
        out[:, k] = joints[name] @ rot.T
    root = out[:, JOINT["SpineBase"]].mean(axis=0)
    floor = min(out[:, JOINT["FootLeft"], 1].min(), out[:, JOINT["FootRight"], 1].min(),
                out[:, JOINT["AnkleLeft"], 1].min(), out[:, JOINT["AnkleRight"], 1].min())  # fmt: skip
    out += np.array([-root[0], -CAMERA_HEIGHT_M - floor, DISTANCE_M - root[2]])
    info = {"naming": naming, "units": unit_name, "metres_per_unit": scale,
            "up": "xyz"[int(np.argmax(np.abs(up)))]}  # fmt: skip
    return out, info


#: The mocap suffixes c3po reads, and their readers' modules.
MOCAP_SUFFIXES: tuple[str, ...] = (".bvh", ".amc")


def read_mocap(
    path: str | os.PathLike,
    units: str | None = None,
    joint_map: str | os.PathLike | dict[str, str] | None = None,
    asf: str | os.PathLike | None = None,
    fps: float = FPS,
    suffix: str | None = None,
) -> tuple[np.ndarray, np.ndarray, dict[str, object]]:
    """``(joints [T, 25, 3], frames [T], info)`` of a ``.bvh`` or ``.amc`` file: camera-space
    Kinect joints (:func:`to_kinect`) resampled to ``fps`` (the pipeline's 30 Hz) from the
    file's rate by linear interpolation; ``frames``: the source frame (0-based, fractional) of
    each row; ``info``: :func:`to_kinect`'s, plus ``source_fps``.

    ``joint_map``: a ``--joint-map`` YAML path (or its mapping); ``asf``: the skeleton of an
    ``.amc`` (default: found beside it, :func:`c3po.data.asf_amc.find_asf`); ``suffix``: the
    file's type when its name does not say it (``--format``).
    """
    from c3po.data.asf_amc import read_amc
    from c3po.data.bvh import read_bvh

    path = Path(path)
    suffix = suffix or path.suffix.lower()
    if suffix == ".bvh":
        if asf is not None:
            raise C3POError(f"--asf: only .amc motions need an ASF skeleton, not {path.name}")
        motion = read_bvh(path)
    elif suffix == ".amc":
        motion = read_amc(path, asf)
    else:
        raise InputFileError(path, f"not a mocap file ({', '.join(MOCAP_SUFFIXES)})")
    if joint_map is not None and not isinstance(joint_map, dict):
        joint_map = read_joint_map(joint_map)
    joints, info = to_kinect(motion, units, joint_map)
    n = len(joints)
    duration = (n - 1) / motion.fps
    steps = int(math.floor(duration * fps + 1e-3)) + 1  # Frame Time has few digits
    pos = np.minimum(np.arange(steps) * motion.fps / fps, n - 1)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, n - 1)
    w = (pos - lo)[:, None, None]
    info["source_fps"] = motion.fps
    return (1.0 - w) * joints[lo] + w * joints[hi], pos, info
