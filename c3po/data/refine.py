"""Refinement of NTU recordings and the seeded train/test split (paper Sec. III-B, Table I).

A recording is kept when, after dropping leading and trailing frames without a body, every frame
holds exactly one body, at least ``min_frames`` frames remain and its noise score is at most the
threshold. Optionally the NTU main-actor heuristic recovers recordings with extra (noise) bodies.

Noise score (centimetres). For the kept body, per frame ``t``:

- ``bone[t]``: mean over the 20 body bones (hand-tip and thumb bones excluded: Kinect tracks them
  poorly even on good recordings) of ``|L_b(t) - median_t L_b|``, how far each bone length is from
  its own median over the recording. A rigid body scores 0.
- ``jump[t]``: median over the 25 joints of ``|p_j(t) - p_j(t-1)|``, the typical frame-to-frame
  displacement. The median ignores a moving arm or a single swapped limb but not a whole skeleton
  that shakes.

The score is ``100 * mean_t (bone[t] + jump[t])``: the typical per-frame inconsistency of the
skeleton in cm, independent of the recording's length and of which action is performed. On the
embedded synthetic set, normal recordings (sensor jitter, inferred joints, occasional limb swaps
and jumps) score about 2-5 cm and "severe jitter" recordings 15-45 cm;
:data:`NOISE_THRESHOLD_CM` (8 cm) sits between the two. It means "the bones stretch, or the whole
body shakes, by more than 8 cm per frame on average", which no real performer does. For real NTU
data look at the scores (``meta["noise_cm"]`` of the prepared file, ``*.rejected.txt``) and move
the threshold with ``--noise-threshold`` if your exclusion lists disagree with it.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from c3po.data.ntu import SkeletonFile, body_positions, scene_stem
from c3po.data.skeleton import BONES, JOINT
from c3po.utils.errors import InputFileError

# Rejection reasons, in the order of the report. ``malformed``: the file does not parse;
# ``bad_name``: not an SsssCcccPpppRrrrAaaa name; ``other_action``: not one of the six classes;
# ``excluded``: listed in an exclusion file; ``empty``: no frame with a body; ``gap``: a frame
# without a body between frames with one; ``multi_body``: a frame with two or more bodies (not
# recovered); ``too_short``: fewer than ``min_frames`` frames left; ``noisy``: noise score above
# the threshold.
REASONS: tuple[str, ...] = (
    "malformed", "bad_name", "other_action", "excluded", "empty", "gap", "multi_body",
    "too_short", "noisy",
)  # fmt: skip

NOISE_THRESHOLD_CM = 8.0
MIN_FRAMES = 15  # half a second at 30 fps
TEST_FRACTION = 0.1
# Main-actor heuristic: a body whose (median per-frame) height / width ratio is below this is not a
# standing person (a wall, a chair or a sensor ghost); tracks shorter than MIN_TRACK are dropped.
MIN_HEIGHT_WIDTH_RATIO = 0.8
MIN_TRACK = 5

_FINGER_JOINTS = {JOINT[n] for n in ("HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight")}
NOISE_BONES: tuple[tuple[int, int], ...] = tuple(b for b in BONES if b[1] not in _FINGER_JOINTS)
_PARENT_IDX = np.array([b[0] for b in NOISE_BONES])
_CHILD_IDX = np.array([b[1] for b in NOISE_BONES])


@dataclass
class RefineResult:
    """Outcome of refining one recording.

    ``frames`` are the kept source frame indices, ``slot`` the index of the kept body within
    each frame, ``joints`` its camera-space positions float64 ``[len(frames), 25, 3]``. ``reason``
    is None for a kept recording, else one of :data:`REASONS`, with a human ``detail``.
    """

    frames: np.ndarray
    slot: np.ndarray
    joints: np.ndarray
    reason: str | None = None
    detail: str = ""
    noise_cm: float = float("nan")

    @property
    def kept(self) -> bool:
        return self.reason is None


def _rejected(reason: str, detail: str, noise_cm: float = float("nan")) -> RefineResult:
    empty = np.zeros(0, dtype=np.int64)
    return RefineResult(empty, empty, np.zeros((0, 25, 3)), reason, detail, noise_cm)


def frame_noise(joints: np.ndarray) -> np.ndarray:
    """Per-frame noise ``bone[t] + jump[t]`` in metres, ``[..., T]`` for joints ``[..., T, 25, 3]``.

    See the module docstring; ``jump`` of the first frame is 0.
    """
    joints = np.asarray(joints, dtype=np.float64)
    lengths = np.linalg.norm(joints[..., _CHILD_IDX, :] - joints[..., _PARENT_IDX, :], axis=-1)
    bone = np.abs(lengths - np.median(lengths, axis=-2, keepdims=True)).mean(-1)
    step = np.linalg.norm(np.diff(joints, axis=-3), axis=-1)
    jump = np.zeros_like(bone)
    jump[..., 1:] = np.median(step, axis=-1)
    return bone + jump


def noise_score(joints: np.ndarray) -> float:
    """Noise score of one recording in centimetres (module docstring); 0 for fewer than 2 frames."""
    if len(joints) < 2:
        return 0.0
    return float(100.0 * frame_noise(joints).mean())


def trimmed(present: np.ndarray) -> tuple[int, int] | None:
    """First and one-past-last index where ``present`` is true, or None."""
    idx = np.flatnonzero(present)
    if idx.size == 0:
        return None
    return int(idx[0]), int(idx[-1]) + 1


def select_single_body(sk: SkeletonFile) -> tuple[np.ndarray, np.ndarray] | RefineResult:
    """The one-body rule: (frames, slots) of the lone body, or a rejection."""
    counts = sk.body_counts()
    span = trimmed(counts > 0)
    if span is None:
        return _rejected("empty", "no frame holds a body")
    inner = counts[span[0] : span[1]]
    if (inner > 1).any():
        f = span[0] + int(np.flatnonzero(inner > 1)[0])
        return _rejected("multi_body", f"frame {f + 1} holds {counts[f]} bodies")
    if (inner == 0).any():
        f = span[0] + int(np.flatnonzero(inner == 0)[0])
        return _rejected("gap", f"frame {f + 1} holds no body")
    frames = np.arange(span[0], span[1], dtype=np.int64)
    return frames, np.zeros(len(frames), dtype=np.int64)


def main_actor_track(sk: SkeletonFile) -> tuple[int, np.ndarray, np.ndarray] | RefineResult:
    """NTU main-actor heuristic: the most moving plausible body (by bodyID), or a rejection.

    Bodies tracked for fewer than :data:`MIN_TRACK` frames, or wider than tall (median per-frame
    height/width below :data:`MIN_HEIGHT_WIDTH_RATIO`), are discarded; of the rest the one with
    the largest summed x/y/z variance of its joints is the actor. Returns ``(body_id, present,
    slot)``: over every frame of ``sk``, whether the actor is in it and its index there.
    """
    tracks: dict[int, list[tuple[int, int]]] = {}
    for f, bodies in enumerate(sk.frames):
        for s, body in enumerate(bodies):
            tracks.setdefault(body.body_id, []).append((f, s))
    if not tracks:
        return _rejected("empty", "no frame holds a body")
    best, best_motion = None, -1.0
    for body_id, where in tracks.items():
        if len(where) < MIN_TRACK:
            continue
        f_idx, s_idx = (np.array(v, dtype=np.int64) for v in zip(*where, strict=True))
        pos = body_positions(sk, f_idx, s_idx)
        spread = pos.max(axis=1) - pos.min(axis=1)  # [n, 3]
        ratio = np.median(spread[:, 1] / np.maximum(spread[:, 0], 1e-6))
        if ratio < MIN_HEIGHT_WIDTH_RATIO:
            continue
        motion = float(pos.var(axis=0).sum())
        if motion > best_motion:
            best, best_motion = body_id, motion
    if best is None:
        return _rejected("multi_body", "no body passes the main-actor plausibility checks")
    present = np.zeros(len(sk.frames), dtype=bool)
    slot = np.zeros(len(sk.frames), dtype=np.int64)
    for f, s in tracks[best]:
        present[f] = True
        slot[f] = s
    return best, present, slot


def select_main_actor(sk: SkeletonFile) -> tuple[np.ndarray, np.ndarray] | RefineResult:
    """(frames, slots) of the main actor (:func:`main_actor_track`), or a rejection.

    Its frames must be contiguous (after dropping leading/trailing frames without it), as in the
    one-body rule.
    """
    track = main_actor_track(sk)
    if isinstance(track, RefineResult):
        return track
    best, present, slot = track
    span = trimmed(present)
    assert span is not None
    inner = present[span[0] : span[1]]
    if not inner.all():
        f = span[0] + int(np.flatnonzero(~inner)[0])
        return _rejected("gap", f"main actor {best} is missing in frame {f + 1}")
    frames = np.arange(span[0], span[1], dtype=np.int64)
    return frames, slot[span[0] : span[1]]


def refine(
    sk: SkeletonFile,
    *,
    main_actor: bool = False,
    min_frames: int = MIN_FRAMES,
    noise_threshold: float = NOISE_THRESHOLD_CM,
) -> RefineResult:
    """Apply the body rule, the length rule and the noise filter to one recording."""
    chosen = select_main_actor(sk) if main_actor else select_single_body(sk)
    if isinstance(chosen, RefineResult):
        if chosen.reason == "multi_body" and not main_actor:
            chosen.detail += " (try the main-actor heuristic)"
        return chosen
    frames, slot = chosen
    if len(frames) < min_frames:
        return _rejected("too_short", f"{len(frames)} frames, fewer than {min_frames}")
    joints = body_positions(sk, frames, slot)
    score = noise_score(joints)
    if score > noise_threshold:
        return _rejected("noisy", f"noise score {score:.2f} cm > {noise_threshold:g} cm", score)
    return RefineResult(frames, slot, joints, None, "", score)


# --------------------------------------------------------------------------------------------
# Exclusion lists


def load_exclusions(paths: Iterable[str | os.PathLike]) -> set[str]:
    """Stems named in exclusion lists: one path or basename per line ('#' comments, blanks ok).

    Entries are matched by basename, with or without the ``.skeleton`` suffix.
    """
    names: set[str] = set()
    for path in paths:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputFileError(path, "exclusion list not found") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputFileError(path, f"cannot read exclusion list: {exc}") from None
        for line in text.splitlines():
            entry = line.split("#", 1)[0].strip()
            if entry:
                names.add(scene_stem(entry.replace("\\", "/")))
    return names


# --------------------------------------------------------------------------------------------
# Split


@dataclass
class SceneSplit:
    """Scene stems of the train and test sets, each sorted."""

    train: list[str] = field(default_factory=list)
    test: list[str] = field(default_factory=list)


def split_scenes(
    stems: Sequence[str],
    classes: Sequence[int],
    seed: int = 0,
    test_fraction: float = TEST_FRACTION,
) -> SceneSplit:
    """Seeded split by scene, per class: ``round(test_fraction * n)`` test scenes of each class.

    Each class's stems are sorted, then shuffled by ``default_rng([seed, class])``, so the split of
    one class does not depend on the others. A class with at least two scenes gets at least one
    test and one train scene.
    """
    if len(stems) != len(classes):
        raise ValueError("stems and classes differ in length")
    by_class: dict[int, list[str]] = {}
    for stem, c in zip(stems, classes, strict=True):
        by_class.setdefault(int(c), []).append(stem)
    out = SceneSplit()
    for c in sorted(by_class):
        members = sorted(by_class[c])
        n = len(members)
        n_test = int(np.floor(test_fraction * n + 0.5))
        if n >= 2:
            n_test = min(max(n_test, 1), n - 1)
        order = np.random.default_rng([seed, c]).permutation(n)
        test_idx = set(order[:n_test].tolist())
        for k, stem in enumerate(members):
            (out.test if k in test_idx else out.train).append(stem)
    out.train.sort()
    out.test.sort()
    return out
