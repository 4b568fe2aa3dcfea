"""Prepare a dataset: parse, refine, align and split a folder of NTU ``.skeleton`` files.

:func:`prepare` turns ``raw_dir/*.skeleton`` (plus, when present, ``raw_dir/clean/<stem>.npy``
noise-free joints) into one ``.npz`` file in the format of :mod:`c3po.data.prepared`, which every
later stage reads with :func:`c3po.data.prepared.load_prepared`.

Next to ``OUT.npz`` it writes ``OUT.train.txt`` / ``OUT.test.txt`` (the split, one stem a line)
and ``OUT.rejected.txt`` (each rejected file with its reason, usable as an exclusion list). The
outputs are byte-identical for the same inputs and settings (fixed zip timestamps, sorted order).
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from c3po import __version__
from c3po.data.align import align
from c3po.data.ntu import SUFFIX, parse_name, parse_skeleton, scene_stem
from c3po.data.prepared import FORMAT_VERSION
from c3po.data.refine import (
    MIN_FRAMES,
    NOISE_THRESHOLD_CM,
    REASONS,
    TEST_FRACTION,
    load_exclusions,
    refine,
    split_scenes,
)
from c3po.data.skeleton import CLASS_OF_ACTION, CLASS_TITLES, CLASSES, NUM_JOINTS
from c3po.utils.atomic import atomic_path, write_text
from c3po.utils.errors import C3POError, InputFileError

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


# --------------------------------------------------------------------------------------------
# Report


@dataclass
class ClassStats:
    """Table I row of one class: scenes seen, kept, in each split, and frames in each split."""

    total: int = 0
    kept: int = 0
    train: int = 0
    test: int = 0
    train_frames: int = 0
    test_frames: int = 0


@dataclass
class PrepareReport:
    """What :func:`prepare` did: the per-class table, rejections by reason, and throughput."""

    classes: dict[str, ClassStats]
    rejected: dict[str, int]
    rejections: list[tuple[str, str, str]] = field(default_factory=list)  # (stem, reason, detail)
    files: int = 0
    frames_read: int = 0
    seconds: float = 0.0
    out: Path | None = None
    has_clean: bool = False

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` object: ``classes`` (Table I) and ``rejected``, totals and the output path."""
        return {
            "classes": {name: vars(stats).copy() for name, stats in self.classes.items()},
            "rejected": dict(self.rejected),
            "files": self.files,
            "frames_read": self.frames_read,
            "train_frames": sum(s.train_frames for s in self.classes.values()),
            "test_frames": sum(s.test_frames for s in self.classes.values()),
            "clean": self.has_clean,
            "out": str(self.out) if self.out is not None else None,
        }

    def table(self) -> str:
        """Paper Table I for this data; 'Use rate' is train scenes / total, as in the paper."""
        head = f"{'Class':<24}{'Total':>7}{'Kept':>7}{'Train':>7}{'Test':>6}{'Use rate':>10}"
        head += f"{'Train frames':>14}{'Test frames':>13}"
        rows = [head, "-" * len(head)]
        total = ClassStats()
        for name, s in self.classes.items():
            rows.append(_row(CLASS_TITLES[name], s))
            for k in vars(total):
                setattr(total, k, getattr(total, k) + getattr(s, k))
        rows += ["-" * len(head), _row("All", total)]
        rejected = ", ".join(f"{r} {n}" for r, n in self.rejected.items() if n)
        rows.append(f"Rejected files: {rejected or 'none'}")
        return "\n".join(rows)


def _row(title: str, s: ClassStats) -> str:
    rate = f"{100.0 * s.train / s.total:.1f} %" if s.total else "-"
    return (
        f"{title:<24}{s.total:>7}{s.kept:>7}{s.train:>7}{s.test:>6}{rate:>10}"
        f"{s.train_frames:>14,}{s.test_frames:>13,}"
    )


# --------------------------------------------------------------------------------------------
# Prepare


@dataclass
class _Scene:
    stem: str
    cls: int
    frames: np.ndarray
    joints: np.ndarray  # camera space, float64 [T, 25, 3]
    clean: np.ndarray | None
    noise_cm: float


