"""C3D marker recordings (optical motion capture) mapped to the 25 Kinect joints (docs/data.md).

A ``.c3d`` file holds the 3-D trajectories of skin markers, read here with the ``c3d`` package.
The markers of a Plug-in Gait style full-body set (:data:`MARKERS`) give the Kinect joints by a
fixed weighted sum each (:data:`RECIPES`, the weights adding up to 1): a joint centre is taken
at or between the markers that surround it (the wrist between its two wrist markers, the pelvis
centre among the four pelvis markers, the head among the four head markers), derived joints
(Neck, the hands) as in :mod:`c3po.data.landmarks`.

Labels are matched without case and without a subject prefix (``Subject:LASI`` is ``LASI``).
A file that lacks one of the needed markers is a one-line error naming them. A marker the
cameras lost in a frame (the C3D residual is negative, or its coordinates are all zero) makes
that frame lost: bridged or refused as any tracking loss (docs/retarget.md), never invented.

The lab frame is turned into a Kinect view: ``up`` is the lab axis along which the head lies
above the ankles (Z in most labs, Y in some), the performer's *front* in the first usable frame
(the horizontal normal of the line from the right hip to the left) faces a virtual sensor,
and the recording is moved as a whole so that SpineBase of that frame sits at
:data:`c3po.data.landmarks.PLACE`. The turn is a rotation (the lab's axes are taken to be
right-handed, as C3D systems write them): the performer's left stays their left. Coordinates
are scaled from ``POINT:UNITS`` (mm, cm or m) to metres; the rate is ``POINT:RATE``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from c3po.data.landmarks import NECK, PLACE, Recipe
from c3po.data.skeleton import JOINT, JOINT_NAMES, NUM_JOINTS
from c3po.utils.errors import InputFileError


def _mid(*names: str) -> Recipe:
    return tuple((n, 1.0 / len(names)) for n in names)


def _recipes() -> dict[str, Recipe]:
    head = _mid("LFHD", "RFHD", "LBHD", "RBHD")
    top = _mid("C7", "CLAV")
    t: dict[str, Recipe] = {
        "SpineBase": _mid("LASI", "RASI", "LPSI", "RPSI"),
        "SpineMid": _mid("T10", "STRN"),
        "SpineShoulder": top,
        "Neck": tuple((n, (1.0 - NECK) * w) for n, w in top)
        + tuple((n, NECK * w) for n, w in head),
        "Head": head,
    }
    for side, s, o in (("Left", "L", "R"), ("Right", "R", "L")):
        a, b, fin = f"{s}WRA", f"{s}WRB", f"{s}FIN"
        t.update(
            {
                f"Shoulder{side}": ((f"{s}SHO", 1.0),),
                f"Elbow{side}": ((f"{s}ELB", 1.0),),
                f"Wrist{side}": ((a, 0.5), (b, 0.5)),
                # FIN sits on the second knuckle: the palm's centre 0.6 of the way from the
                # wrist, the finger tip as far again past it, the thumb on the WRA (thumb) side
                f"Hand{side}": ((a, 0.2), (b, 0.2), (fin, 0.6)),
                f"HandTip{side}": ((a, -0.4), (b, -0.4), (fin, 1.8)),
                f"Thumb{side}": ((a, 0.6), (b, -0.4), (fin, 0.8)),
                # the hip joint: 0.7 of the way from the pelvis centre to the side's ASIS-PSIS
                # midpoint, pulled a tenth of the way to the knee (below the pelvis markers)
                f"Hip{side}": (
                    (f"{s}ASI", 0.3825),
                    (f"{o}ASI", 0.0675),
                    (f"{s}PSI", 0.3825),
                    (f"{o}PSI", 0.0675),
                    (f"{s}KNE", 0.1),
                ),  # fmt: skip
                f"Knee{side}": ((f"{s}KNE", 1.0),),
                f"Ankle{side}": ((f"{s}ANK", 1.0),),
                f"Foot{side}": ((f"{s}TOE", 1.0),),
            }
        )
    return t


#: Each Kinect joint as a weighted sum of Plug-in Gait markers (docs/data.md tabulates it).
RECIPES: dict[str, Recipe] = _recipes()
#: The markers a file must hold, in the order of first use.
MARKERS: tuple[str, ...] = tuple(
    dict.fromkeys(name for joint in JOINT_NAMES for name, _ in RECIPES[joint])
)
_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


def marker_name(label: str) -> str:
    """``LASI`` of ``Subject:LASI``, ``lasi `` or ``LASI``: what a label is matched by."""
    return label.strip().rsplit(":", 1)[-1].strip().upper()


def read_c3d(path: str | os.PathLike) -> tuple[np.ndarray, list[str], float]:
    """``(joints [T, 25, 3], problems [T], fps)`` of a C3D marker file (module docstring):
    Kinect camera-space joints, per frame ``""`` or the markers lost in it."""
    import warnings

    import c3d

    path = Path(path)
    try:
        with open(path, "rb") as handle, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            reader = c3d.Reader(handle)
            labels = [marker_name(str(x)) for x in reader.point_labels]
            units = reader.get("POINT:UNITS")
            unit = units.string_value.strip().lower() if units is not None else "mm"
            fps = float(reader.point_rate)
            frames = [points[:, :4].copy() for _, points, _ in reader.read_frames(copy=False)]
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc}") from None
    except Exception as exc:  # the c3d package raises ValueError, AssertionError, struct.error
        raise InputFileError(path, f"not a C3D file: {' '.join(str(exc).split())}") from None
    missing = [m for m in MARKERS if m not in labels]
    if missing:
        raise InputFileError(
            path, f"no {', '.join(missing)} marker(s): the Plug-in Gait markers needed are "
            f"{' '.join(MARKERS)}",
        )  # fmt: skip
    if unit not in _UNITS:
        raise InputFileError(path, f"POINT:UNITS {unit!r} is not mm, cm or m")
    if not frames:
        raise InputFileError(path, "holds no frame")
    if not np.isfinite(fps) or fps <= 0:
        raise InputFileError(path, f"POINT:RATE {fps} is not a positive rate")
    data = np.stack(frames)  # [T, P, 4]: x, y, z, residual
    index = [labels.index(m) for m in MARKERS]
    xyz = data[:, index, :3].astype(np.float64) * _UNITS[unit]
    lost = (data[:, index, 3] < 0) | (data[:, index, :3] == 0).all(-1)
    xyz[lost] = np.nan
    problems = [
        "" if not row.any() else f"markers lost ({', '.join(np.array(MARKERS)[row][:4])})"
        for row in lost
    ]
    w = np.zeros((NUM_JOINTS, len(MARKERS)))
    for joint, recipe in RECIPES.items():
        for name, weight in recipe:
            w[JOINT[joint], MARKERS.index(name)] += weight
    with np.errstate(invalid="ignore"):
        lab = np.einsum("jm,tmc->tjc", w, xyz)
    usable = np.flatnonzero(np.isfinite(lab).all(axis=(1, 2)))
    if len(usable) == 0:
        return lab, problems, fps  # every frame lost: the caller's error names them
    return _to_camera(lab, usable[0]), problems, fps


def _to_camera(lab: np.ndarray, first: int) -> np.ndarray:
    """Lab joints ``[T, 25, 3]`` seen by a virtual Kinect facing the performer's pose in frame
    ``first`` (module docstring)."""
    f = lab[first]
    head_up = f[JOINT["Head"]] - 0.5 * (f[JOINT["AnkleLeft"]] + f[JOINT["AnkleRight"]])
    up = np.zeros(3)
    axis = int(np.argmax(np.abs(head_up)))
    up[axis] = np.sign(head_up[axis])
    # the body's front: across the hips (left minus right) crossed with up, made horizontal
    across = f[JOINT["HipLeft"]] - f[JOINT["HipRight"]]
    front = np.cross(across, up)
    front -= up * (front @ up)
    front /= np.linalg.norm(front)
    # Kinect axes in lab coordinates: y up, z away from the sensor (the performer faces -z)
    y, z = up, -front
    x = np.cross(y, z)
    rot = np.stack([x, y, z])  # rows: lab -> Kinect
    cam = lab @ rot.T
    return cam + (PLACE - cam[first, JOINT["SpineBase"]])


def mapping_table() -> str:
    """The Markdown table of :data:`RECIPES` (docs/data.md)."""
    from c3po.data.landmarks import recipe_text

    rows = ["| Kinect joint | Plug-in Gait markers |", "|---|---|"]
    rows += [f"| {j} | {recipe_text(RECIPES[j])} |" for j in JOINT_NAMES]
    return "\n".join(rows)
