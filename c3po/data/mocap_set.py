"""A motion-capture set: clean joint positions of many clips at 30 Hz in one compact file.

``c3po data import SRC --out SET.npz`` reads every mocap recording under ``SRC`` (``.bvh``,
``.amc`` with its ``.asf``, or any file ``c3po retarget`` takes), maps it to the pipeline's 25
Kinect joints in camera space (:mod:`c3po.data.kinect_map`), resamples it to 30 Hz, labels it
(:mod:`c3po.data.labels`) and stores it here. ``c3po data prepare --raw SET.npz`` and
``c3po data kinect SET.npz`` read it back. A user with the full CMU or HDM05 download builds the
larger set with the same command.

==================  ============================================================================
``joints``          int16 ``[N, 25, 3]``: every clip's frames one after the other, millimetres
``clip_start``      int64 ``[C + 1]``: clip ``c`` holds rows ``clip_start[c]:clip_start[c + 1]``
``clips``           str ``[C]``: the clips' names (file names without suffix; paths under
                    ``SRC`` where two files share a name)
``classes``         str ``[C]``: each clip's class (motion category)
``subjects``        str ``[C]``: each clip's subject ('' unknown)
``meta``            JSON: fps, sources (name, licence, attribution), the import settings
==================  ============================================================================

Millimetres in int16 keep a clip within 32 m of the camera and lose nothing a skeleton tracker
or the reward can tell apart (the reward compares unit arm directions); compressed, the file
takes about 6 bytes a joint a frame.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from c3po.data.skeleton import FPS, NUM_JOINTS
from c3po.utils.atomic import atomic_path
from c3po.utils.errors import C3POError, InputFileError

FORMAT = "c3po-mocap-set/1"
#: The sets shipped with c3po (c3po/data/mocap/README.md: sources, licences, the commands that
#: built them), found by name wherever a set is taken (``--raw hdm05``).
SHIPPED_DIR = Path(__file__).with_name("mocap")
_REQUIRED = ("joints", "clip_start", "clips", "classes", "subjects", "meta")
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


@dataclass
class Clip:
    """One clip of a set: clean camera-space joints float64 ``[T, 25, 3]`` (metres, 30 Hz)."""

    name: str
    cls: str
    subject: str
    joints: np.ndarray


@dataclass
class MocapSet:
    """The clips of a set and its metadata (``meta``: fps, sources, settings)."""

    clips: list[Clip]
    meta: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None

    def __len__(self) -> int:
        return len(self.clips)

    def __iter__(self) -> Iterator[Clip]:
        return iter(self.clips)

    @property
    def frames(self) -> int:
        return sum(len(c.joints) for c in self.clips)


def shipped_sets() -> list[str]:
    """The names of the shipped sets (``cmu_dance``, ``cmu_subjects``, ``hdm05``)."""
    return sorted(p.stem for p in SHIPPED_DIR.glob("*.npz"))


def resolve_set(name: str | os.PathLike) -> Path:
    """``name`` as a path, or the shipped set of that name when no such file exists."""
    path = Path(name)
    if not path.exists() and path.suffix == "" and path.name in shipped_sets():
        return SHIPPED_DIR / f"{path.name}.npz"
    return path


def is_mocap_set(path: str | os.PathLike) -> bool:
    """True for a ``.npz`` file that holds a mocap set (not a prepared dataset)."""
    path = Path(path)
    if path.suffix != ".npz" or not zipfile.is_zipfile(path):
        return False
    with zipfile.ZipFile(path) as zf:
        return "clip_start.npy" in zf.namelist()


def save_mocap_set(path: str | os.PathLike, clips: list[Clip], meta: dict[str, Any]) -> None:
    """Write ``clips`` as a compressed set, atomically and byte-identical for equal input."""
    if not clips:
        raise C3POError(f"{path}: no clip to write")
    joints = np.concatenate([c.joints for c in clips])
    mm = np.round(joints * 1000.0)
    if np.abs(mm).max() > np.iinfo(np.int16).max:
        raise C3POError(f"{path}: a joint lies more than 32 m from the camera")
    starts = np.cumsum([0] + [len(c.joints) for c in clips]).astype(np.int64)
    arrays = {
        "joints": mm.astype(np.int16),
        "clip_start": starts,
        "clips": np.array([c.name for c in clips]),
        "classes": np.array([c.cls for c in clips]),
        "subjects": np.array([c.subject for c in clips]),
        "meta": np.array(json.dumps({"format": FORMAT, "fps": FPS, **meta}, sort_keys=True)),
    }
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)


def load_mocap_set(path: str | os.PathLike) -> MocapSet:
    """Read a set written by :func:`save_mocap_set`; a damaged file is a one-line error."""
    from c3po.data.prepared import read_archive

    path = Path(path)
    arrays = read_archive(path, "mocap set", _REQUIRED)
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError:
        raise InputFileError(path, "key 'meta' is not valid JSON") from None
    if meta.get("format") != FORMAT:
        raise InputFileError(
            path, f"key 'meta': format {meta.get('format')!r}, expected {FORMAT!r}"
        )
    joints, starts = arrays["joints"], arrays["clip_start"]
    names, classes, subjects = arrays["clips"], arrays["classes"], arrays["subjects"]
    if joints.ndim != 3 or joints.shape[1:] != (NUM_JOINTS, 3):
        raise InputFileError(path, f"key 'joints' has shape {joints.shape}, expected (N, 25, 3)")
    c = len(names)
    if len(starts) != c + 1 or len(classes) != c or len(subjects) != c:
        raise InputFileError(
            path, "keys 'clip_start', 'clips', 'classes', 'subjects' disagree in length"
        )
    if starts[0] != 0 or starts[-1] != len(joints) or (np.diff(starts) < 1).any():
        raise InputFileError(path, "key 'clip_start' does not cut 'joints' into clips")
    metres = joints.astype(np.float64) / 1000.0
    clips = [
        Clip(str(names[k]), str(classes[k]), str(subjects[k]), metres[starts[k] : starts[k + 1]])
        for k in range(c)
    ]
    return MocapSet(clips, meta, path)


def import_mocap(
    src: str | os.PathLike,
    out: str | os.PathLike,
    *,
    subject_regex: str | None = None,
    classes: list[str] | None = None,
    max_seconds: float | None = None,
    units: str | None = None,
    joint_map: str | os.PathLike | None = None,
    licence: str = "",
    attribution: str = "",
    progress: bool = False,
) -> MocapSet:
    """Read every recording under ``src`` (a folder, searched recursively, or one file) into the
    set ``out`` (module docstring); returns what was written.

    The clips are those of :func:`read_clips` (same arguments). ``licence`` and ``attribution``
    are stored in the set's metadata, where derived data must carry them.
    """
    clips = read_clips(src, subject_regex=subject_regex, classes=classes,
                       max_seconds=max_seconds, units=units, joint_map=joint_map,
                       progress=progress)  # fmt: skip
    meta = {
        "licence": licence,
        "attribution": attribution,
        "settings": {"max_seconds": max_seconds, "units": units,
                     "joint_map": None if joint_map is None else str(joint_map),
                     "subject_regex": subject_regex,
                     "classes": sorted(set(classes)) if classes else None},
        "source_files": len(clips),
    }  # fmt: skip
    save_mocap_set(out, clips, meta)
    return MocapSet(clips, meta, Path(out))


def read_clips(
    src: str | os.PathLike,
    *,
    subject_regex: str | None = None,
    classes: list[str] | None = None,
    max_seconds: float | None = None,
    units: str | None = None,
    joint_map: str | os.PathLike | None = None,
    progress: bool = False,
) -> list[Clip]:
    """The clips of every recording under ``src`` (a folder, searched recursively, or one
    file), read and labelled as ``c3po data import`` stores them, in file order.

    Labels come from :mod:`c3po.data.labels` (a ``labels.csv``, HDM05 and NTU names, folders);
    ``classes`` keeps only those; ``max_seconds`` keeps the first so many seconds of a longer
    clip (a compact set). A file that cannot be read is a one-line error: an import is the
    set's definition, so nothing is skipped silently.
    """
    from c3po.data.labels import Labeller
    from c3po.data.recording import INPUT_SUFFIXES, read_recording

    src = Path(src)
    if not src.exists():
        raise C3POError(f"{src}: no such file or folder")
    if max_seconds is not None and not max_seconds > 0:
        raise C3POError(f"--max-seconds: must be positive, got {max_seconds}")
    root = src if src.is_dir() else src.parent
    paths = [src] if src.is_file() else recordings_under(src, INPUT_SUFFIXES)
    if not paths:
        raise C3POError(f"{src}: no recording ({', '.join(INPUT_SUFFIXES)}) in it")
    labeller = Labeller(root, subject_regex)
    wanted = set(classes) if classes else None
    clips: list[Clip] = []
    names = clip_names(paths, root)
    items = paths
    if progress:
        from c3po.utils.progress import progress as bar

        items = bar(paths, desc="import", unit="file", leave=False)
    for path, name in zip(items, names, strict=True):
        label = labeller(path)
        if wanted is not None and label.cls not in wanted:
            continue
        recording = read_recording(path, units=units, joint_map=joint_map)
        joints = recording.joints
        if max_seconds is not None:
            joints = joints[: int(round(max_seconds * FPS))]
        clips.append(Clip(name, label.cls, label.subject or "", joints))
    if wanted is not None and not clips:
        raise C3POError(f"--classes: no recording of {', '.join(sorted(wanted))} in {src}")
    return clips


def clip_names(paths: list[Path], root: Path) -> list[str]:
    """The names of recordings: the file name without suffix, or where two share it, the path
    under ``root`` (with the suffix where two differ only in it)."""
    from collections import Counter

    stems = Counter(p.stem for p in paths)
    keys = Counter(p.relative_to(root).with_suffix("").as_posix() for p in paths)
    names = []
    for p in paths:
        key = p.relative_to(root).with_suffix("").as_posix()
        names.append(p.stem if stems[p.stem] == 1 else key if keys[key] == 1
                     else p.relative_to(root).as_posix())  # fmt: skip
    return names


def recordings_under(folder: Path, suffixes: tuple[str, ...]) -> list[Path]:
    """The recordings under ``folder`` (recursively, sorted): files with one of ``suffixes``
    (any case), leaving out ``clean/`` folders (clean truth beside ``.skeleton`` files) and
    sidecars (``labels.csv``, the synthetic set's manifest)."""
    from c3po.data.labels import LABELS_FILE

    sidecars = {LABELS_FILE, "synth_manifest.json"}
    return sorted(
        p
        for p in folder.rglob("*")
        if p.is_file()
        and p.suffix.lower() in suffixes
        and p.name not in sidecars
        and "clean" not in p.relative_to(folder).parts[:-1]
    )
