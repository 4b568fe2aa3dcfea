"""Kinect v2 capture of a synthetic performance: camera geometry, sensor noise, NTU fields.

Camera space follows Kinect: X to the sensor's left, Y up, Z away from the sensor, metres.
Three cameras stand at azimuths 0, +45 and -45 degrees around the performer (NTU cameras 1, 2
and 3, all at the height of the setup); the performer faces camera 2 in replication 1 and
camera 3 in replication 2, so camera 1 sees a 45-degree view and cameras 2/3 a front or a side
view, as in NTU RGB+D.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from c3po.data.skeleton import JOINT, NUM_JOINTS, PARENTS
from c3po.data.synth.body import unit

DEPTH_SIZE, DEPTH_F, DEPTH_C = (512, 424), 365.5, (256.0, 212.0)
COLOR_SIZE, COLOR_F, COLOR_C = (1920, 1080), 1081.4, (959.5, 539.5)
COLOR_BASELINE = 0.052  # m, colour camera offset along X
CAMERA_AZIMUTH_DEG: dict[int, float] = {1: 0.0, 2: 45.0, 3: -45.0}
TRACKED, INFERRED = 2.0, 1.0

_J = JOINT
# Per-joint jitter standard deviation (m): larger toward the extremities.
JITTER = np.zeros(NUM_JOINTS)
for _names, _sigma in (
    (("SpineBase", "SpineMid", "SpineShoulder"), 0.004),
    (("Neck",), 0.005),
    (("Head", "ShoulderLeft", "ShoulderRight"), 0.006),
    (("HipLeft", "HipRight"), 0.007),
    (("ElbowLeft", "ElbowRight", "KneeLeft", "KneeRight"), 0.009),
    (("AnkleLeft", "AnkleRight"), 0.011),
    (("WristLeft", "WristRight"), 0.013),
    (("HandLeft", "HandRight", "FootLeft", "FootRight"), 0.016),
    (("HandTipLeft", "HandTipRight", "ThumbLeft", "ThumbRight"), 0.022),
):
    JITTER[[_J[n] for n in _names]] = _sigma

DISTAL = tuple(_J[n] for n in (
    "WristLeft", "HandLeft", "HandTipLeft", "ThumbLeft", "WristRight", "HandRight", "HandTipRight",
    "ThumbRight", "AnkleLeft", "FootLeft", "AnkleRight", "FootRight",
))  # fmt: skip
LIMBS = tuple(_J[n] for n in (
    "ElbowLeft", "WristLeft", "HandLeft", "HandTipLeft", "ThumbLeft", "ElbowRight", "WristRight",
    "HandRight", "HandTipRight", "ThumbRight", "KneeLeft", "AnkleLeft", "FootLeft", "KneeRight",
    "AnkleRight", "FootRight",
))  # fmt: skip
_ARM_L = [
    _J[n]
    for n in ("ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft", "HandTipLeft", "ThumbLeft")
]
_ARM_R = [
    _J[n]
    for n in (
        "ShoulderRight",
        "ElbowRight",
        "WristRight",
        "HandRight",
        "HandTipRight",
        "ThumbRight",
    )
]
_LEG_L = [_J[n] for n in ("HipLeft", "KneeLeft", "AnkleLeft", "FootLeft")]
_LEG_R = [_J[n] for n in ("HipRight", "KneeRight", "AnkleRight", "FootRight")]


def _topological_order() -> list[int]:
    order, frontier = [0], [0]
    while frontier:
        frontier = [j for j in range(1, NUM_JOINTS) if PARENTS[j] in frontier]
        order += frontier
    return order


ORDER = _topological_order()


@dataclass(frozen=True)
class Setup:
    """Capture geometry shared by the scenes of one NTU setup number."""

    height: float  # camera height above the floor (m)
    distance: tuple[float, float, float]  # camera 1..3 distance to the performer (m)
    look_height: float  # height of the point the cameras aim at (m)


def make_setup(rng: np.random.Generator) -> Setup:
    """One setup: camera height 0.6-1.6 m, distances 2.0-3.5 m, aim point 0.8-1.2 m high."""
    base = rng.uniform(2.0, 3.2)
    dist = tuple(float(np.clip(base + rng.uniform(-0.15, 0.25), 2.0, 3.5)) for _ in range(3))
    return Setup(float(rng.uniform(0.6, 1.6)), dist, float(rng.uniform(0.8, 1.2)))  # type: ignore[arg-type]


@dataclass(frozen=True)
class Camera:
    """A Kinect pose in the world (floor frame, z up): rows of ``axes`` are camera X, Y, Z."""

    position: np.ndarray
    axes: np.ndarray

    def to_camera(self, p: np.ndarray) -> np.ndarray:
        return (p - self.position) @ self.axes.T


def make_camera(setup: Setup, camera: int, rng: np.random.Generator) -> Camera:
    az = np.radians(CAMERA_AZIMUTH_DEG[camera])
    dist = setup.distance[camera - 1]
    pos = np.array([dist * np.cos(az), dist * np.sin(az), setup.height])
    look = np.array([0.0, 0.0, setup.look_height]) + rng.normal(0.0, 0.05, 3)
    z = unit(look - pos)
    x = unit(np.cross([0.0, 0.0, 1.0], z))
    y = np.cross(z, x)
    roll = rng.normal(0.0, np.radians(1.0))
    x, y = np.cos(roll) * x + np.sin(roll) * y, -np.sin(roll) * x + np.cos(roll) * y
    return Camera(pos, np.stack([x, y, z]))


def place_performer(body: np.ndarray, yaw: float, offset: np.ndarray) -> np.ndarray:
    """Body-frame joints ``[T, 25, 3]`` to the world: turn by ``yaw`` about z, then shift."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return body @ rot.T + offset


