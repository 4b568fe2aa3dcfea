"""Synthetic NTU RGB+D skeleton data: the embedded default data set (docs/synthetic.md).

The real NTU RGB+D recordings are licence-gated, so c3po ships a procedural generator that
writes genuine ``.skeleton`` files for the paper's six classes: anthropometric performers of
varied height and handedness, parameterised class motions with idle sway, NTU's three-camera
capture geometry, Kinect-like noise, and bad recordings at about NTU's rate (frames with no body,
a second spurious body, severe jitter) for the refinement step to reject. Everything is drawn from
numpy generators seeded by (seed, class, scene), so a seed gives byte-identical files.

Public API: :func:`generate_dataset`, :func:`generate_scene` and :func:`canonical_motion`.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from c3po.data.skeleton import CLASSES, CONTROL_DT, FPS, NTU_ACTION
from c3po.data.synth import kinect
from c3po.data.synth.body import (
    ONE_ARM_CLASSES,
    Draw,
    Performer,
    make_performer,
    pose_scene,
)
from c3po.utils.atomic import write_bytes, write_text
from c3po.utils.errors import C3POError

__all__ = [
    "BAD_KINDS", "BAD_RATE", "MANIFEST", "Scene", "canonical_motion", "generate_dataset",
    "format_scene", "generate_scene", "scene_kind", "scene_name",
]  # fmt: skip

BAD_KINDS: tuple[str, ...] = ("empty_frames", "second_body", "severe_jitter")
# Share of bad recordings per class, after the files the paper's authors excluded
# (356, 368, 392, 516, 384, 400 of 948), with wipe face held under one half.
BAD_RATE: dict[str, float] = {
    "cheer_up": 0.37, "hand_waving": 0.38, "pointing": 0.40,
    "wipe_face": 0.47, "salute": 0.40, "palms_together": 0.42,
}  # fmt: skip
_KIND_SHARE = (0.35, 0.35, 0.30)  # of the bad files: empty frames, second body, severe jitter
FRAMES = (40, 120)  # clip length range at 30 fps
N_SETUPS, N_PERFORMERS = 17, 40
MAX_SCENES = 6 * N_SETUPS * N_PERFORMERS  # distinct (setup, performer, camera, replication)
MANIFEST = "synth_manifest.json"
_GOLDEN = 0.6180339887498949
_BODY_ID0 = 72057594037927936  # Kinect tracking ids start at 2**56


@dataclass
class Scene:
    """One generated recording.

    ``skeleton`` is what the ``.skeleton`` file holds; ``clean`` the noise-free camera-space
    joints of the performer ``[T, 25, 3]``, one row per frame (also where the file has no body);
    ``meta`` the ground truth: class, kind (``good`` or one of :data:`BAD_KINDS`), performer,
    height, performing hand, view angle, camera distance and the noise events applied.
    """

    name: str
    skeleton: Any  # c3po.data.ntu.SkeletonFile
    clean: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)


def scene_name(cls: str, index: int) -> str:
    """The NTU stem ``SsssCcccPpppRrrrAaaa`` of scene ``index`` of ``cls`` (unique per class).

    Scenes come in groups of six (three cameras x two replications) of one performance setting;
    group ``k`` uses setup ``k % 17 + 1`` and a performer that differs within each setup.
    """
    _check_class(cls)
    if not 0 <= index < MAX_SCENES:
        raise C3POError(f"scene index {index} out of range 0..{MAX_SCENES - 1}")
    k = index // 6
    camera = index % 3 + 1
    replication = (index // 3) % 2 + 1
    setup = k % N_SETUPS + 1
    performer = (k // N_SETUPS + 7 * (k % N_SETUPS)) % N_PERFORMERS + 1
    return f"S{setup:03d}C{camera:03d}P{performer:03d}R{replication:03d}A{NTU_ACTION[cls]:03d}"


def scene_kind(cls: str, index: int, seed: int = 0) -> str:
    """``good`` or the bad kind of scene ``index``: a per-class golden-ratio sequence, so every
    prefix of a class holds very nearly :data:`BAD_RATE` bad files, split as ``_KIND_SHARE``."""
    u0 = np.random.default_rng([seed, 4, NTU_ACTION[cls]]).random()
    u = (u0 + index * _GOLDEN) % 1.0
    rate = BAD_RATE[cls]
    bounds = np.cumsum(_KIND_SHARE) * rate
    for kind, bound in zip(BAD_KINDS, bounds, strict=True):
        if u < bound:
            return kind
    return "good"


def _check_class(cls: str) -> None:
    if cls not in NTU_ACTION:
        raise C3POError(f"unknown class {cls!r}; expected one of {', '.join(CLASSES)}")


def _performer(seed: int, pid: int) -> Performer:
    return make_performer(pid, np.random.default_rng([seed, 1, pid]))


def _setup(seed: int, setup: int) -> kinect.Setup:
    return kinect.make_setup(np.random.default_rng([seed, 2, setup]))


def generate_scene(cls: str, index: int, seed: int = 0) -> Scene:
    """Generate scene ``index`` of class ``cls`` (deterministic in ``seed``, ``cls``, ``index``)."""
    from c3po.data.ntu import Body, SkeletonFile, parse_name

    name = scene_name(cls, index)
    ids = parse_name(name)
    kind = scene_kind(cls, index, seed)
    perf = _performer(seed, ids.performer)
    setup = _setup(seed, ids.setup)
    rng = np.random.default_rng([seed, 3, NTU_ACTION[cls], index])
    _, body, plan = pose_scene(perf, cls, Draw(rng), FPS, FRAMES)
    n = len(body)

    # Capture geometry: the performer faces camera 2 (replication 1) or 3 (replication 2).
    faced = 2 if ids.replication == 1 else 3
    yaw = np.radians(kinect.CAMERA_AZIMUTH_DEG[faced] + rng.normal(0.0, 6.0))
    world = kinect.place_performer(body, yaw, np.array([*rng.uniform(-0.2, 0.2, 2), 0.0]))
    camera = kinect.make_camera(setup, ids.camera, rng)
    clean = camera.to_camera(world)
    view = (kinect.CAMERA_AZIMUTH_DEG[ids.camera] - np.degrees(yaw) + 180.0) % 360.0 - 180.0

    cap = kinect.kinect_noise(clean, view, rng)
    present = np.ones(n, dtype=bool)
    if rng.random() < 0.15:
        present[: int(rng.integers(1, 7))] = False
    if rng.random() < 0.10:
        present[n - int(rng.integers(1, 5)) :] = False
    ghost = np.zeros(n, dtype=bool)
    if kind == "empty_frames":
        inside = np.flatnonzero(present)
        lo, hi = inside[0] + 3, inside[-1] - 3
        for _ in range(int(rng.integers(1, 4))):
            length = int(rng.integers(1, 11))
            start = int(rng.integers(lo, max(hi - length, lo + 1)))
            present[start : start + length] = False
    elif kind == "second_body":
        length = max(int(round(n * rng.uniform(0.1, 1.0))), 3)
        start = int(rng.integers(0, n - length + 1))
        ghost[start : start + length] = True
    elif kind == "severe_jitter":
        kinect.severe_jitter(cap, rng)

    fields = kinect.joint_fields(cap.joints, cap.state)
    info = kinect.body_fields(cap.joints, cap.state, rng)
    body_id = _BODY_ID0 + int(rng.integers(1, 100_000))
    frames: list[list[Any]] = [
        [Body(body_id, info[t], fields[t])] if present[t] else [] for t in range(n)
    ]
    if ghost.any():
        g = kinect.noise_body(clean[0], int(ghost.sum()), rng)
        g_state = np.where(rng.random(g.shape[:2]) < 0.5, kinect.INFERRED, kinect.TRACKED)
        g_fields = kinect.joint_fields(g, g_state)
        g_info = kinect.body_fields(g, g_state, rng)
        g_id = body_id + int(rng.integers(1, 5000))
        first = rng.random() < 0.5
        for k, t in enumerate(np.flatnonzero(ghost)):
            extra = Body(g_id, g_info[k], g_fields[k])
            frames[t] = [extra, *frames[t]] if first else [*frames[t], extra]

    meta = {
        "class": cls,
        "kind": kind,
        "performer": ids.performer,
        "height": round(perf.height, 4),
        "hand": plan.hand,
        "view_deg": round(float(view), 2),
        "distance": round(float(np.linalg.norm(clean[:, 1].mean(0))), 4),
        "frames": n,
        "body_frames": int(present.sum()),
        "events": cap.events,
    }
    return Scene(name, SkeletonFile(frames, name=name), clean, meta)


def generate_dataset(
    out: Path, scenes_per_class: int = 120, seed: int = 0, clean: bool = False
) -> dict[str, Any]:
    """Write ``scenes_per_class`` ``.skeleton`` files per class into ``out`` (atomically).

    With ``clean=True`` also writes ``out/clean/<stem>.npy``: float64 ``[T, 25, 3]`` noise-free
    camera-space joints, one row per frame of the file. ``out/synth_manifest.json`` records the
    ground truth of every scene (class, kind, performer, hand, view, ...). Returns a summary:
    files and frames per class, bad files per kind and per class, left-handed performances.
    """
    from c3po.data.ntu import SUFFIX

    if not 1 <= scenes_per_class <= MAX_SCENES:
        raise C3POError(f"scenes_per_class must be in 1..{MAX_SCENES}, got {scenes_per_class}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise C3POError(f"{out}: output path exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        if clean:
            (out / "clean").mkdir(exist_ok=True)
    except OSError as exc:
        raise C3POError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    files = {c: 0 for c in CLASSES}
    frames = {c: 0 for c in CLASSES}
    bad = {k: 0 for k in BAD_KINDS}
    bad_per_class = {c: {k: 0 for k in BAD_KINDS} for c in CLASSES}
    left_handed = 0
    manifest: dict[str, Any] = {}
    for cls in CLASSES:
        for index in range(scenes_per_class):
            scene = generate_scene(cls, index, seed)
            write_text(out / f"{scene.name}{SUFFIX}", format_scene(scene.skeleton))
            if clean:
                _atomic_save_npy(out / "clean" / f"{scene.name}.npy", scene.clean)
            files[cls] += 1
            frames[cls] += scene.meta["frames"]
            if scene.meta["kind"] != "good":
                bad[scene.meta["kind"]] += 1
                bad_per_class[cls][scene.meta["kind"]] += 1
            left_handed += scene.meta["hand"] == "left" and cls in ONE_ARM_CLASSES
            manifest[scene.name] = scene.meta
    total = sum(files.values())
    summary = {
        "out": str(out),
        "seed": seed,
        "scenes_per_class": scenes_per_class,
        "files": files,
        "frames": frames,
        "bad": bad,
        "bad_per_class": bad_per_class,
        "bad_fraction": round(sum(bad.values()) / total, 4),
        "left_handed_one_arm": left_handed,
        "clean": clean,
    }
    recorded = {k: v for k, v in summary.items() if k != "out"}  # the same bytes in any folder
    text = json.dumps({"summary": recorded, "scenes": manifest}, indent=1, sort_keys=True)
    write_text(out / MANIFEST, text + "\n")
    return summary


_JOINT_LINE = " ".join(["%.7f"] * 3 + ["%.4f"] * 4 + ["%.6f"] * 4 + ["%d"])
_BODY_LINE = "%d %d %d %d %d %d %.6f %.6f %d"


def format_scene(sk: Any) -> str:
    """NTU text of a generated recording, with the fixed precision the generator rounds to.

    Same layout as :func:`c3po.data.ntu.format_skeleton` (which prints every float at repr
    precision, for arbitrary input) and read back exactly by :func:`c3po.data.ntu.read_skeleton`;
    fixed formats make writing the default set about five times faster.
    """
    out = [str(len(sk.frames))]
    for frame in sk.frames:
        out.append(str(len(frame)))
        for body in frame:
            out.append(f"{int(body.body_id)} " + _BODY_LINE % tuple(body.info.tolist()))
            out.append("25")
            out.extend(map(_JOINT_LINE.__mod__, map(tuple, body.joints.tolist())))
    out.append("")
    return "\n".join(out)


def _atomic_save_npy(path: Path, array: np.ndarray) -> None:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(array, dtype=np.float64))
    write_bytes(path, buf.getvalue())


def canonical_motion(cls: str, fps: float = 1.0 / CONTROL_DT) -> np.ndarray:
    """Noise-free typical instance of ``cls``: joints ``[T, 25, 3]`` in the torso frame (Eq. 4-5).

    An average-height (1.70 m) right-handed performer with default proportions does the class
    once with the typical value of every motion parameter and no idle sway, sampled at ``fps``
    (origin SpineMid, x forward, y to the performer's left, z up, metres).
    """
    from c3po.data.align import align

    _check_class(cls)
    if not fps > 0:
        raise C3POError(f"fps must be positive, got {fps}")
    _, body, _ = pose_scene(make_performer(0), cls, Draw(None), float(fps))
    return align(body)
