"""Recordings of human motion as c3po reads them: one reader per file type, one place.

:func:`read_recording` picks the reader of a file by its suffix (:data:`INPUT_SUFFIXES`) and
returns a :class:`Recording`: camera-space joints ``[T, 25, 3]`` in the NTU / Kinect v2 joint
order (docs/data.md), the source frame of each row and the frame rate. ``c3po retarget``,
``c3po stream``, ``c3po eval`` and ``c3po data show`` read recordings here; a new format is a new
reader in this module and an entry of the table.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from c3po.data.skeleton import CONTROL_DT, FPS, NUM_JOINTS
from c3po.utils.errors import C3POError, InputFileError

INPUT_SUFFIXES: tuple[str, ...] = (".skeleton", ".npy", ".csv")
CSV_COLUMNS = NUM_JOINTS * 3


@dataclass
class Recording:
    """Camera-space joints of one performer, in temporal order.

    ``joints``: float64 ``[T, 25, 3]`` (metres, Kinect camera space, NTU joint order);
    ``frames``: float64 ``[T]``, the position of each row in the source (frame index; fractional
    after resampling); ``fps``: the source's frame rate; ``source``: what was read.
    """

    joints: np.ndarray
    frames: np.ndarray
    fps: float
    source: str

    def __len__(self) -> int:
        return len(self.joints)


def read_recording(path: str | os.PathLike, fps: float = FPS, body: int | None = None) -> Recording:
    """Read a ``.skeleton``, ``.npy`` or ``.csv`` recording (chosen by the suffix).

    ``body``: for ``.skeleton`` files, the 0-based index of the body to follow among the file's
    bodies in order of first appearance (None: the only body, else the main actor that
    ``c3po data prepare --main-actor`` picks). Leading and trailing frames without that body
    are dropped; a frame without it in between is an error (nothing to retarget there).
    """
    path = Path(path)
    if not math.isfinite(fps) or fps <= 0:
        raise C3POError(f"--fps: must be a positive number, got {fps}")
    suffix = path.suffix.lower()
    if suffix not in INPUT_SUFFIXES:
        raise InputFileError(
            path, f"unknown recording type {suffix or '(none)'!r} (use {', '.join(INPUT_SUFFIXES)})"
        )
    if not path.is_file():
        raise InputFileError(path, "no such file")
    if body is not None and suffix != ".skeleton":
        raise C3POError(f"--body: only .skeleton files hold several bodies, not {path.name}")
    if suffix == ".skeleton":
        joints, frames = _skeleton_joints(path, body)
    elif suffix == ".npy":
        joints = _npy_joints(path)
        frames = np.arange(len(joints), dtype=np.float64)
    else:
        joints = read_joints_csv(path)
        frames = np.arange(len(joints), dtype=np.float64)
    if len(joints) == 0:
        raise InputFileError(path, "holds no frame")
    return Recording(joints, frames, float(fps), str(path))


def _skeleton_joints(path: Path, body: int | None) -> tuple[np.ndarray, np.ndarray]:
    from c3po.data.ntu import body_positions, read_skeleton
    from c3po.data.refine import RefineResult, select_main_actor, select_single_body

    sk = read_skeleton(path)
    if body is not None:
        chosen: Any = _select_body(sk, body, path)
    else:
        counts = sk.body_counts()
        chosen = select_main_actor(sk) if (counts > 1).any() else select_single_body(sk)
    if isinstance(chosen, RefineResult):
        hint = " (choose a body with --body K)" if chosen.reason == "multi_body" else ""
        raise InputFileError(path, f"{chosen.detail}{hint}")
    frames, slot = chosen
    return body_positions(sk, frames, slot), frames.astype(np.float64)


def _select_body(sk: Any, body: int, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(frames, slots) of the ``body``-th body (by first appearance) of a skeleton file."""
    order: list[int] = []
    where: dict[int, list[tuple[int, int]]] = {}
    for f, bodies in enumerate(sk.frames):
        for s, b in enumerate(bodies):
            if b.body_id not in where:
                order.append(b.body_id)
                where[b.body_id] = []
            where[b.body_id].append((f, s))
    if not 0 <= body < len(order):
        raise C3POError(
            f"--body: {path.name} holds {len(order)} body(ies) (K = 0..{len(order) - 1}), "
            f"got {body}"
        )
    seen = where[order[body]]
    frames = np.array([f for f, _ in seen], dtype=np.int64)
    missing = np.flatnonzero(np.diff(frames) != 1)
    if missing.size:
        gap = int(frames[missing[0]]) + 1
        raise InputFileError(path, f"body {body} is missing in frame {gap + 1}")
    return frames, np.array([s for _, s in seen], dtype=np.int64)


def _npy_joints(path: Path) -> np.ndarray:
    try:
        arr = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise InputFileError(path, f"not a .npy array: {' '.join(str(exc).split())}") from None
    if arr.ndim == 2 and arr.shape[1] == CSV_COLUMNS:
        arr = arr.reshape(len(arr), NUM_JOINTS, 3)
    if arr.ndim != 3 or arr.shape[1:] != (NUM_JOINTS, 3):
        raise InputFileError(path, f"shape {arr.shape}, expected (T, 25, 3) or (T, 75)")
    if not np.issubdtype(arr.dtype, np.number):
        raise InputFileError(path, f"dtype {arr.dtype} is not numeric")
    arr = arr.astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(arr).reshape(len(arr), -1).all(-1))
    if bad.size:
        raise InputFileError(path, f"frame {int(bad[0])} holds NaN or inf")
    return arr


def read_joints_csv(path: str | os.PathLike) -> np.ndarray:
    """Camera-space joints ``[T, 25, 3]`` of a CSV recording (docs/retarget.md).

    One frame per line: 75 comma-separated numbers, ``x, y, z`` of each joint in NTU order
    (SpineBase x, y, z, SpineMid x, y, z, ...); an optional first line of column names (any
    line 1 that is not all numbers) is skipped, blank lines are ignored.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(path, f"cannot read: {exc}") from None
    rows = []
    for number, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not row or all(not cell.strip() for cell in row):
            continue
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            if number == 1:
                continue  # the header
            col = next(k for k, c in enumerate(row) if not _is_float(c))
            raise InputFileError(
                path, f"column {col + 1}: not a number: {row[col].strip()[:30]!r}", line=number
            ) from None
        if len(values) != CSV_COLUMNS:
            raise InputFileError(
                path, f"{len(values)} values, expected {CSV_COLUMNS} (x,y,z of 25 joints)",
                line=number,
            )  # fmt: skip
        if not all(math.isfinite(v) for v in values):
            raise InputFileError(path, "non-finite value", line=number)
        rows.append(values)
    return np.asarray(rows, dtype=np.float64).reshape(len(rows), NUM_JOINTS, 3)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def resample(rec: Recording, dt: float = CONTROL_DT) -> Recording:
    """``rec`` linearly interpolated in camera space at ``t = 0, dt, 2 dt, ...`` (its length)."""
    duration = (len(rec) - 1) / rec.fps
    steps = int(math.floor(duration / dt + 1e-9)) + 1
    pos = np.arange(steps) * dt * rec.fps  # fractional row index
    lo = np.minimum(np.floor(pos).astype(np.int64), len(rec) - 1)
    hi = np.minimum(lo + 1, len(rec) - 1)
    w = (pos - lo)[:, None, None]
    joints = (1.0 - w) * rec.joints[lo] + w * rec.joints[hi]
    frames = rec.frames[0] + pos
    return Recording(joints, frames, 1.0 / dt, rec.source)
