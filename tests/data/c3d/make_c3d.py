"""Write wave_left.c3d: Plug-in Gait markers made from c3po's synthetic data (README.md).

Run from the repository root: ``python tests/data/c3d/make_c3d.py``.
"""

from __future__ import annotations

from pathlib import Path

import c3d
import numpy as np

from c3po.data.c3d import MARKERS
from c3po.data.skeleton import JOINT
from c3po.data.synth import generate_scene

SCENE = ("hand_waving", 13)  # S003C002P015R001A023: a left-hand wave
STEP = 3  # every third frame of 30 Hz: 10 Hz
LOST = 12  # 0-based frame whose LWRA marker the cameras lost


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def markers(k: np.ndarray) -> dict[str, np.ndarray]:
    """Plug-in Gait marker positions ``[T, 3]`` placed around Kinect joints ``k [T, 25, 3]``."""
    j = {name: k[:, i] for name, i in JOINT.items()}
    up = _unit(j["SpineShoulder"] - j["SpineBase"])
    left = _unit(j["ShoulderLeft"] - j["ShoulderRight"])
    left = _unit(left - up * (left * up).sum(-1, keepdims=True))
    front = np.cross(left, up)
    m = {
        "C7": j["SpineShoulder"] - 0.07 * front + 0.03 * up,
        "CLAV": j["SpineShoulder"] + 0.07 * front - 0.03 * up,
        "T10": j["SpineMid"] - 0.10 * front,
        "STRN": j["SpineMid"] + 0.10 * front,
    }
    for s, side, sign in (("L", "Left", 1.0), ("R", "Right", -1.0)):
        lat = sign * left
        m[f"{s}ASI"] = j["SpineBase"] + 0.12 * lat + 0.08 * front
        m[f"{s}PSI"] = j["SpineBase"] + 0.05 * lat - 0.08 * front
        m[f"{s}FHD"] = j["Head"] + 0.06 * lat + 0.08 * front + 0.03 * up
        m[f"{s}BHD"] = j["Head"] + 0.06 * lat - 0.08 * front - 0.03 * up
        m[f"{s}SHO"] = j[f"Shoulder{side}"]
        m[f"{s}ELB"] = j[f"Elbow{side}"]
        wrist = j[f"Wrist{side}"]
        thumb = _unit(j[f"Thumb{side}"] - j[f"Hand{side}"])
        m[f"{s}WRA"], m[f"{s}WRB"] = wrist + 0.03 * thumb, wrist - 0.03 * thumb
        m[f"{s}FIN"] = wrist + (j[f"HandTip{side}"] - wrist) / 1.8
        m[f"{s}KNE"] = j[f"Knee{side}"]
        m[f"{s}ANK"] = j[f"Ankle{side}"]
        m[f"{s}TOE"] = j[f"Foot{side}"]
    return m


def main() -> None:
    scene = generate_scene(*SCENE)
    m = markers(scene.clean[::STEP])
    # Kinect camera (x, y up, z away) -> a Z-up lab: (X, Y, Z) = (z, x, y), a rotation; in mm,
    # the floor at Z = 0
    lab = {n: v[:, [2, 0, 1]] * 1000.0 for n, v in m.items()}
    floor = min(lab[n][:, 2].min() for n in ("LTOE", "RTOE", "LANK", "RANK")) - 60.0
    labels = ["Subject:" + n for n in MARKERS]
    writer = c3d.Writer(point_rate=30.0 / STEP, point_units="mm  ")
    frames = []
    for t in range(len(m["C7"])):
        points = np.zeros((len(MARKERS), 5), dtype=np.float32)
        for i, n in enumerate(MARKERS):
            points[i, :3] = lab[n][t] + np.array([500.0, 1200.0, -floor])
            points[i, 3] = 1.0  # residual >= 0: a valid sample
        if t == LOST:
            points[MARKERS.index("LWRA"), 3:] = -1.0  # lost by the cameras
            points[MARKERS.index("LWRA"), :3] = 0.0
        frames.append((points, np.zeros((0, 0), dtype=np.float32)))
    writer.add_frames(frames)
    writer.set_point_labels(labels)
    out = Path(__file__).with_name("wave_left.c3d")
    with open(out, "wb") as handle:
        writer.write(handle)
    print(f"{out}: {len(frames)} frames, {len(MARKERS)} markers, {out.stat().st_size} bytes")


if __name__ == "__main__":
    main()