def prepare(
    raw_dir: str | os.PathLike,
    out_path: str | os.PathLike,
    exclude: Sequence[str | os.PathLike] = (),
    seed: int = 0,
    strict: bool = False,
    noise_threshold: float = NOISE_THRESHOLD_CM,
    main_actor: bool = False,
    min_frames: int = MIN_FRAMES,
    test_fraction: float = TEST_FRACTION,
    progress: bool = False,
) -> PrepareReport:
    """Parse, refine, align and split ``raw_dir/*.skeleton`` into the prepared file ``out_path``.

    Malformed files are skipped and reported (reason ``malformed``) unless ``strict``, where the
    first one raises its one-line :class:`InputFileError`. ``exclude`` lists exclusion files.
    When no scene is kept, or one split would be empty, only ``OUT.rejected.txt`` is written
    and a one-line :class:`C3POError` says so: such a file is of no use to Phase 1.
    """
    import time

    start = time.perf_counter()
    raw = Path(raw_dir)
    if not raw.is_dir():
        raise C3POError(f"--raw: {raw} is not a folder")
    paths = sorted(raw.glob(f"*{SUFFIX}"))
    if not paths:
        raise C3POError(f"--raw: no {SUFFIX} files in {raw}")
    if Path(out_path).is_dir():
        raise C3POError(f"--out: {out_path} is a folder, expected a .npz file name")
    if Path(out_path).suffix != ".npz":  # numpy would write a zip under any name
        raise C3POError(f"--out: {out_path}: expected a .npz file name (e.g. data.npz)")
    excluded = load_exclusions(exclude)
    clean_dir = raw / "clean"
    has_clean = clean_dir.is_dir()

    report = PrepareReport(
        classes={c: ClassStats() for c in CLASSES},
        rejected=dict.fromkeys(REASONS, 0),
        has_clean=has_clean,
    )
    digest = hashlib.sha256()
    kept: list[_Scene] = []

    def reject(stem: str, reason: str, detail: str) -> None:
        report.rejected[reason] += 1
        report.rejections.append((stem, reason, detail))

    for path in _progress(paths, progress):
        stem = scene_stem(path)
        report.files += 1
        try:
            action = parse_name(path).action
        except InputFileError as exc:
            if strict:
                raise
            reject(stem, "bad_name", _relative(exc))
            continue
        if action not in CLASS_OF_ACTION:
            reject(stem, "other_action", f"action A{action:03d} is not one of the six classes")
            continue
        cls = CLASSES.index(CLASS_OF_ACTION[action])
        report.classes[CLASSES[cls]].total += 1
        if stem in excluded:
            reject(stem, "excluded", "listed in an exclusion file")
            continue
        try:
            data = _read_bytes(path)
            digest.update(stem.encode() + b"\0" + hashlib.sha256(data).digest())
            sk = parse_skeleton(_decode(data, path), path)
            report.frames_read += len(sk.frames)
            result = refine(
                sk, main_actor=main_actor, min_frames=min_frames, noise_threshold=noise_threshold
            )
            clean = None
            if result.kept and has_clean:
                clean = _load_clean(clean_dir / f"{stem}.npy", len(sk.frames))[result.frames]
        except InputFileError as exc:
            if strict:
                raise
            reject(stem, "malformed", _relative(exc))
            continue
        if not result.kept:
            reject(stem, result.reason, result.detail)
            continue
        kept.append(_Scene(stem, cls, result.frames, result.joints, clean, result.noise_cm))

    split = split_scenes([s.stem for s in kept], [s.cls for s in kept], seed, test_fraction)
    test_set = set(split.test)
    kept.sort(key=lambda s: s.stem)
    arrays: dict[str, np.ndarray] = {}
    for part in ("train", "test"):
        members = [(i, s) for i, s in enumerate(kept) if (s.stem in test_set) == (part == "test")]
        for _, s in members:
            stats = report.classes[CLASSES[s.cls]]
            stats.kept += 1
            setattr(stats, part, getattr(stats, part) + 1)
            setattr(stats, f"{part}_frames", getattr(stats, f"{part}_frames") + len(s.frames))
        arrays.update(_stack_split(part, members, has_clean))
    report.out = Path(out_path)
    report.seconds = time.perf_counter() - start

    meta = {
        "format": FORMAT_VERSION,
        "version": __version__,
        "seed": seed,
        "source": {"kind": "ntu-skeleton", "files": report.files, "sha256": digest.hexdigest()},
        "settings": {
            "noise_threshold_cm": noise_threshold,
            "main_actor": main_actor,
            "min_frames": min_frames,
            "test_fraction": test_fraction,
            "exclude": sorted(Path(p).name for p in exclude),
            "excluded_names": len(excluded),
        },
        "alignment": "SpineMid origin; x forward, y = unit(ShoulderLeft - ShoulderRight), z up",
        "clean": has_clean,
        "table": {k: v for k, v in report.to_json().items() if k in ("classes", "rejected")},
        "rejections": [list(r) for r in report.rejections],
        "noise_cm": {s.stem: round(s.noise_cm, 3) for s in kept},
    }
    arrays["scenes"] = np.array([s.stem for s in kept], dtype=f"<U{_width(kept)}")
    arrays["classes"] = np.array(CLASSES)
    arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))

    out = Path(out_path)
    rejected = sidecar_path(out, "rejected.txt")
    _write_text(
        rejected, [f"{stem}  # {reason}: {detail}" for stem, reason, detail in report.rejections]
    )
    unusable = _unusable(report.files, len(kept), split.train, split.test)
    if unusable:
        raise C3POError(f"{out}: not written: {unusable} (reasons in {rejected})")
    _write_text(sidecar_path(out, "train.txt"), split.train)
    _write_text(sidecar_path(out, "test.txt"), split.test)
    save_npz(out, arrays)
    return report