# --------------------------------------------------------------------------------------------
# Noise


def smooth_noise(rng: np.random.Generator, shape: tuple[int, ...], rho: float) -> np.ndarray:
    """Unit-variance AR(1) noise along axis 0 (correlation ``rho`` from one frame to the next)."""
    white = rng.standard_normal(shape) * np.sqrt(1 - rho**2)
    out = np.empty(shape)
    out[0] = white[0] / np.sqrt(1 - rho**2)  # start in the stationary distribution
    for t in range(1, shape[0]):
        out[t] = rho * out[t - 1] + white[t]
    return out


def _runs(rng: np.random.Generator, n: int, count: int, lo: int, hi: int) -> np.ndarray:
    """Boolean ``[n]`` mask holding ``count`` random runs of ``lo..hi`` frames."""
    mask = np.zeros(n, dtype=bool)
    for _ in range(count):
        length = int(rng.integers(lo, hi + 1))
        start = int(rng.integers(0, max(n - length, 1)))
        mask[start : start + length] = True
    return mask


def occluded(clean: np.ndarray, view_deg: float) -> np.ndarray:
    """``[T, 25]`` limb joints hidden behind the torso (or the near leg) from the camera."""
    mid = clean[:, _J["SpineMid"]]
    v = np.radians(view_deg)
    half_width = 0.2 * abs(np.cos(v)) + 0.13 * abs(np.sin(v))
    behind = clean[..., 2] - mid[:, None, 2] > 0.07
    inside = np.abs(clean[..., 0] - mid[:, None, 0]) < half_width
    tall = (clean[..., 1] < clean[:, _J["Neck"], None, 1] + 0.05) & (
        clean[..., 1] > clean[:, _J["SpineBase"], None, 1] - 0.3
    )
    hidden = behind & inside & tall
    for far, near in ((_LEG_L, _LEG_R), (_LEG_R, _LEG_L)):
        for a, b in zip(far[1:], near[1:], strict=True):
            d = clean[:, a] - clean[:, b]
            hidden[:, a] |= (d[:, 2] > 0.07) & (np.abs(d[:, 0]) < 0.12)
    keep = np.zeros(NUM_JOINTS, dtype=bool)
    keep[list(LIMBS)] = True
    return hidden & keep


@dataclass
class Capture:
    """Noisy camera-space joints, their tracking states and the noise events applied."""

    joints: np.ndarray  # [T, 25, 3]
    state: np.ndarray  # [T, 25] 2 tracked, 1 inferred
    events: list[str]


