"""Joint layouts other than Kinect's, and their mapping to the 25 Kinect v2 joints (docs/data.md).

A *layout* is the order, the meaning and the coordinate frame of the points of a recording that
is not Kinect v2 / NTU: MediaPipe Pose's 33 landmarks, COCO's 17 keypoints, SMPL's 24 joints.
:func:`to_kinect` turns ``[T, N, 3]`` points of a layout into the ``[T, 25, 3]`` Kinect
camera-space joints every c3po command reads, in two steps:

1. *Axes.* Each layout's frame is rotated into Kinect's camera space (metres; ``x`` to the
   sensor's left, ``y`` up, ``z`` away from the sensor: a performer facing the sensor has their
   left side at smaller ``x``). ``mediapipe33`` and ``coco17`` are in the image-camera
   convention (``x`` to the image's right, ``y`` down, ``z`` away from the camera, as MediaPipe's
   world landmarks and most 3-D keypoint estimators write them): a half turn about ``z``,
   ``(x, y, z) -> (-x, -y, z)``. ``smpl24`` is in SMPL's body frame (``y`` up, the body facing
   ``+z``, ``x`` to the body's left) seen by a camera on its ``+z`` side: a half turn about
   ``y``, ``(x, y, z) -> (-x, y, -z)``. Both are rotations, not mirrorings: the performer's left
   stays their left.
2. *Joints.* Each Kinect joint is a fixed weighted sum of the layout's points (its
   ``recipes`` in :data:`LAYOUTS`, tabulated by :func:`mapping_table`; the weights of a joint
   add up to 1, so the mapping commutes with moving the body): a joint
   the layout has is copied, one it lacks (SpineMid, Neck, HandTip, ...) is interpolated or
   extrapolated from neighbours with the proportions of an adult Kinect skeleton.
   ``coco17`` has no foot points: FootLeft/FootRight are placed :data:`FOOT_M` in front of the
   ankle, ``front`` being the horizontal normal of the hip line (the one nonlinear step).

Then the whole recording is moved by one constant offset so that SpineBase of its first finite
frame sits at :data:`PLACE` (about where a Kinect sees a performer: 3 m in front, the pelvis
0.3 m below the sensor). MediaPipe's world landmarks have their origin between the hips, so
without it every body would stand inside the camera; the motion relative to that first frame
is kept. ``kinect25`` is the identity: no rotation, no offset.

Missing points are NaN: a Kinect joint made from a NaN point is NaN, and
:func:`c3po.data.recording.frame_problems` flags such a frame as lost (then bridged or an error
as for any tracking loss). Nothing is invented beyond that.

:func:`read_mediapipe_json` reads MediaPipe Pose's world landmarks dumped as JSON (docs/data.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from c3po.data.skeleton import JOINT, JOINT_NAMES, NUM_JOINTS
from c3po.utils.errors import C3POError

#: MediaPipe Pose landmarks 0-32 (its ``PoseLandmark`` enum, lower case). Left and right are
#: the person's.
MEDIAPIPE33: tuple[str, ...] = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye",
    "right_eye_outer", "left_ear", "right_ear", "mouth_left", "mouth_right",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "left_pinky", "right_pinky", "left_index", "right_index", "left_thumb", "right_thumb",
    "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
    "left_heel", "right_heel", "left_foot_index", "right_foot_index",
)  # fmt: skip
#: COCO's 17 person keypoints, in the order of its annotations.
COCO17: tuple[str, ...] = (
    "nose", "left_eye", "right_eye", "left_ear", "right_ear",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
)  # fmt: skip
#: SMPL's 24 joints, in the order of its kinematic tree (SMPL-H / SMPL-X share the first 22).
SMPL24: tuple[str, ...] = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
    "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck",
    "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hand", "right_hand",
)  # fmt: skip

#: Where SpineBase of the first finite frame is put (Kinect camera space, metres).
PLACE = np.array([0.0, -0.3, 3.0])
#: How far in front of the ankle ``coco17``'s feet are placed (metres; Kinect's FootLeft is about
#: 10 to 13 cm in front of AnkleLeft).
FOOT_M = 0.12
#: SpineMid's place along SpineBase -> SpineShoulder (Kinect v2: about 0.55 of the way).
SPINE_MID = 0.55
#: Neck's place along SpineShoulder -> Head (Kinect v2: about a third of the way).
NECK = 0.33

# One Kinect joint: ((point, weight), ...), the weights adding up to 1.
Recipe = tuple[tuple[str, float], ...]


def _mid(a: str, b: str) -> Recipe:
    return ((a, 0.5), (b, 0.5))


def _along(a: Recipe, b: Recipe, t: float) -> Recipe:
    """``a + t (b - a)``: between ``a`` and ``b`` for ``0 < t < 1``, beyond ``b`` for ``t > 1``."""
    out: dict[str, float] = {}
    for name, w in a:
        out[name] = out.get(name, 0.0) + (1.0 - t) * w
    for name, w in b:
        out[name] = out.get(name, 0.0) + t * w
    return tuple((n, w) for n, w in out.items() if abs(w) > 1e-12)


def _one(a: str) -> Recipe:
    return ((a, 1.0),)


def _sides(table: dict[str, Recipe], make: Callable[[str, str], dict[str, Recipe]]) -> None:
    """Add ``make("Left", "left")`` and ``make("Right", "right")`` to ``table``."""
    for side, s in (("Left", "left"), ("Right", "right")):
        table.update(make(side, s))


def _ear_hip_torso() -> dict[str, Recipe]:
    """The spine and head of a layout with hips, shoulders and ears but no spine points
    (MediaPipe, COCO): SpineBase and SpineShoulder the midpoints, SpineMid, Neck and Head by the
    Kinect proportions."""
    base, top = _mid("left_hip", "right_hip"), _mid("left_shoulder", "right_shoulder")
    head = _mid("left_ear", "right_ear")
    return {
        "SpineBase": base, "SpineMid": _along(base, top, SPINE_MID), "SpineShoulder": top,
        "Neck": _along(top, head, NECK), "Head": head,
    }  # fmt: skip


def _mediapipe() -> dict[str, Recipe]:
    t = _ear_hip_torso()

    def limbs(side: str, s: str) -> dict[str, Recipe]:
        wrist = _one(f"{s}_wrist")
        palm = ((f"{s}_wrist", 1 / 3), (f"{s}_index", 1 / 3), (f"{s}_pinky", 1 / 3))
        return {
            f"Shoulder{side}": _one(f"{s}_shoulder"), f"Elbow{side}": _one(f"{s}_elbow"),
            f"Wrist{side}": wrist, f"Hand{side}": palm,
            # the index point is the knuckle: the finger's tip is 0.8 of wrist-knuckle further
            f"HandTip{side}": _along(wrist, _one(f"{s}_index"), 1.8),
            f"Thumb{side}": _one(f"{s}_thumb"),
            f"Hip{side}": _one(f"{s}_hip"), f"Knee{side}": _one(f"{s}_knee"),
            f"Ankle{side}": _one(f"{s}_ankle"), f"Foot{side}": _one(f"{s}_foot_index"),
        }  # fmt: skip

    _sides(t, limbs)
    return t


def _coco() -> dict[str, Recipe]:
    t = _ear_hip_torso()

    def limbs(side: str, s: str) -> dict[str, Recipe]:
        elbow, wrist = _one(f"{s}_elbow"), _one(f"{s}_wrist")
        # no hand points: along the forearm (about 26 cm) past the wrist
        return {
            f"Shoulder{side}": _one(f"{s}_shoulder"), f"Elbow{side}": elbow,
            f"Wrist{side}": wrist, f"Hand{side}": _along(elbow, wrist, 1.3),
            f"HandTip{side}": _along(elbow, wrist, 1.55), f"Thumb{side}": _along(elbow, wrist, 1.2),
            f"Hip{side}": _one(f"{s}_hip"), f"Knee{side}": _one(f"{s}_knee"),
            f"Ankle{side}": _one(f"{s}_ankle"),
            f"Foot{side}": _one(f"{s}_ankle"),  # then moved FOOT_M to the front (to_kinect)
        }  # fmt: skip

    _sides(t, limbs)
    return t


def _smpl() -> dict[str, Recipe]:
    t: dict[str, Recipe] = {
        "SpineBase": _one("pelvis"), "SpineMid": _mid("spine2", "spine3"),
        "SpineShoulder": _one("neck"), "Neck": _mid("neck", "head"), "Head": _one("head"),
    }  # fmt: skip

    def limbs(side: str, s: str) -> dict[str, Recipe]:
        wrist, hand = _one(f"{s}_wrist"), _one(f"{s}_hand")
        # the hand joint is the knuckles: the fingertip about as far again
        return {
            f"Shoulder{side}": _one(f"{s}_shoulder"), f"Elbow{side}": _one(f"{s}_elbow"),
            f"Wrist{side}": wrist, f"Hand{side}": hand, f"HandTip{side}": _along(wrist, hand, 1.8),
            f"Thumb{side}": _along(wrist, hand, 0.7),
            f"Hip{side}": _one(f"{s}_hip"), f"Knee{side}": _one(f"{s}_knee"),
            f"Ankle{side}": _one(f"{s}_ankle"), f"Foot{side}": _one(f"{s}_foot"),
        }  # fmt: skip

    _sides(t, limbs)
    return t


@dataclass(frozen=True)
class Layout:
    """A joint layout: ``name`` (``--layout``), ``points`` (its point names in order), ``axes``
    (the 3x3 rotation from its frame to Kinect camera space), ``frame`` (that frame, in words),
    ``recipes`` (each Kinect joint as a weighted sum of its points; empty for ``kinect25``)."""

    name: str
    points: tuple[str, ...]
    axes: np.ndarray
    frame: str
    recipes: dict[str, Recipe]

    @property
    def size(self) -> int:
        """The number of points a frame holds."""
        return len(self.points)

    def matrix(self) -> np.ndarray:
        """``[25, N]`` weights: Kinect joints = ``matrix @ points``."""
        if not self.recipes:
            return np.eye(NUM_JOINTS)
        index = {n: i for i, n in enumerate(self.points)}
        w = np.zeros((NUM_JOINTS, self.size))
        for joint, recipe in self.recipes.items():
            for name, weight in recipe:
                w[JOINT[joint], index[name]] += weight
        return w


_CAMERA = np.diag([-1.0, -1.0, 1.0])  # image-camera (x right, y down, z away) -> Kinect
_SMPL = np.diag([-1.0, 1.0, -1.0])  # SMPL body frame (y up, facing +z) -> Kinect, facing it

#: Every layout ``--layout`` names.
LAYOUTS: dict[str, Layout] = {
    "kinect25": Layout("kinect25", JOINT_NAMES, np.eye(3), "Kinect v2 camera space", {}),
    "mediapipe33": Layout(
        "mediapipe33", MEDIAPIPE33, _CAMERA,
        "image-camera axes (x right, y down, z away from the camera), any origin", _mediapipe(),
    ),
    "coco17": Layout(
        "coco17", COCO17, _CAMERA,
        "image-camera axes (x right, y down, z away from the camera), any origin", _coco(),
    ),
    "smpl24": Layout(
        "smpl24", SMPL24, _SMPL,
        "SMPL body frame (y up, the body facing +z, x to its left), any origin", _smpl(),
    ),
}  # fmt: skip
LAYOUT_NAMES: tuple[str, ...] = tuple(LAYOUTS)
DEFAULT_LAYOUT = "kinect25"


def get_layout(name: str) -> Layout:
    """The layout called ``name``; a one-line error listing the layouts else."""
    try:
        return LAYOUTS[name]
    except KeyError:
        raise C3POError(
            f"--layout: unknown layout {name!r} (use {'|'.join(LAYOUT_NAMES)})"
        ) from None


def to_kinect(points: np.ndarray, layout: str | Layout, place: bool = True) -> np.ndarray:
    """Kinect camera-space joints float64 ``[T, 25, 3]`` of ``points [T, N, 3]`` in ``layout``
    (module docstring: axes, joints, then one offset to :data:`PLACE` unless ``place`` is
    False). NaN points give NaN joints (a lost frame); ``kinect25`` is returned as is."""
    lay = get_layout(layout) if isinstance(layout, str) else layout
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (lay.size, 3):
        raise ValueError(f"{lay.name}: expected points [T, {lay.size}, 3], got {p.shape}")
    if lay.name == "kinect25":
        return p.copy()
    p = p @ lay.axes.T
    with np.errstate(invalid="ignore"):
        joints = np.einsum("jn,tnc->tjc", lay.matrix(), p)
    if lay.name == "coco17":
        _feet_in_front(joints)
    if place:
        finite = np.flatnonzero(np.isfinite(joints[:, JOINT["SpineBase"]]).all(-1))
        if len(finite):
            joints += PLACE - joints[finite[0], JOINT["SpineBase"]]
    return joints


def _feet_in_front(joints: np.ndarray) -> None:
    """Move FootLeft/FootRight (at the ankles) :data:`FOOT_M` to the body's front: the
    horizontal (``y`` up) normal of the hip line, pointing where the toes do."""
    across = joints[:, JOINT["HipLeft"]] - joints[:, JOINT["HipRight"]]
    # Kinect axes are right-handed with y up: for a body facing the sensor (-z) the left hip is
    # at -x, and up x left = (0,1,0) x (-1,0,0) = (0,0,1): the front is -(up x left).
    front = -np.cross(np.array([0.0, 1.0, 0.0]), across)
    front[:, 1] = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        front /= np.linalg.norm(front, axis=-1, keepdims=True)
    for foot in ("FootLeft", "FootRight"):
        joints[:, JOINT[foot]] += FOOT_M * front


def from_kinect(joints: np.ndarray, layout: str | Layout) -> np.ndarray:
    """``[T, N, 3]`` points of ``layout`` whose mapping gives back (up to the offset and the
    derived joints) Kinect joints ``[T, 25, 3]``: each point the layout shares with Kinect is
    that joint; the others (faces, fingers, SMPL's spine) are placed from the Kinect joints by
    the body's proportions. For making test files and examples, not for reading data."""
    lay = get_layout(layout) if isinstance(layout, str) else layout
    j = np.asarray(joints, dtype=np.float64)
    if lay.name == "kinect25":
        return j.copy()
    k = {name: j[:, i] for i, name in enumerate(JOINT_NAMES)}
    up = k["Head"] - k["Neck"]
    up /= np.linalg.norm(up, axis=-1, keepdims=True)
    across = k["ShoulderLeft"] - k["ShoulderRight"]
    across /= np.linalg.norm(across, axis=-1, keepdims=True)
    front = np.cross(across, up)  # the face's side: left x up for a right-handed frame
    pts: dict[str, np.ndarray] = {}
    for side, s in (("Left", "left"), ("Right", "right")):
        sign = 1.0 if s == "left" else -1.0
        for kin, name in (("Shoulder", "shoulder"), ("Elbow", "elbow"), ("Wrist", "wrist"),
                          ("Hip", "hip"), ("Knee", "knee"), ("Ankle", "ankle")):  # fmt: skip
            pts[f"{s}_{name}"] = k[f"{kin}{side}"]
        wrist, tip = k[f"Wrist{side}"], k[f"HandTip{side}"]
        knuckle = wrist + (tip - wrist) / 1.8
        pts[f"{s}_index"] = knuckle
        # the palm centre (Hand) is the mean of wrist, index and pinky knuckles
        pts[f"{s}_pinky"] = 3.0 * k[f"Hand{side}"] - wrist - knuckle
        pts[f"{s}_thumb"] = k[f"Thumb{side}"]
        pts[f"{s}_ear"] = k["Head"] + sign * 0.075 * across
        for eye, off in (("eye_inner", 0.015), ("eye", 0.03), ("eye_outer", 0.045)):
            pts[f"{s}_{eye}"] = k["Head"] + 0.03 * up + 0.09 * front + sign * off * across
        pts[f"mouth_{s}"] = k["Head"] - 0.05 * up + 0.09 * front + sign * 0.025 * across
        pts[f"{s}_heel"] = k[f"Ankle{side}"] - 0.06 * front - 0.05 * up
        pts[f"{s}_foot_index"] = k[f"Foot{side}"]
        # SMPL
        pts[f"{s}_hand"] = k[f"Hand{side}"]
        pts[f"{s}_foot"] = k[f"Foot{side}"]
        pts[f"{s}_collar"] = 0.6 * k["SpineShoulder"] + 0.4 * k[f"Shoulder{side}"]
    pts["nose"] = k["Head"] + 0.11 * front
    base, top = k["SpineBase"], k["SpineShoulder"]
    pts["pelvis"], pts["neck"], pts["head"] = base, top, k["Head"]
    pts["spine1"] = base + 0.25 * (top - base)
    pts["spine2"] = base + 0.45 * (top - base)
    pts["spine3"] = 2.0 * k["SpineMid"] - pts["spine2"]
    out = np.stack([pts[n] for n in lay.points], axis=1)
    return out @ lay.axes  # Kinect -> the layout's axes (each axes matrix is its own inverse)


# --- MediaPipe Pose dumps ---------------------------------------------------------------------

#: Below this visibility (MediaPipe's own drawing threshold), a landmark the retargeting needs
#: is taken as not seen and its frame as lost.
MIN_VISIBILITY = 0.5
#: The landmarks a frame cannot do without: shoulders, elbows, wrists (the reward's arm
#: keypoints) and hips (the spine's base). Others of low visibility (feet out of the picture,
#: say) are kept as MediaPipe estimated them.
NEEDED: tuple[str, ...] = (
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "left_hip", "right_hip",
)  # fmt: skip
LOW_VISIBILITY = f"a needed landmark's visibility below {MIN_VISIBILITY:g}"
NO_POSE = "no body"


def visibility_problems(
    visibility: np.ndarray, layout: str | Layout, threshold: float = MIN_VISIBILITY
) -> list[str]:
    """Per frame of ``visibility [T, N]`` (one score per point of ``layout``), ``""`` or
    :data:`LOW_VISIBILITY` when one of the :data:`NEEDED` points scores below ``threshold``
    (a NaN score counts as unseen)."""
    lay = get_layout(layout) if isinstance(layout, str) else layout
    idx = [lay.points.index(n) for n in NEEDED if n in lay.points]
    v = np.asarray(visibility, dtype=np.float64)[:, idx]
    low = ~(v >= threshold).all(axis=1)
    return [LOW_VISIBILITY if bad else "" for bad in low]


def read_mediapipe_json(path: object) -> tuple[np.ndarray, list[str], float | None]:
    """``(points [T, 33, 3], problems [T], fps or None)`` of a MediaPipe Pose JSON dump.

    The file (docs/data.md, "MediaPipe Pose"): either a list of frames or an object
    ``{"fps": 30, "frames": [...]}``; a frame is an object whose ``pose_world_landmarks`` is a
    list of 33 landmarks, each ``{"x": .., "y": .., "z": .., "visibility": ..}`` (visibility
    optional, 1 when absent) or ``[x, y, z(, visibility)]``; a list of such lists (the Tasks
    API's one per detected pose) is read as its first pose. An optional ``timestamp_ms`` per
    frame gives the rate when the file has no ``fps``. A frame with no landmarks (``null``,
    ``[]`` or no key: no person found) is lost (``no body``), one whose :data:`NEEDED`
    landmarks score below :data:`MIN_VISIBILITY` too; fewer or more than 33 landmarks, or a
    landmark without numbers, is a one-line error naming the file and the frame (from 1).
    """
    import json
    from pathlib import Path

    from c3po.utils.errors import InputFileError

    p = Path(str(path))
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(p, f"cannot read: {exc}") from None
    except json.JSONDecodeError as exc:
        raise InputFileError(p, f"not JSON ({exc.msg})", line=exc.lineno) from None
    fps = None
    if isinstance(doc, dict):
        if "frames" not in doc:
            raise InputFileError(p, 'a MediaPipe dump is a list of frames or {"frames": [...]}')
        if doc.get("fps") is not None:
            fps = doc["fps"]
            if not _is_number(fps) or not np.isfinite(fps) or fps <= 0:
                raise InputFileError(p, f'"fps": must be a positive number, got {fps!r}')
            fps = float(fps)
        doc = doc["frames"]
    if not isinstance(doc, list):
        raise InputFileError(p, 'a MediaPipe dump is a list of frames or {"frames": [...]}')
    n = len(MEDIAPIPE33)
    points = np.full((len(doc), n, 3), np.nan)
    problems: list[str] = []
    stamps: list[float] = []
    for f, frame in enumerate(doc, start=1):
        if not isinstance(frame, dict):
            raise InputFileError(p, f"frame {f}: not an object with pose_world_landmarks")
        if _is_number(frame.get("timestamp_ms")):
            stamps.append(float(frame["timestamp_ms"]))
        marks = frame.get("pose_world_landmarks")
        if marks and isinstance(marks, list) and isinstance(marks[0], list):
            if marks[0] and not _is_number(marks[0][0]):  # one list per pose: the first
                marks = marks[0]
        if not marks:
            problems.append(NO_POSE)
            continue
        if not isinstance(marks, list):
            raise InputFileError(p, f"frame {f}: pose_world_landmarks is not a list")
        if len(marks) != n:
            raise InputFileError(
                p, f"frame {f}: {len(marks)} pose_world_landmarks, expected {n} (MediaPipe Pose)"
            )
        vis = np.ones(n)
        for k, mark in enumerate(marks):
            xyzv = landmark_values(mark)
            if xyzv is None:
                raise InputFileError(
                    p, f"frame {f}: landmark {k} ({MEDIAPIPE33[k]}) is not x, y, z numbers"
                )
            points[f - 1, k] = xyzv[:3]
            vis[k] = xyzv[3]
        problems.append(visibility_problems(vis[None], "mediapipe33")[0])
    if fps is None and len(stamps) == len(doc) and len(doc) > 1:
        step = float(np.median(np.diff(stamps)))
        if step > 0:
            fps = 1000.0 / step
    return points, problems, fps


def landmark_values(mark: object) -> tuple[float, float, float, float] | None:
    """``(x, y, z, visibility)`` of a landmark ``{"x", "y", "z"[, "visibility"]}`` or
    ``[x, y, z(, visibility)]`` (visibility 1 when absent), None when it is not numbers."""
    if isinstance(mark, dict):
        vals = [mark.get(c) for c in ("x", "y", "z")]
        vis = mark.get("visibility", 1.0)
    elif isinstance(mark, list) and len(mark) in (3, 4):
        vals, vis = list(mark[:3]), (mark[3] if len(mark) == 4 else 1.0)
    else:
        return None
    if vis is None:
        vis = 1.0
    if not all(_is_number(v) for v in (*vals, vis)):
        return None
    return (float(vals[0]), float(vals[1]), float(vals[2]), float(vis))  # type: ignore[arg-type]


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def recipe_text(recipe: Recipe) -> str:
    """A recipe in words, as docs/data.md tabulates it: ``left_hip``, ``mid(left_hip,
    right_hip)``, ``0.45 left_hip + ... `` (weights to 3 decimals)."""
    if len(recipe) == 1:
        return f"`{recipe[0][0]}`"
    if len(recipe) == 2 and all(abs(w - 0.5) < 1e-12 for _, w in recipe):
        return f"mid(`{recipe[0][0]}`, `{recipe[1][0]}`)"
    parts = [f"{recipe[0][1]:.3g} `{recipe[0][0]}`"]
    parts += [f"{'-' if w < 0 else '+'} {abs(w):.3g} `{name}`" for name, w in recipe[1:]]
    return " ".join(parts)


def mapping_table() -> str:
    """The Markdown table of every layout's recipe per Kinect joint (docs/data.md)."""
    names = [n for n in LAYOUT_NAMES if n != "kinect25"]
    rows = ["| Kinect joint | " + " | ".join(f"`{n}`" for n in names) + " |"]
    rows.append("|---" * (len(names) + 1) + "|")
    for joint in JOINT_NAMES:
        cells = []
        for n in names:
            text = recipe_text(LAYOUTS[n].recipes[joint])
            if n == "coco17" and joint.startswith("Foot"):
                text += f", then {FOOT_M:g} m to the front"
            cells.append(text)
        rows.append(f"| {joint} | " + " | ".join(cells) + " |")
    return "\n".join(rows)
