"""The prepared dataset: parse, refine, align and split a folder of NTU ``.skeleton`` files.

:func:`prepare` turns ``raw_dir/*.skeleton`` (plus, when present, ``raw_dir/clean/<stem>.npy``
noise-free joints) into one ``.npz`` file that every later stage reads with :func:`load_prepared`:

========================  ========================================================================
``train_x``, ``test_x``   float32 ``[N, 25, 3]`` aligned joints (metres, torso frame, SPEC 3.3)
``train_clean`` ...       optional float32 ``[N, 25, 3]``: the clean skeleton of the same frames,
                          aligned with its *own* torso frame (so it is what a perfect sensor gives)
``*_scene``               int32 index into ``scenes`` (the kept stems, sorted)
``*_class``               int64 index into ``classes`` (:data:`c3po.skeleton.CLASSES`)
``*_frame``               int32 frame index in the source ``.skeleton`` file
``meta``                  JSON: seed, source digest, version, settings, the table, rejections
========================  ========================================================================

Next to ``OUT.npz`` it writes ``OUT.train.txt`` / ``OUT.test.txt`` (the split, one stem a line)
and ``OUT.rejected.txt`` (each rejected file with its reason, usable as an exclusion list). The
outputs are byte-identical for the same inputs and settings (fixed zip timestamps, sorted order).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from c3po import __version__
from c3po.align import align
from c3po.atomic import atomic_path, write_text
from c3po.errors import C3POError, InputFileError
from c3po.ntu import SUFFIX, parse_name, parse_skeleton, scene_stem
from c3po.refine import (
    MIN_FRAMES,
    NOISE_THRESHOLD_CM,
    REASONS,
    TEST_FRACTION,
    load_exclusions,
    refine,
    split_scenes,
)
from c3po.skeleton import CLASS_OF_ACTION, CLASS_TITLES, CLASSES, NUM_JOINTS

FORMAT_VERSION = 1
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
_REQUIRED = (
    "train_x", "test_x", "train_scene", "test_scene", "train_class", "test_class",
    "train_frame", "test_frame", "scenes", "classes", "meta",
)  # fmt: skip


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
        """The SPEC 9 keys ``classes`` and ``rejected``, plus totals and the output path."""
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
    _write_text(sidecar_path(out, "train.txt"), split.train)
    _write_text(sidecar_path(out, "test.txt"), split.test)
    _write_text(
        sidecar_path(out, "rejected.txt"),
        [f"{stem}  # {reason}: {detail}" for stem, reason, detail in report.rejections],
    )
    save_npz(out, arrays)
    return report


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
    from c3po.progress import progress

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


# --------------------------------------------------------------------------------------------
# Loader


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
        """Row indices: scenes in class-interleaved order, frames in temporal order (SPEC 6.6).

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
    if not path.is_file():
        raise InputFileError(path, "prepared dataset not found")
    if not zipfile.is_zipfile(path):  # np.load would take a .npy, or try a pickle
        raise InputFileError(path, "not a prepared dataset (.npz): not a complete zip archive")
    try:
        npz = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise InputFileError(path, f"not a prepared dataset (.npz): {exc}") from None
    with npz:
        names = set(npz.files)
        for key in _REQUIRED:
            if key not in names:
                raise InputFileError(path, f"missing key '{key}' (not a prepared dataset?)")
        if ("train_clean" in names) != ("test_clean" in names):
            missing = "test_clean" if "train_clean" in names else "train_clean"
            raise InputFileError(path, f"missing key '{missing}'")
        arrays = {key: _member(npz, key, path) for key in sorted(names)}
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


def _member(npz: Any, key: str, path: Path) -> np.ndarray:
    try:
        return npz[key]
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError) as exc:
        raise InputFileError(path, f"key '{key}' is unreadable (truncated file?): {exc}") from None


# --------------------------------------------------------------------------------------------
# Default dataset


DEFAULT_SCENES_PER_CLASS = 120
DEFAULT_SEED = 0


def cache_root(cache_dir: str | os.PathLike | None = None) -> Path:
    """``cache_dir``, else ``$C3PO_CACHE``, else ``~/.cache/c3po``."""
    if cache_dir is not None:
        return Path(cache_dir)
    env = os.environ.get("C3PO_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "c3po"


# Modules whose code decides the content of the default dataset (generator, reader, refinement,
# alignment, this file); their source is hashed into the cache key.
_PIPELINE_MODULES = ("c3po.synth", "c3po.ntu", "c3po.refine", "c3po.align", "c3po.skeleton")


def pipeline_fingerprint() -> str:
    """Short hash of the source of the modules that generate and prepare the default dataset.

    It is part of the cache key, so a changed generator or refinement (an upgrade, or an edited
    editable install) builds a new default dataset instead of silently reusing a stale one.
    """
    import importlib

    files = [Path(__file__)]
    for name in _PIPELINE_MODULES:
        module_file = Path(importlib.import_module(name).__file__)
        is_package = module_file.name == "__init__.py"
        files += sorted(module_file.parent.glob("*.py")) if is_package else [module_file]
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:12]


def default_dataset(
    cache_dir: str | os.PathLike | None = None,
    *,
    scenes_per_class: int = DEFAULT_SCENES_PER_CLASS,
    seed: int = DEFAULT_SEED,
) -> Path:
    """Path of the embedded default dataset, generating and preparing it on first use.

    The synthetic set (``c3po.synth``, with clean skeletons) is generated into a temporary folder
    inside the cache, prepared, and the folder renamed into place in one step, so an interrupted
    or concurrent first use never leaves a partial cache. The key holds the package version, a
    hash of the pipeline's source (:func:`pipeline_fingerprint`) and the generator parameters;
    the raw files are not kept.
    """
    root = cache_root(cache_dir)
    key = f"synth-v{__version__}-{pipeline_fingerprint()}-n{scenes_per_class}-s{seed}-clean"
    final = root / key
    data = final / "data.npz"
    if data.is_file():
        return data
    try:
        from c3po.synth import generate_dataset
    except ModuleNotFoundError as exc:
        raise C3POError("the synthetic generator c3po.synth is not part of this build") from exc
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=root))
    try:
        generate_dataset(tmp / "raw", scenes_per_class=scenes_per_class, seed=seed, clean=True)
        prepare(tmp / "raw", tmp / "data.npz", seed=seed)
        shutil.rmtree(tmp / "raw")
        if final.exists() and not data.is_file():  # a damaged cache entry: replace it
            shutil.rmtree(final, ignore_errors=True)
        try:
            os.rename(tmp, final)
        except OSError:
            if not data.is_file():  # neither we nor a concurrent builder succeeded
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return data