def kinect_noise(clean: np.ndarray, view_deg: float, rng: np.random.Generator) -> Capture:
    """Kinect-like noise on clean camera-space joints ``[T, 25, 3]`` (a usable recording).

    Per-joint jitter (white plus correlated, larger at the extremities and growing with depth),
    a per-scene systematic offset per joint, inferred joints with large smooth errors where the
    torso hides a limb (side views) and in random episodes at the extremities, and occasional
    left/right limb swaps and single-joint jumps.
    """
    n = len(clean)
    scale = rng.uniform(0.7, 1.4)
    sigma = JITTER[None, :, None] * scale
    depth_gain = 1.0 + 0.3 * (clean[..., 2:3] / 3.0) ** 2
    gain = np.concatenate([np.ones_like(depth_gain), np.ones_like(depth_gain), depth_gain], -1)
    noise = (
        sigma
        * gain
        * (0.5 * rng.standard_normal(clean.shape) + 0.85 * smooth_noise(rng, clean.shape, 0.8))
    )
    bias = JITTER[:, None] * rng.normal(0.0, 0.8, (NUM_JOINTS, 3))
    joints = clean + noise + bias
    events: list[str] = []

    inferred = occluded(clean, view_deg)
    for j in DISTAL:
        if rng.random() < 0.06:
            inferred[:, j] |= _runs(rng, n, 1, 3, 15)
    for j in ORDER[1:]:  # a hidden wrist hides its hand, tip and thumb too
        if j in LIMBS and PARENTS[j] in LIMBS:
            inferred[:, j] |= inferred[:, PARENTS[j]]
    if inferred.any():
        events.append("inferred")
        err = smooth_noise(rng, clean.shape, 0.93) * rng.uniform(0.03, 0.07)
        offset = np.zeros_like(clean)
        for j in ORDER[1:]:
            own = np.where(inferred[:, j, None], err[:, j], 0.0)
            offset[:, j] = own + np.where(inferred[:, j, None], offset[:, PARENTS[j]], 0.0)
        joints = joints + offset
    state = np.where(inferred, INFERRED, TRACKED)

    side_view = abs(view_deg) > 60
    for name, (a, b), p, (lo, hi) in (
        ("leg_swap", (_LEG_L, _LEG_R), 0.25 if side_view else 0.05, (3, 12)),
        ("arm_swap", (_ARM_L, _ARM_R), 0.04, (2, 6)),
    ):
        if rng.random() < p:
            frames = _runs(rng, n, 1, lo, hi)
            swapped = joints[frames][:, a + b]
            joints[np.ix_(frames, b + a)] = swapped
            events.append(name)
    if rng.random() < 0.12:
        for _ in range(int(rng.integers(1, 3))):
            j = DISTAL[int(rng.integers(len(DISTAL)))]
            frames = _runs(rng, n, 1, 1, 3)
            joints[frames, j] += unit(rng.standard_normal(3)) * rng.uniform(0.08, 0.25)
            state[frames, j] = INFERRED
        events.append("jump")
    return Capture(joints, state, events)


def severe_jitter(cap: Capture, rng: np.random.Generator) -> None:
    """Make a recording unusable: large white jitter on every joint over most of it."""
    n = len(cap.joints)
    length = int(round(n * rng.uniform(0.5, 1.0)))
    start = int(rng.integers(0, n - length + 1))
    chunk = slice(start, start + length)
    sigma = rng.uniform(0.06, 0.14) * np.where(np.isin(np.arange(NUM_JOINTS), DISTAL), 1.5, 1.0)
    cap.joints[chunk] += sigma[None, :, None] * rng.standard_normal((length, NUM_JOINTS, 3))
    cap.joints[chunk] += rng.normal(0.0, 0.03, (length, 1, 3))
    flicker = rng.random((length, NUM_JOINTS)) < 0.35
    cap.state[chunk] = np.where(flicker, INFERRED, cap.state[chunk])
    cap.events.append("severe_jitter")


