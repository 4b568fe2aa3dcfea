"""Arm motion over the whole reachable workspace of a human arm (docs/data.md, "The training mix").

The six synthetic classes and HDM05's nine cover the arm poses those motions pass through; a
dancer, a signaller or an operator reaching for a shelf uses others. This source draws them: for
each arm, independently, the wrist travels between random waypoints about the shoulder (a
direction of azimuth :data:`AZIMUTH_DEG` from straight ahead toward the arm's own side,
elevation :data:`ELEVATION_DEG` from straight down to straight up, at :data:`REACH` of the
arm's length), along the sphere about the shoulder with a raised-cosine ease between them (so
the hand does not cut through the body), a waypoint every :data:`SEGMENT_S` seconds; the elbow
swings between random directions a human elbow takes (down, out, back). The performers are the
synthetic generator's (:func:`~c3po.data.synth.body.make_performer`: heights 1.45-1.95 m,
segment lengths varied), the body sways as there, the legs stand.

:func:`workspace_set` returns the clips as a motion-capture set (clean camera-space joints, as
:mod:`c3po.data.mocap_set` stores them), so the virtual Kinect and ``c3po data prepare`` take it
as they take HDM05 (``c3po data workspace --out set.npz``).
"""

from __future__ import annotations

import os

import numpy as np

from c3po.data.mocap_set import Clip, save_mocap_set
from c3po.data.skeleton import FPS
from c3po.data.synth.body import (
    ArmPlan,
    Draw,
    Landmarks,
    MotionPlan,
    blend_about,
    body_motion,
    make_performer,
    smooth_step,
    unit,
)

#: The set's one class name.
WORKSPACE_CLASS = "armWorkspace"
#: Wrist directions about the shoulder: azimuth from straight ahead toward the arm's own side
#: (negative: across the body), elevation from the horizontal (degrees).
AZIMUTH_DEG = (-45.0, 135.0)
ELEVATION_DEG = (-85.0, 85.0)
#: The wrist's distance from the shoulder, as a share of the arm's length.
REACH = (0.35, 0.98)
#: Across the body the hand stays in front of the chest: at least this share of the reach.
ACROSS_REACH = 0.65
#: Seconds between waypoints (the speed of the motion).
SEGMENT_S = (0.45, 1.4)
#: Clip lengths (frames at 30 Hz) and how many performers the clips are spread over.
FRAMES = (90, 180)
PERFORMERS = 40


def _waypoint(lm: Landmarks, lat: int, rng: np.random.Generator) -> np.ndarray:
    """A wrist position (upper-body frame, relative to SpineMid) of arm ``lat`` (+1 left)."""
    az = np.radians(rng.uniform(*AZIMUTH_DEG))
    el = np.radians(np.degrees(np.arcsin(rng.uniform(*np.sin(np.radians(ELEVATION_DEG))))))
    reach = rng.uniform(ACROSS_REACH if az < 0 else REACH[0], REACH[1]) * lm.reach
    direction = np.array([np.cos(el) * np.cos(az), lat * np.cos(el) * np.sin(az), np.sin(el)])
    return lm.shoulder[lat] + reach * direction


def _pole(lat: int, rng: np.random.Generator) -> np.ndarray:
    """An elbow direction: down, out to the arm's side and back, in random measure."""
    down, out, back = rng.uniform(0.2, 1.0), rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0)
    return unit(np.array([-back, lat * out, -down]))


def _arm_path(
    t: np.ndarray, lm: Landmarks, lat: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Wrist path ``[T, 3]`` and elbow direction ``[T, 3]`` of one arm over times ``t``."""
    times = [0.0]
    while times[-1] < t[-1]:
        times.append(times[-1] + rng.uniform(*SEGMENT_S))
    points = [_waypoint(lm, lat, rng) for _ in times]
    poles = [_pole(lat, rng) for _ in times]
    wrist = np.empty((len(t), 3))
    pole = np.empty((len(t), 3))
    shoulder = lm.shoulder[lat]
    for k in range(len(times) - 1):
        rows = (t >= times[k]) & (t < times[k + 1])
        if not rows.any():
            continue
        w = smooth_step((t[rows] - times[k]) / (times[k + 1] - times[k]))
        n = int(rows.sum())
        a, b = np.tile(points[k], (n, 1)), np.tile(points[k + 1], (n, 1))
        wrist[rows] = blend_about(np.tile(shoulder, (n, 1)), a, b, w)
        pole[rows] = unit((1 - w[:, None]) * poles[k] + w[:, None] * poles[k + 1])
    return wrist, pole


def workspace_clip(performer_id: int, frames: int, rng: np.random.Generator) -> np.ndarray:
    """Body-frame joints ``[frames, 25, 3]`` (x forward, y left, z up) of one clip: a performer
    drawn by ``performer_id`` moving both arms through random workspace paths."""
    perf = make_performer(performer_id, np.random.default_rng([performer_id, 7]))
    lm = Landmarks.of(perf)
    t = np.arange(frames) / FPS
    arms = {}
    for lat in (1, -1):
        wrist, pole = _arm_path(t, lm, lat, rng)
        arms[lat] = ArmPlan(weight=np.ones(frames), wrist=wrist, pole=pole)
    plan = MotionPlan(duration=float(t[-1]), arms=arms, hand="both")
    joints, _ = body_motion(perf, WORKSPACE_CLASS, t, Draw(rng), plan)
    return joints


def to_camera(body: np.ndarray, distance: float = 3.0) -> np.ndarray:
    """Body-frame joints to Kinect camera space, the performer facing the camera ``distance``
    metres away (the inverse of :func:`c3po.data.virtual_kinect.body_frame`'s axes)."""
    return np.stack([-body[..., 1], body[..., 2], distance - body[..., 0]], axis=-1)


def workspace_set(clips: int = 240, seed: int = 0) -> list[Clip]:
    """``clips`` clips (deterministic in ``seed``), spread over :data:`PERFORMERS` performers
    (subjects ``p00`` ...), :data:`FRAMES` frames each."""
    if clips < 1:
        raise ValueError(f"clips: expected at least 1, got {clips}")
    rng = np.random.default_rng([seed, 2718])
    out = []
    for k in range(clips):
        performer = k % PERFORMERS
        frames = int(rng.integers(FRAMES[0], FRAMES[1] + 1))
        joints = to_camera(workspace_clip(performer, frames, rng))
        out.append(Clip(f"workspace_{k:04d}", WORKSPACE_CLASS, f"p{performer:02d}", joints))
    return out


def write_workspace_set(path: str | os.PathLike, clips: int = 120, seed: int = 0) -> dict:
    """:func:`workspace_set` written as a mocap set at ``path``; returns its clips, frames and
    performers."""
    made = workspace_set(clips, seed)
    meta = {"source": "c3po workspace generator", "clips": clips, "seed": seed,
            "licence": "generated"}  # fmt: skip
    save_mocap_set(path, made, meta)
    return {"clips": len(made), "frames": sum(len(c.joints) for c in made),
            "subjects": len({c.subject for c in made})}  # fmt: skip
