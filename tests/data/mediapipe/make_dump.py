"""Write wave_left.json: a MediaPipe Pose dump made from c3po's synthetic data (README.md).

Run from the repository root: ``python tests/data/mediapipe/make_dump.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from c3po.data.landmarks import MEDIAPIPE33, from_kinect
from c3po.data.synth import generate_scene

SCENE = ("hand_waving", 13)  # S003C002P015R001A023: a left-hand wave, facing the camera
STEP = 3  # every third frame of 30 Hz: 10 Hz
LOST = 10  # 0-based frame of the dump where no person is found
LOW = 20  # 0-based frame whose left wrist has a low visibility


def main() -> None:
    scene = generate_scene(*SCENE)
    points = from_kinect(scene.clean[::STEP], "mediapipe33")
    hips = points[:, [MEDIAPIPE33.index("left_hip"), MEDIAPIPE33.index("right_hip")]].mean(1)
    points = points - hips[:, None]  # world landmarks: the origin between the hips, each frame
    frames = []
    for t, frame in enumerate(points):
        vis = np.full(len(MEDIAPIPE33), 0.99)
        vis[MEDIAPIPE33.index("left_heel") :] = 0.3  # feet half out of the picture
        if t == LOW:
            vis[MEDIAPIPE33.index("left_wrist")] = 0.2
        marks = [
            {"x": round(float(x), 4), "y": round(float(y), 4), "z": round(float(z), 4),
             "visibility": float(v)}
            for (x, y, z), v in zip(frame, vis, strict=True)
        ]  # fmt: skip
        frames.append(
            {
                "timestamp_ms": t * 1000 * STEP // 30,
                "pose_world_landmarks": [] if t == LOST else marks,
            }
        )
    out = Path(__file__).with_name("wave_left.json")
    out.write_text(json.dumps({"source": scene.name, "frames": frames}, separators=(",", ":")))
    print(f"{out}: {len(frames)} frames, {out.stat().st_size} bytes")


if __name__ == "__main__":
    main()