def noise_body(template: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``[n, 25, 3]`` joints of a spurious body (a piece of furniture or background taken for a
    person): a flattened, stretched and shaky copy of a skeleton somewhere in the room."""
    shape = template - template.mean(axis=0)
    shape = shape / np.maximum(np.ptp(shape, axis=0), 1e-3)  # unit extent along X, Y and Z
    width = rng.uniform(0.5, 1.3)
    shape = shape * np.array([width, width * rng.uniform(0.15, 0.6), rng.uniform(0.1, 0.5)])
    tilt = rng.uniform(-0.2, 0.2)
    c, s = np.cos(tilt), np.sin(tilt)
    shape = shape @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    depth = rng.uniform(1.6, 4.5)
    center = depth * np.array([rng.uniform(-0.35, 0.35), rng.uniform(-0.3, 0.15), 1.0])  # in view
    drift = np.cumsum(rng.normal(0.0, 0.01, (n, 1, 3)), axis=0)
    return center + shape[None] + drift + rng.normal(0.0, 0.04, (n, NUM_JOINTS, 3))


# --------------------------------------------------------------------------------------------
# NTU joint and body fields


def project(p: np.ndarray) -> np.ndarray:
    """``[..., 4]`` depthX, depthY (512x424) and colorX, colorY (1920x1080) pixel coordinates."""
    x, y = p[..., 0], p[..., 1]
    z = np.maximum(p[..., 2], 0.3)
    return np.stack(
        [
            DEPTH_C[0] + DEPTH_F * x / z,
            DEPTH_C[1] - DEPTH_F * y / z,
            COLOR_C[0] + COLOR_F * (x + COLOR_BASELINE) / z,
            COLOR_C[1] - COLOR_F * y / z,
        ],
        axis=-1,
    )


def quat_from_matrix(m: np.ndarray) -> np.ndarray:
    """Unit quaternions ``[..., 4]`` (w, x, y, z) of rotation matrices ``[..., 3, 3]``."""
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    q = 0.5 * np.sqrt(
        np.maximum(
            0.0,
            np.stack(
                [
                    1 + m00 + m11 + m22,
                    1 + m00 - m11 - m22,
                    1 - m00 + m11 - m22,
                    1 - m00 - m11 + m22,
                ],
                -1,
            ),
        )
    )
    q[..., 1] = np.copysign(q[..., 1], m[..., 2, 1] - m[..., 1, 2])
    q[..., 2] = np.copysign(q[..., 2], m[..., 0, 2] - m[..., 2, 0])
    q[..., 3] = np.copysign(q[..., 3], m[..., 1, 0] - m[..., 0, 1])
    return unit(q)


def orientations(p: np.ndarray) -> np.ndarray:
    """Kinect-style absolute joint orientations ``[T, 25, 4]`` from joint positions.

    Each joint's y axis points along its bone (parent -> joint; the root's along the spine),
    z is the body's forward direction made perpendicular to the bone, x = y x z.
    """
    bone = p - p[:, list(PARENTS)]
    bone[:, 0] = p[:, _J["SpineMid"]] - p[:, _J["SpineBase"]]
    y = unit(bone)
    spine = unit(p[:, _J["SpineShoulder"]] - p[:, _J["SpineBase"]])
    forward = unit(np.cross(p[:, _J["ShoulderLeft"]] - p[:, _J["ShoulderRight"]], spine))
    ref = np.broadcast_to(forward[:, None], y.shape)
    along = np.abs(np.sum(ref * y, -1, keepdims=True)) > 0.9
    ref = np.where(along, np.broadcast_to(spine[:, None], y.shape), ref)
    z = unit(ref - np.sum(ref * y, -1, keepdims=True) * y)
    x = np.cross(y, z)
    return quat_from_matrix(np.stack([x, y, z], axis=-1))


def joint_fields(joints: np.ndarray, state: np.ndarray) -> np.ndarray:
    """The 12 NTU joint values ``[T, 25, 12]``, rounded as a Kinect SDK dump would print them."""
    out = np.empty(joints.shape[:2] + (12,))
    out[..., 0:3] = np.round(joints, 7)
    out[..., 3:7] = np.round(project(joints), 4)
    out[..., 7:11] = np.round(orientations(joints), 6)
    out[..., 11] = state
    return out


def body_fields(joints: np.ndarray, state: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The nine NTU body values after bodyID ``[T, 9]``: clipped edges, hand confidences and
    states, isRestricted, leanX/leanY and the body tracking state."""
    n = len(joints)
    px = project(joints)
    edges = (
        1.0 * (px[..., 0] > DEPTH_SIZE[0] - 1).any(-1)
        + 2.0 * (px[..., 0] < 0).any(-1)
        + 4.0 * (px[..., 1] < 0).any(-1)
        + 8.0 * (px[..., 1] > DEPTH_SIZE[1] - 1).any(-1)
    )
    info = np.zeros((n, 9))
    info[:, 0] = edges
    for k, hand in ((1, _J["HandLeft"]), (3, _J["HandRight"])):
        confident = state[:, hand] == TRACKED
        base = rng.choice([1.0, 2.0, 3.0], p=[0.5, 0.3, 0.2])
        flicker = rng.random(n) < 0.05
        info[:, k] = confident.astype(float)
        info[:, k + 1] = np.where(flicker, rng.choice([0.0, 1.0, 2.0, 3.0, 4.0], n), base)
    spine = joints[:, _J["SpineShoulder"]] - joints[:, _J["SpineBase"]]
    spine = unit(spine)
    lateral = unit(joints[:, _J["ShoulderLeft"]] - joints[:, _J["ShoulderRight"]])
    forward = unit(np.cross(lateral, spine))
    info[:, 6] = np.round(np.clip(-3.0 * np.sum(spine * lateral, -1), -1, 1), 6)
    info[:, 7] = np.round(np.clip(3.0 * np.sum(spine * forward, -1), -1, 1), 6)
    info[:, 8] = TRACKED
    return info
