"""Performers and their motions: a 25-joint body doing one of the six classes (docs/synthetic.md).

Everything here is noise-free and lives in the performer's *body frame*: origin on the floor
between the feet, x forward, y to the performer's left, z up, metres. The capture geometry and
the sensor noise are added by :mod:`c3po.data.synth.kinect`.

A class is a parameterised arm (and head) motion: each arm follows a wrist path that blends,
through a smooth envelope, from the rest pose to a class-specific active path (holds,
oscillations, repetitions); the elbow comes from two-link inverse kinematics with a per-class
pole direction (elbow down, out, ...). Parameters are drawn from a :class:`Draw`; with no
generator it returns the typical value of each range, which gives the canonical motion.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from c3po.data.skeleton import JOINT, NUM_JOINTS

# Segment lengths as fractions of body height (adult anthropometric tables, adapted to where
# Kinect v2 places its joints).
SEGMENT_FRACTIONS: dict[str, float] = {
    "ankle_height": 0.039, "shank": 0.246, "thigh": 0.245, "hip_drop": 0.02,
    "spine_low": 0.15, "spine_up": 0.12, "neck": 0.035, "head": 0.07,
    "shoulder_half": 0.095, "shoulder_drop": 0.018, "upper_arm": 0.165, "forearm": 0.145,
    "hand": 0.045, "hand_tip": 0.04, "thumb": 0.03, "hip_half": 0.048, "foot": 0.075,
}  # fmt: skip
HEIGHT_RANGE = (1.45, 1.95)
MEAN_HEIGHT = 1.70
LEFT_HANDED_RATE = 0.07
ONE_ARM_CLASSES = ("hand_waving", "pointing", "salute")


@dataclass(frozen=True)
class Performer:
    """One subject: height, handedness and segment lengths (m), the same in every scene."""

    pid: int
    height: float
    left_handed: bool
    seg: dict[str, float]

    @property
    def arm_reach(self) -> float:
        return self.seg["upper_arm"] + self.seg["forearm"]


def make_performer(pid: int, rng: np.random.Generator | None = None) -> Performer:
    """A performer; ``rng=None`` gives the canonical average-height right-handed one."""
    if rng is None:
        seg = {k: f * MEAN_HEIGHT for k, f in SEGMENT_FRACTIONS.items()}
        return Performer(pid, MEAN_HEIGHT, False, {**seg, "stance": 0.045})
    height = float(np.clip(rng.normal(MEAN_HEIGHT, 0.085), *HEIGHT_RANGE))
    left_handed = bool(rng.random() < LEFT_HANDED_RATE)
    jitter = np.clip(rng.normal(1.0, 0.035, len(SEGMENT_FRACTIONS)), 0.9, 1.1)
    seg = {
        k: float(f * height * s)
        for (k, f), s in zip(SEGMENT_FRACTIONS.items(), jitter, strict=True)
    }
    seg["stance"] = float(rng.uniform(0.0, 0.09))
    return Performer(pid, height, left_handed, seg)


class Draw:
    """Motion parameters: uniform draws from ``rng``, or the typical value when it is None."""

    def __init__(self, rng: np.random.Generator | None) -> None:
        self.rng = rng

    def uniform(self, lo: float, hi: float, typical: float | None = None) -> float:
        if self.rng is None:
            return 0.5 * (lo + hi) if typical is None else typical
        return float(self.rng.uniform(lo, hi))

    def integer(self, lo: int, hi: int, typical: int) -> int:
        return typical if self.rng is None else int(self.rng.integers(lo, hi + 1))

    def chance(self, p: float) -> bool:
        return False if self.rng is None else bool(self.rng.random() < p)


# --------------------------------------------------------------------------------------------
# Geometry helpers (vectorised over frames)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def smooth_step(x: np.ndarray) -> np.ndarray:
    """0 -> 1 raised-cosine ramp on [0, 1] (zero slope at both ends)."""
    return 0.5 - 0.5 * np.cos(np.pi * np.clip(x, 0.0, 1.0))


def envelope(t: np.ndarray, t_on: float, rise: float, t_off: float, fall: float) -> np.ndarray:
    """0 before ``t_on``, ramps to 1 over ``rise``, holds, back to 0 over ``fall`` from ``t_off``."""
    return smooth_step((t - t_on) / rise) * (1.0 - smooth_step((t - t_off) / fall))


def rotation(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rz(yaw) @ Ry(pitch) @ Rx(roll), ``[T, 3, 3]``; pitch > 0 tips the top forward."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (np.cos, np.sin))
    r = np.empty(np.shape(roll) + (3, 3))
    r[..., 0, 0] = cy * cp
    r[..., 0, 1] = cy * sp * sr - sy * cr
    r[..., 0, 2] = cy * sp * cr + sy * sr
    r[..., 1, 0] = sy * cp
    r[..., 1, 1] = sy * sp * sr + cy * cr
    r[..., 1, 2] = sy * sp * cr - cy * sr
    r[..., 2, 0] = -sp
    r[..., 2, 1] = cp * sr
    r[..., 2, 2] = cp * cr
    return r


def two_link(
    root: np.ndarray, target: np.ndarray, l1: float, l2: float, pole: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Middle and end joints of a two-segment chain reaching for ``target`` (clamped to reach).

    The chain bends toward ``pole`` (a direction, ``[T, 3]``): the elbow or knee lies in the
    plane spanned by root->target and the pole.
    """
    d = target - root
    dist = np.linalg.norm(d, axis=-1, keepdims=True)
    n = d / np.maximum(dist, 1e-9)
    dist = np.clip(dist, abs(l1 - l2) + 0.02, (l1 + l2) * 0.999)
    cos_a = np.clip((l1**2 + dist**2 - l2**2) / (2 * l1 * dist), -1.0, 1.0)
    perp = pole - np.sum(pole * n, axis=-1, keepdims=True) * n
    fallback = np.cross(n, np.array([0.0, 1.0, 0.0]))
    weak = np.linalg.norm(perp, axis=-1, keepdims=True) < 1e-3
    perp = unit(np.where(weak, fallback, perp))
    mid = root + l1 * (cos_a * n + np.sqrt(1 - cos_a**2) * perp)
    return mid, root + dist * n


