"""The Kinect v2 / NTU RGB+D 25-joint skeleton, the six motion classes and the control step.

Indices here are 0-based (the NTU documentation counts from 1).
Left and right are the performer's anatomical sides.
"""

from __future__ import annotations

JOINT_NAMES: tuple[str, ...] = (
    "SpineBase", "SpineMid", "Neck", "Head",
    "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight",
    "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
    "HipRight", "KneeRight", "AnkleRight", "FootRight",
    "SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
)  # fmt: skip
NUM_JOINTS = 25
JOINT = {name: i for i, name in enumerate(JOINT_NAMES)}

# Bone parent of each joint (0-based); SpineBase is the root and is its own parent.
_PARENTS_1BASED = (
    2,
    1,
    21,
    3,
    21,
    5,
    6,
    7,
    21,
    9,
    10,
    11,
    1,
    13,
    14,
    15,
    1,
    17,
    18,
    19,
    2,
    8,
    8,
    12,
    12,
)
PARENTS: tuple[int, ...] = (0,) + tuple(p - 1 for p in _PARENTS_1BASED[1:])
BONES: tuple[tuple[int, int], ...] = tuple((PARENTS[j], j) for j in range(1, NUM_JOINTS))

# Arm keypoints used by the phase-2 reward, in the order LS, LE, LW, RS, RE, RW (paper Eq. 6).
ARM_KEYPOINTS: tuple[int, ...] = (
    JOINT["ShoulderLeft"], JOINT["ElbowLeft"], JOINT["WristLeft"],
    JOINT["ShoulderRight"], JOINT["ElbowRight"], JOINT["WristRight"],
)  # fmt: skip
KEYPOINT_NAMES: tuple[str, ...] = ("LS", "LE", "LW", "RS", "RE", "RW")

# The six NTU RGB+D action classes of the paper: canonical name -> NTU action number.
CLASSES: tuple[str, ...] = (
    "cheer_up", "hand_waving", "pointing", "wipe_face", "salute", "palms_together",
)  # fmt: skip
NTU_ACTION: dict[str, int] = {
    "cheer_up": 22, "hand_waving": 23, "pointing": 31,
    "wipe_face": 37, "salute": 38, "palms_together": 39,
}  # fmt: skip
CLASS_OF_ACTION: dict[int, str] = {a: c for c, a in NTU_ACTION.items()}
CLASS_TITLES: dict[str, str] = {
    "cheer_up": "Cheer up", "hand_waving": "Hand waving", "pointing": "Pointing with finger",
    "wipe_face": "Wipe face", "salute": "Salute", "palms_together": "Put the palms together",
}  # fmt: skip

FPS = 30.0  # NTU RGB+D capture rate

# The control step of the paper's simulators (V-REP and Choregraphe at 20 Hz, Sec. V): one robot
# command per step, and the rate of reference recordings and of every retargeted stream. This is
# its one definition; robots, evaluation, metrics and the generators import it from here.
CONTROL_DT = 0.05  # s

# The longest tracking loss (a run of frames without a usable skeleton) that reading a recording
# bridges by interpolation, seconds at the recording's frame rate (c3po.data.recording).
MAX_GAP_S = 0.5