def _unusable(files: int, kept: int, train: list[str], test: list[str]) -> str:
    """Why a split cannot be used (Phase 1 trains on one split and measures on the other), or ''."""
    if kept == 0:
        return f"no scene was kept of {files} file(s)"
    for part, stems in (("training", train), ("test", test)):
        if not stems:
            return (
                f"the {part} split is empty ({kept} scene(s) kept; a class needs at least 2 "
                "kept scenes to give one to each split)"
            )
    return ""


def sidecar_path(out_path: str | os.PathLike, suffix: str) -> Path:
    """A file written beside the prepared dataset: ``DATA.npz`` -> ``DATA.<suffix>``."""
    out = Path(out_path)
    base = out.with_suffix("") if out.suffix == ".npz" else out
    return base.with_name(f"{base.name}.{suffix}")


def _relative(exc: InputFileError) -> str:
    """The error's one-line message with the file named by basename (outputs stay portable)."""
    text = " ".join(str(exc).split())
    prefix = str(exc.path)
    return Path(prefix).name + text[len(prefix) :] if text.startswith(prefix) else text


def _progress(items: list[Path], enabled: bool) -> Iterable[Path]:
    if not enabled:
        return items
    from c3po.utils.progress import progress

    return progress(items, desc="prepare", unit="file", leave=False)


def _width(kept: list[_Scene]) -> int:
    return max([len(s.stem) for s in kept] + [1])


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from None


def _decode(data: bytes, path: Path) -> str:
    try:
        return data.decode("ascii")
    except UnicodeDecodeError as exc:
        raise InputFileError(
            path, f"not a text file (non-ASCII byte at offset {exc.start})"
        ) from None


def _load_clean(path: Path, n_frames: int) -> np.ndarray:
    """The clean joints of one scene, float64 ``[n_frames, 25, 3]``, validated."""
    try:
        clean = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise InputFileError(path, "clean skeleton missing (the folder clean/ exists)") from None
    except (OSError, ValueError) as exc:
        raise InputFileError(path, f"not a .npy array: {exc}") from None
    if clean.shape != (n_frames, NUM_JOINTS, 3):
        raise InputFileError(
            path, f"clean skeleton has shape {clean.shape}, expected ({n_frames}, {NUM_JOINTS}, 3)"
        )
    if not np.isfinite(clean).all():
        raise InputFileError(path, "clean skeleton holds NaN or inf")
    return clean.astype(np.float64, copy=False)


def _stack_split(
    part: str, members: list[tuple[int, _Scene]], has_clean: bool
) -> dict[str, np.ndarray]:
    if members:
        joints = np.concatenate([s.joints for _, s in members])
        x = align(joints).astype(np.float32)
        scene = np.concatenate([np.full(len(s.frames), i, dtype=np.int32) for i, s in members])
        cls = np.concatenate([np.full(len(s.frames), s.cls, dtype=np.int64) for _, s in members])
        frame = np.concatenate([s.frames.astype(np.int32) for _, s in members])
    else:
        x = np.zeros((0, NUM_JOINTS, 3), dtype=np.float32)
        scene, frame = np.zeros(0, np.int32), np.zeros(0, np.int32)
        cls = np.zeros(0, np.int64)
    out = {f"{part}_x": x, f"{part}_scene": scene, f"{part}_class": cls, f"{part}_frame": frame}
    if has_clean:
        clean = [s.clean for _, s in members]
        out[f"{part}_clean"] = (
            align(np.concatenate(clean)).astype(np.float32) if clean else np.zeros_like(x)
        )
    return out


def _write_text(path: Path, lines: Iterable[str]) -> None:

    text = "".join(f"{line}\n" for line in lines)
    write_text(path, text)


def save_npz(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> None:
    """Write ``arrays`` as an uncompressed ``.npz`` with fixed timestamps, atomically.

    ``np.savez`` stamps each member with the current time; this writer gives every member the
    same date, so equal arrays give byte-identical files.
    """
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)