def _spherical(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r = np.linalg.norm(v, axis=-1)
    return (
        r,
        np.arctan2(v[..., 1], v[..., 0]),
        np.arcsin(np.clip(v[..., 2] / np.maximum(r, 1e-9), -1, 1)),
    )


def _cartesian(r: np.ndarray, az: np.ndarray, el: np.ndarray) -> np.ndarray:
    return r[..., None] * np.stack(
        [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], -1
    )


def blend_about(center: np.ndarray, a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Blend points ``a`` -> ``b`` by ``w`` in spherical coordinates about ``center``.

    Sweeping distance, azimuth and elevation (rather than a straight line) keeps a raised hand
    from passing through the body on its way up.
    """
    ra, aa, ea = _spherical(a - center)
    rb, ab, eb = _spherical(b - center)
    daz = (ab - aa + np.pi) % (2 * np.pi) - np.pi
    return center + _cartesian(ra + w * (rb - ra), aa + w * daz, ea + w * (eb - ea))


# --------------------------------------------------------------------------------------------
# Class motions


@dataclass
class ArmPlan:
    """What one arm does: the envelope, the active wrist path and the pose hints (torso frame)."""

    weight: np.ndarray  # [T] 0 = rest, 1 = active path
    wrist: np.ndarray  # [T, 3] active wrist path, relative to SpineMid in the upper-body frame
    pole: np.ndarray  # [3] or [T, 3] elbow direction hint while active
    hand: np.ndarray | None = None  # [T, 3] hand direction while active (None: along the forearm)
    thumb: np.ndarray | None = None  # [3] or [T, 3] thumb-side direction while active


@dataclass
class MotionPlan:
    """A whole class instance: duration, both arms and the posture changes it brings."""

    duration: float
    arms: dict[int, ArmPlan]  # lateral sign (+1 left, -1 right) -> plan
    head_pitch: float = 0.0  # rad, scaled by the activity envelope (> 0 looks down)
    head_yaw: float = 0.0
    torso_pitch: float = 0.0
    hand: str = "right"  # which hand performs: right, left or both


@dataclass
class Landmarks:
    """Torso-frame points of a performer the class motions aim at (relative to SpineMid)."""

    shoulder: dict[int, np.ndarray]
    head: np.ndarray
    reach: float
    seg: dict[str, float]

    @classmethod
    def of(cls, p: Performer) -> Landmarks:
        s = p.seg
        top = s["spine_up"]
        shoulder = {
            lat: np.array([0.0, lat * s["shoulder_half"], top - s["shoulder_drop"]])
            for lat in (1, -1)
        }
        head = np.array([0.02, 0.0, top + s["neck"] + s["head"]])
        return cls(shoulder, head, p.arm_reach, s)


def _timeline(d: Draw, move: tuple[float, float]) -> tuple[float, float, float, float]:
    """Rest before, rise time, fall time and rest after (s); ``move`` bounds the rise and fall
    times (longer for the classes whose hands travel further)."""
    return (
        d.uniform(0.05, 0.45, 0.25),
        d.uniform(*move),
        d.uniform(*move),
        d.uniform(0.05, 0.35, 0.2),
    )


def _osc_window(tau: np.ndarray, length: float) -> np.ndarray:
    return ((tau >= 0) & (tau <= length)).astype(float)


def _plan_one_arm(
    t: np.ndarray,
    d: Draw,
    active_len: float,
    make: Callable[[np.ndarray], ArmPlan],
    lat: int,
    move: tuple[float, float],
) -> tuple[float, dict[int, ArmPlan]]:
    pre, rise, fall, post = _timeline(d, move)
    weight = envelope(t, pre, rise, pre + rise + active_len, fall)
    plan = make(t - pre - rise)
    plan.weight = weight
    return pre + rise + active_len + fall + post, {lat: plan}


def plan_cheer_up(t: np.ndarray, lm: Landmarks, d: Draw, dominant: int) -> MotionPlan:
    """Both arms up overhead in a V (wrists well above the head), a few pumps, then down."""
    pumps = d.integer(0, 2, 1)
    freq = d.uniform(1.3, 2.2)
    hold = d.uniform(0.1, 0.45, 0.25)
    active = hold + pumps / freq
    pre, rise, fall, post = _timeline(d, (0.5, 0.85))
    arms = {}
    amp = np.radians(d.uniform(8.0, 20.0, 14.0))
    for lat in (1, -1):
        lag = d.uniform(0.0, 0.12, 0.0)
        tau = t - pre - rise - lag
        el = np.radians(d.uniform(52.0, 80.0, 66.0)) - amp * (
            0.5 - 0.5 * np.cos(2 * np.pi * freq * tau)
        ) * _osc_window(tau, pumps / freq)
        az = lat * np.radians(d.uniform(25.0, 75.0, 50.0))
        r = d.uniform(0.86, 0.97, 0.92) * lm.reach
        wrist = lm.shoulder[lat] + _cartesian(np.full_like(t, r), np.full_like(t, az), el)
        weight = envelope(t - lag, pre, rise, pre + rise + active, fall)
        arms[lat] = ArmPlan(
            weight, wrist, np.array([-0.3, lat * 1.0, 0.0]), thumb=np.array([-1.0, 0.0, 0.0])
        )
    return MotionPlan(
        pre + rise + active + fall + post + 0.12,
        arms,
        head_pitch=-np.radians(d.uniform(10.0, 35.0, 20.0)),
        torso_pitch=-np.radians(d.uniform(0.0, 5.0, 2.0)),
        hand="both",
    )


def plan_hand_waving(t: np.ndarray, lm: Landmarks, d: Draw, dominant: int) -> MotionPlan:
    """Forearm up, wrist above the elbow, swinging side to side a few times."""
    lat = dominant
    cycles = d.integer(2, 4, 3)
    freq = d.uniform(1.6, 3.0, 2.2)
    amp = d.uniform(0.06, 0.15, 0.10)
    hold = d.uniform(0.0, 0.15, 0.05)
    base = lm.shoulder[lat] + np.array(
        [d.uniform(0.04, 0.25), lat * d.uniform(0.12, 0.26), d.uniform(0.12, 0.36, 0.22)]
    )

    def make(tau: np.ndarray) -> ArmPlan:
        phase = 2 * np.pi * freq * (tau - hold)
        win = _osc_window(tau - hold, cycles / freq)
        swing = np.sin(phase) * win
        wrist = base + np.stack([0 * tau, lat * amp * swing, -0.25 * amp * np.abs(swing)], -1)
        return ArmPlan(np.zeros_like(tau), wrist, np.array([0.0, lat * 0.5, -1.0]),
                       hand=np.tile([0.1, 0.0, 1.0], (len(tau), 1)), thumb=np.array([0.0, -lat, 0.0]))  # fmt: skip

    duration, arms = _plan_one_arm(t, d, 2 * hold + cycles / freq, make, lat, (0.4, 0.7))
    return MotionPlan(duration, arms, head_yaw=lat * np.radians(d.uniform(0.0, 8.0, 0.0)),
                      hand="left" if lat > 0 else "right")  # fmt: skip


def plan_pointing(t: np.ndarray, lm: Landmarks, d: Draw, dominant: int) -> MotionPlan:
    """One arm extended forward (elbow nearly straight), held on one or two targets."""
    lat = dominant
    hold = d.uniform(0.4, 1.2, 0.8)
    two = d.chance(0.3)

    def target(az_deg: float, el_deg: float) -> np.ndarray:
        r = d.uniform(0.965, 0.995, 0.98) * lm.reach
        return lm.shoulder[lat] + _cartesian(
            np.array(r), np.array(lat * np.radians(az_deg)), np.array(np.radians(el_deg))
        )

    first = target(d.uniform(-10.0, 35.0, 10.0), d.uniform(-10.0, 25.0, 8.0))
    second = target(d.uniform(-10.0, 35.0), d.uniform(-10.0, 25.0)) if two else first

    def make(tau: np.ndarray) -> ArmPlan:
        w = smooth_step((tau - hold / 2) / 0.35)[:, None]
        wrist = (1 - w) * first + w * second
        return ArmPlan(
            np.zeros_like(tau),
            wrist,
            np.array([-0.2, lat * 0.3, -1.0]),
            thumb=np.array([0.0, 0.0, 1.0]),
        )

    duration, arms = _plan_one_arm(t, d, hold, make, lat, (0.45, 0.75))
    reach = first - lm.shoulder[lat]
    pointed = np.arctan2(reach[1], reach[0])
    raised = np.arctan2(reach[2], np.hypot(reach[0], reach[1]))
    return MotionPlan(duration, arms, head_pitch=-0.5 * raised, head_yaw=0.4 * pointed,
                      hand="left" if lat > 0 else "right")  # fmt: skip


def plan_wipe_face(t: np.ndarray, lm: Landmarks, d: Draw, dominant: int) -> MotionPlan:
    """One hand (or both) to the face, a few up-and-down wiping strokes, then back down."""
    u = 0.0 if d.rng is None else d.rng.random()
    sides = (dominant,) if u < 0.6 else (-dominant,) if u < 0.75 else (1, -1)
    strokes = d.integer(2, 4, 3)
    freq = d.uniform(1.0, 2.0, 1.4)
    amp = d.uniform(0.03, 0.07, 0.05)
    hold = d.uniform(0.05, 0.3, 0.15)
    active = 2 * hold + strokes / freq
    pre, rise, fall, post = _timeline(d, (0.45, 0.8))
    tau = t - pre - rise
    weight = envelope(t, pre, rise, pre + rise + active, fall)
    stroke = np.sin(2 * np.pi * freq * (tau - hold)) * _osc_window(tau - hold, strokes / freq)
    fwd, low = d.uniform(0.09, 0.13, 0.11), d.uniform(0.10, 0.16, 0.13)
    arms = {}
    for lat in sides:
        off = lat * (
            d.uniform(0.01, 0.05, 0.03) if len(sides) == 2 else d.uniform(-0.02, 0.03, 0.01)
        )
        face = lm.head + np.array([fwd, off, -low])
        wrist = face + np.stack([0 * t, lat * 0.3 * amp * stroke, amp * stroke], -1)
        hand = np.tile([0.25, -lat * 0.3, 1.0], (len(t), 1))
        arms[lat] = ArmPlan(
            weight,
            wrist,
            np.array([-0.1, lat * 0.7, -1.0]),
            hand=hand,
            thumb=np.array([-0.3, -lat, 0.0]),
        )
    hand_name = "both" if len(sides) == 2 else ("left" if sides[0] > 0 else "right")
    return MotionPlan(pre + rise + active + fall + post, arms,
                      head_pitch=np.radians(d.uniform(10.0, 30.0, 18.0)),
                      torso_pitch=np.radians(d.uniform(0.0, 6.0, 2.0)), hand=hand_name)  # fmt: skip


def plan_salute(t: np.ndarray, lm: Landmarks, d: Draw, dominant: int) -> MotionPlan:
    """Hand tip to the forehead, elbow out to the side at about shoulder height, hold, down."""
    lat = dominant
    hold = d.uniform(0.3, 0.9, 0.6)
    brow = lm.head + np.array(
        [0.08, lat * d.uniform(0.02, 0.06, 0.04), d.uniform(0.02, 0.06, 0.04)]
    )
    wrist = brow + np.array(
        [-0.02, lat * d.uniform(0.11, 0.15, 0.13), -d.uniform(0.01, 0.05, 0.03)]
    )

    def make(tau: np.ndarray) -> ArmPlan:
        w = np.tile(wrist, (len(tau), 1))
        return ArmPlan(np.zeros_like(tau), w, np.array([0.15, lat * 1.0, -0.35]),
                       hand=np.tile(unit(brow - wrist), (len(tau), 1)), thumb=np.array([0.0, 0.0, -1.0]))  # fmt: skip

    duration, arms = _plan_one_arm(t, d, hold, make, lat, (0.45, 0.8))
    return MotionPlan(duration, arms, head_pitch=-np.radians(d.uniform(0.0, 10.0, 4.0)),
                      hand="left" if lat > 0 else "right")  # fmt: skip


def plan_palms_together(t: np.ndarray, lm: Landmarks, d: Draw, dominant: int) -> MotionPlan:
    """Both wrists meet in front of the chest, hands pointing up, held (with a small bow)."""
    hold = d.uniform(0.4, 1.3, 0.8)
    pre, rise, fall, post = _timeline(d, (0.4, 0.7))
    weight = envelope(t, pre, rise, pre + rise + hold, fall)
    center = np.array(
        [d.uniform(0.2, 0.32, 0.26), d.uniform(-0.02, 0.02, 0.0), d.uniform(0.02, 0.16, 0.09)]
    )
    gap = d.uniform(0.015, 0.03, 0.02)
    arms = {}
    for lat in (1, -1):
        wrist = np.tile(center + np.array([0.0, lat * gap, 0.0]), (len(t), 1))
        hand = np.tile([0.35, -lat * 0.12, 1.0], (len(t), 1))
        arms[lat] = ArmPlan(
            weight,
            wrist,
            np.array([-0.3, lat * 0.8, -1.0]),
            hand=hand,
            thumb=np.array([-1.0, 0.0, 0.3]),
        )
    return MotionPlan(pre + rise + hold + fall + post, arms,
                      head_pitch=np.radians(d.uniform(5.0, 25.0, 12.0)),
                      torso_pitch=np.radians(d.uniform(0.0, 6.0, 2.0)), hand="both")  # fmt: skip


PLANS: dict[str, Callable[[np.ndarray, Landmarks, Draw, int], MotionPlan]] = {
    "cheer_up": plan_cheer_up,
    "hand_waving": plan_hand_waving,
    "pointing": plan_pointing,
    "wipe_face": plan_wipe_face,
    "salute": plan_salute,
    "palms_together": plan_palms_together,
}


# --------------------------------------------------------------------------------------------
# Assembling the 25 joints


def _sway(t: np.ndarray, d: Draw, amp: float) -> np.ndarray:
    """Slow idle sway: a sum of two sinusoids of random frequency and phase (zero if typical)."""
    if d.rng is None:
        return np.zeros_like(t)
    f = d.rng.uniform(0.12, 0.6, 2)
    ph = d.rng.uniform(0, 2 * np.pi, 2)
    a = d.rng.uniform(0.3, 1.0, 2) * amp
    return (a[:, None] * np.sin(2 * np.pi * f[:, None] * t + ph[:, None])).sum(0)


def _arm(
    lm: Landmarks, lat: int, plan: ArmPlan | None, t: np.ndarray, d: Draw
) -> dict[str, np.ndarray]:
    """Elbow, wrist, hand, hand tip and thumb of one arm, upper-body frame, ``[T, 3]`` each."""
    s = lm.seg
    n = len(t)
    shoulder = np.tile(lm.shoulder[lat], (n, 1))
    rest = lm.shoulder[lat] + np.array(
        [d.uniform(0.0, 0.06, 0.03), lat * d.uniform(0.02, 0.08, 0.05), 0.0]
    )
    rest = rest + np.array([0.0, 0.0, -d.uniform(0.93, 0.98, 0.96) * lm.reach])
    rest = np.tile(rest, (n, 1)) + np.stack([_sway(t, d, 0.02), _sway(t, d, 0.01), 0 * t], -1)
    rest_pole = np.array([-1.0, lat * 0.3, 0.0])
    if plan is None:
        w = np.zeros(n)
        wrist_goal, pole = rest, np.tile(rest_pole, (n, 1))
    else:
        w = plan.weight
        wrist_goal = blend_about(shoulder, rest, plan.wrist, w)
        pole = unit(
            (1 - w[:, None]) * rest_pole + w[:, None] * unit(np.broadcast_to(plan.pole, (n, 3)))
        )
    elbow, wrist = two_link(shoulder, wrist_goal, s["upper_arm"], s["forearm"], pole)
    forearm = unit(wrist - elbow)
    rest_hand = unit(forearm + np.array([0.12, -lat * 0.05, 0.0]))
    if plan is not None and plan.hand is not None:
        hand_dir = unit((1 - w[:, None]) * rest_hand + w[:, None] * unit(plan.hand))
    else:
        hand_dir = rest_hand
    thumb_hint = np.array([1.0, -lat * 0.3, 0.0])
    if plan is not None and plan.thumb is not None:
        thumb_hint = (1 - w[:, None]) * thumb_hint + w[:, None] * np.broadcast_to(
            plan.thumb, (n, 3)
        )
    thumb_side = np.broadcast_to(thumb_hint, (n, 3))
    thumb_side = thumb_side - np.sum(thumb_side * hand_dir, -1, keepdims=True) * hand_dir
    thumb_side = unit(
        np.where(np.linalg.norm(thumb_side, axis=-1, keepdims=True) < 1e-3, forearm, thumb_side)
    )
    hand = wrist + s["hand"] * hand_dir
    tip = hand + s["hand_tip"] * unit(hand_dir + 0.15 * thumb_side)
    thumb = wrist + 0.6 * s["hand"] * hand_dir + s["thumb"] * unit(0.5 * hand_dir + thumb_side)
    return {"elbow": elbow, "wrist": wrist, "hand": hand, "tip": tip, "thumb": thumb}


def body_motion(
    perf: Performer, cls: str, t: np.ndarray, d: Draw, plan: MotionPlan | None = None
) -> tuple[np.ndarray, MotionPlan]:
    """Joint positions ``[T, 25, 3]`` (body frame) of ``perf`` doing ``cls`` at times ``t``."""
    s = perf.seg
    lm = Landmarks.of(perf)
    dominant = 1 if perf.left_handed else -1
    if plan is None:
        plan = PLANS[cls](t, lm, d, dominant)
    activity = np.max([a.weight for a in plan.arms.values()], axis=0)
    n = len(t)
    j = np.zeros((n, NUM_JOINTS, 3))

    # Pelvis sway and trunk orientation: the lower spine takes part of the upper-body rotation.
    roll = np.radians(_sway(t, d, 1.0))
    pitch = np.radians(_sway(t, d, 1.2)) + plan.torso_pitch * activity
    yaw = np.radians(_sway(t, d, 2.0))
    r_up = rotation(roll, pitch, yaw)
    r_low = rotation(0.5 * roll, 0.5 * pitch, 0.5 * yaw)
    r_hip = rotation(0.2 * roll, 0.0 * pitch, 0.3 * yaw)
    pelvis_z = s["ankle_height"] + s["shank"] + s["thigh"] + s["hip_drop"] - 0.015
    pelvis = np.stack([_sway(t, d, 0.008), _sway(t, d, 0.015), pelvis_z + _sway(t, d, 0.004)], -1)
    j[:, JOINT["SpineBase"]] = pelvis
    mid = pelvis + r_low @ np.array([0.0, 0.0, s["spine_low"]])
    j[:, JOINT["SpineMid"]] = mid

    def up(local: np.ndarray) -> np.ndarray:
        return mid + np.einsum("tij,tj->ti", r_up, np.broadcast_to(local, (n, 3)))

    top = s["spine_up"]
    j[:, JOINT["SpineShoulder"]] = up(np.array([0.0, 0.0, top]))
    neck = np.array([0.005, 0.0, top + s["neck"]])
    j[:, JOINT["Neck"]] = up(neck)
    r_head = rotation(np.radians(_sway(t, d, 2.0)), np.radians(_sway(t, d, 3.0)) + plan.head_pitch * activity,
                      np.radians(_sway(t, d, 4.0)) + plan.head_yaw * activity)  # fmt: skip
    j[:, JOINT["Head"]] = up(neck + r_head @ np.array([0.015, 0.0, s["head"]]))
    names = {1: "Left", -1: "Right"}
    for lat, side in names.items():
        j[:, JOINT[f"Shoulder{side}"]] = up(lm.shoulder[lat])
        arm = _arm(lm, lat, plan.arms.get(lat), t, d)
        j[:, JOINT[f"Elbow{side}"]] = up(arm["elbow"])
        j[:, JOINT[f"Wrist{side}"]] = up(arm["wrist"])
        j[:, JOINT[f"Hand{side}"]] = up(arm["hand"])
        j[:, JOINT[f"HandTip{side}"]] = up(arm["tip"])
        j[:, JOINT[f"Thumb{side}"]] = up(arm["thumb"])
        # Legs: hips move with the pelvis, feet stay planted, knees bend forward.
        hip = pelvis + r_hip @ np.array([0.0, lat * s["hip_half"], -s["hip_drop"]])
        ankle = np.array([0.0, lat * (s["hip_half"] + s["stance"]), s["ankle_height"]])
        knee, ankle_pos = two_link(hip, np.broadcast_to(ankle, (n, 3)), s["thigh"], s["shank"],
                                   np.broadcast_to([1.0, 0.0, 0.0], (n, 3)))  # fmt: skip
        j[:, JOINT[f"Hip{side}"]] = hip
        j[:, JOINT[f"Knee{side}"]] = knee
        j[:, JOINT[f"Ankle{side}"]] = ankle_pos
        j[:, JOINT[f"Foot{side}"]] = ankle_pos + np.array(
            [s["foot"], lat * 0.015, -0.6 * s["ankle_height"]]
        )
    return j, plan


def pose_scene(
    perf: Performer, cls: str, d: Draw, fps: float, frames: tuple[int, int] | None = None
) -> tuple[np.ndarray, np.ndarray, MotionPlan]:
    """Times ``[T]``, joints ``[T, 25, 3]`` (body frame) and plan of one instance of ``cls``.

    The plan is drawn once on a long time grid to learn its natural duration, then drawn again
    (same generator state) on the final grid. With ``frames=(lo, hi)`` a motion longer than
    ``hi`` frames is played proportionally faster and a shorter one than ``lo`` gets more rest.
    """
    lm = Landmarks.of(perf)
    dominant = 1 if perf.left_handed else -1
    state = None if d.rng is None else d.rng.bit_generator.state
    duration = PLANS[cls](np.arange(0.0, 10.0, 1.0 / fps), lm, d, dominant).duration
    n = max(int(round(duration * fps)), 2)
    scale = 1.0
    if frames is not None:
        if n > frames[1]:
            scale, n = n / frames[1], frames[1]
        n = max(n, frames[0])
    t = np.arange(n) / fps * scale
    if state is not None:
        d.rng.bit_generator.state = state
    plan = PLANS[cls](t, lm, d, dominant)
    joints, plan = body_motion(perf, cls, t, d, plan)
    return t, joints, plan
