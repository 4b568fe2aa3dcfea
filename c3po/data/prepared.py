"""The prepared dataset file (``.npz``) written by :func:`c3po.data.prepare.prepare`, and its reader.

========================  ========================================================================
``train_x``, ``test_x``   float32 ``[N, 25, 3]`` aligned joints (metres, torso frame, paper Eq. 4-5)
``train_clean`` ...       optional float32 ``[N, 25, 3]``: the clean skeleton of the same frames,
                          aligned with its *own* torso frame (so it is what a perfect sensor gives)
``*_scene``               int32 index into ``scenes`` (the kept stems, sorted)
``*_class``               int64 index into ``classes`` (:data:`c3po.data.skeleton.CLASSES`)
``*_frame``               int32 frame index in the source ``.skeleton`` file
``meta``                  JSON: seed, source digest, version, settings, the table, rejections
========================  ========================================================================

:func:`load_prepared` checks every key and shape and returns a :class:`PreparedData`; a damaged
or foreign file is a one-line :class:`~c3po.utils.errors.InputFileError` naming the key.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from c3po.data.skeleton import NUM_JOINTS
from c3po.utils.errors import InputFileError

FORMAT_VERSION = 1
_REQUIRED = (
    "train_x", "test_x", "train_scene", "test_scene", "train_class", "test_class",
    "train_frame", "test_frame", "scenes", "classes", "meta",
)  # fmt: skip


@dataclass
class Split:
    """One split of a prepared dataset; row ``i`` is one frame of scene ``scene[i]``."""

    x: np.ndarray  # float32 [N, 25, 3] aligned
    clean: np.ndarray | None  # float32 [N, 25, 3] aligned clean skeleton, if present
    scene: np.ndarray  # int32 [N], index into PreparedData.scenes
    cls: np.ndarray  # int64 [N], index into CLASSES
    frame: np.ndarray  # int32 [N], frame in the source file

    def __len__(self) -> int:
        return len(self.x)

    def class_interleaved(self, max_frames: int | None = None) -> np.ndarray:
        """Row indices: scenes in class-interleaved order, frames in temporal order.

        This is the evaluation order of the paper's Table II (docs/data.md).

        Round ``k`` takes the ``k``-th scene (by scene index) of each class in class order; a
        class with fewer scenes drops out. The result is truncated to ``max_frames`` rows.
        """
        order = np.lexsort((self.frame, self.scene))
        scenes, starts = np.unique(self.scene[order], return_index=True)
        bounds = np.append(starts, len(order))
        by_class: dict[int, list[int]] = {}
        for k, _ in enumerate(scenes):
            by_class.setdefault(int(self.cls[order[starts[k]]]), []).append(k)
        queues = [by_class[c] for c in sorted(by_class)]
        picked = []
        for r in range(max((len(q) for q in queues), default=0)):
            picked += [q[r] for q in queues if r < len(q)]
        rows = (
            np.concatenate([order[bounds[k] : bounds[k + 1]] for k in picked])
            if picked
            else np.zeros(0, dtype=np.int64)
        )
        return rows[:max_frames] if max_frames is not None else rows


@dataclass
class PreparedData:
    """A prepared dataset file: both splits, the scene stems, class names and metadata."""

    train: Split
    test: Split
    scenes: np.ndarray
    classes: tuple[str, ...]
    meta: dict[str, Any]
    path: Path

    @property
    def has_clean(self) -> bool:
        return self.train.clean is not None


def load_prepared(path: str | os.PathLike) -> PreparedData:
    """Load a file written by :func:`prepare`; a bad file raises InputFileError naming the key."""
    path = Path(path)
    arrays = read_archive(path, "prepared dataset", _REQUIRED)
    if ("train_clean" in arrays) != ("test_clean" in arrays):
        missing = "test_clean" if "train_clean" in arrays else "train_clean"
        raise InputFileError(path, f"missing key '{missing}'")
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError:
        raise InputFileError(path, "key 'meta' is not valid JSON") from None
    scenes = arrays["scenes"]
    splits = {}
    for part in ("train", "test"):
        x = arrays[f"{part}_x"]
        if x.ndim != 3 or x.shape[1:] != (NUM_JOINTS, 3):
            raise InputFileError(path, f"key '{part}_x' has shape {x.shape}, expected (N, 25, 3)")
        n = len(x)
        for key in ("clean", "scene", "class", "frame"):
            name = f"{part}_{key}"
            if name in arrays and len(arrays[name]) != n:
                raise InputFileError(
                    path, f"key '{name}' has {len(arrays[name])} rows, expected {n}"
                )
        scene = arrays[f"{part}_scene"]
        if n and (scene.min() < 0 or scene.max() >= len(scenes)):
            raise InputFileError(path, f"key '{part}_scene' indexes past 'scenes'")
        splits[part] = Split(
            x=x,
            clean=arrays.get(f"{part}_clean"),
            scene=scene,
            cls=arrays[f"{part}_class"],
            frame=arrays[f"{part}_frame"],
        )
    return PreparedData(
        train=splits["train"],
        test=splits["test"],
        scenes=scenes,
        classes=tuple(str(c) for c in arrays["classes"]),
        meta=meta,
        path=path,
    )


def read_archive(path: Path, what: str, required: Sequence[str]) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` file ``path`` (``what`` names its kind in the errors), read
    without pickles; a missing file, something that is not a complete zip archive, a missing
    ``required`` key or an unreadable member is an InputFileError naming the file and key."""
    if not path.is_file():
        raise InputFileError(path, f"{what} not found")
    if not zipfile.is_zipfile(path):  # np.load would take a .npy, or try a pickle
        raise InputFileError(path, f"not a {what} (.npz): not a complete zip archive")
    try:
        npz = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise InputFileError(path, f"not a {what} (.npz): {exc}") from None
    with npz:
        for key in required:
            if key not in npz.files:
                raise InputFileError(path, f"missing key '{key}' (not a {what}?)")
        arrays = {}
        for key in sorted(npz.files):
            try:
                arrays[key] = npz[key]
            except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError) as exc:
                raise InputFileError(
                    path, f"key '{key}' is unreadable (truncated file?): {exc}"
                ) from None
    return arrays
