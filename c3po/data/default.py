"""The default dataset: the embedded synthetic set, generated and prepared once, then cached.

:func:`default_dataset` is what every stage uses when no ``--data`` / recipe ``data`` is given.
The cache lives in ``$C3PO_CACHE`` (default ``~/.cache/c3po``), keyed by the package version, a
hash of the pipeline's source (:func:`pipeline_fingerprint`) and the generator parameters.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

from c3po import __version__
from c3po.data.prepare import prepare
from c3po.data.synth import generate_dataset

DEFAULT_SCENES_PER_CLASS = 120
DEFAULT_SEED = 0


def cache_root(cache_dir: str | os.PathLike | None = None) -> Path:
    """``cache_dir``, else ``$C3PO_CACHE``, else ``~/.cache/c3po``."""
    if cache_dir is not None:
        return Path(cache_dir)
    env = os.environ.get("C3PO_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "c3po"


# Modules whose code decides the content of the default dataset (generator, reader, refinement,
# alignment, preparation, this file); their source is hashed into the cache key.
_PIPELINE_MODULES = (
    "c3po.data.synth", "c3po.data.ntu", "c3po.data.refine", "c3po.data.align",
    "c3po.data.skeleton", "c3po.data.prepare", "c3po.data.prepared",
)  # fmt: skip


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


def default_dataset_key(
    *, scenes_per_class: int = DEFAULT_SCENES_PER_CLASS, seed: int = DEFAULT_SEED
) -> str:
    """The default dataset's identity (its cache folder's name): package version, pipeline
    source hash and generator parameters. Runs record it, so a checkpoint trained on another
    version of the default data is not taken for a finished phase."""
    return f"synth-v{__version__}-{pipeline_fingerprint()}-n{scenes_per_class}-s{seed}-clean"


def default_dataset(
    cache_dir: str | os.PathLike | None = None,
    *,
    scenes_per_class: int = DEFAULT_SCENES_PER_CLASS,
    seed: int = DEFAULT_SEED,
) -> Path:
    """Path of the embedded default dataset, generating and preparing it on first use.

    The synthetic set (:mod:`c3po.data.synth`, with clean skeletons) is generated into a temporary folder
    inside the cache, prepared, and the folder renamed into place in one step, so an interrupted
    or concurrent first use never leaves a partial cache. The key holds the package version, a
    hash of the pipeline's source (:func:`pipeline_fingerprint`) and the generator parameters;
    the raw files are not kept. Generating prints one line to stderr (it takes a while).
    """
    root = cache_root(cache_dir)
    key = default_dataset_key(scenes_per_class=scenes_per_class, seed=seed)
    final = root / key
    data = final / "data.npz"
    if data.is_file():
        return data
    print(
        f"c3po: generating the default synthetic dataset (first use; cached in {final})",
        file=sys.stderr,
        flush=True,
    )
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


# --------------------------------------------------------------------------------------------
# Named datasets: the synthetic set with real motion (docs/data.md, "The default training mix")

#: The name of the default robot recipes' training data: the embedded synthetic set, HDM05's
#: nine training classes of four actors through the virtual Kinect, and the same clean.
MIX = "synthetic+hdm05"
#: The same with the arm-workspace source (:mod:`c3po.data.workspace`) through the virtual
#: Kinect (one camera) and clean.
WORKSPACE_MIX = "synthetic+hdm05+workspace"
#: HDM05's classes in the training mix; its other two (arm rotations, basketball throws) are the
#: held-out categories no training split contains.
HDM05_TRAINING_CLASSES: tuple[str, ...] = (
    "depositFloorR", "elbowToKnee1RepsLelbowStart", "grabHighR", "hopBothLegs1hops",
    "jogLeftCircle4StepsRstart", "kickLFront1Reps", "lieDownFloor", "sneak2StepsLStart",
    "squat1Reps",
)  # fmt: skip
HDM05_HELD_OUT_CLASSES: tuple[str, ...] = ("rotateArmsBothBackward1Reps", "throwBasketball")
#: The actor whose clips are the test split (the held-out subject).
HDM05_TEST_ACTOR = "tr"
#: Hops and jogs move the whole body 8-10 cm a frame: above the refinement's 8 cm noise score,
#: made for a shaking Kinect skeleton, not for a person in flight.
HDM05_NOISE_CM = 12.0
#: The arm-workspace source (:mod:`c3po.data.workspace`): its clips and the performers
#: held out as its test split.
WORKSPACE_CLIPS = 120
WORKSPACE_TEST_SUBJECTS: tuple[str, ...] = ("p36", "p37", "p38", "p39")
#: How often each source's training split appears in the mix: synthetic, HDM05 kinect, HDM05
#: clean (and in :data:`WORKSPACE_MIX`, then workspace kinect, workspace clean).
MIX_REPEAT: tuple[int, ...] = (1, 1, 6)
WORKSPACE_REPEAT: tuple[int, ...] = (1, 1)
#: The same with the shipped CMU subjects set (``cmu_subjects``: six more people's everyday
#: motion, dance and basketball, c3po/data/mocap/README.md) through the virtual Kinect and clean.
CMU_MIX = "synthetic+hdm05+cmu"
CMU_SET = "cmu_subjects"
#: CMU subject 03 (two clips of walking) is the CMU part's test split.
CMU_TEST_SUBJECTS: tuple[str, ...] = ("03",)
#: How often the CMU part's training split appears: kinect, clean.
CMU_REPEAT: tuple[int, ...] = (1, 2)
_MIX_MODULES = ("c3po.data.virtual_kinect", "c3po.data.mocap_set", "c3po.data.labels",
                "c3po.data.merge", "c3po.data.recording", "c3po.data.workspace")  # fmt: skip
MIXES: tuple[str, ...] = (MIX, WORKSPACE_MIX, CMU_MIX)


def _check_mix(name: str) -> str:
    if name not in MIXES:
        raise ValueError(f"no built dataset {name!r} (the built ones: {', '.join(MIXES)})")
    return name


def mix_dataset_key(name: str = MIX) -> str:
    """A training mix's identity (its cache folder): the default set's key, the source of the
    modules that film, label, generate and merge it, the shipped HDM05 set and the mix's
    parameters."""
    import importlib

    from c3po.data.mocap_set import resolve_set

    digest = hashlib.sha256(default_dataset_key().encode())
    for module in _MIX_MODULES:
        digest.update(Path(importlib.import_module(module).__file__).read_bytes())
    digest.update(resolve_set("hdm05").read_bytes())
    digest.update(repr((HDM05_TRAINING_CLASSES, HDM05_TEST_ACTOR, HDM05_NOISE_CM,
                        MIX_REPEAT)).encode())  # fmt: skip
    if _check_mix(name) == WORKSPACE_MIX:
        digest.update(repr((WORKSPACE_CLIPS, WORKSPACE_TEST_SUBJECTS, WORKSPACE_REPEAT)).encode())
        return f"mix-hdm05-workspace-v{__version__}-{digest.hexdigest()[:12]}"
    if name == CMU_MIX:
        digest.update(resolve_set(CMU_SET).read_bytes())
        digest.update(repr((CMU_TEST_SUBJECTS, CMU_REPEAT)).encode())
        return f"mix-hdm05-cmu-v{__version__}-{digest.hexdigest()[:12]}"
    return f"mix-hdm05-v{__version__}-{digest.hexdigest()[:12]}"


def _both_views(
    tmp: Path,
    part: str,
    source: str | os.PathLike,
    cameras: tuple[int, ...] | None = None,
    **prepare_kwargs: object,
) -> list[Path]:
    """A mocap set as two prepared files in ``tmp``: ``<part>_kinect.npz`` (filmed by the
    virtual Kinect, ``cameras`` or all three, into ``<part>_filmed/``) and ``<part>_clean.npz``
    (its own joints), both split by subject with the same ``prepare`` options."""
    from c3po.data.virtual_kinect import CAMERAS, write_kinect_folder

    filmed = tmp / f"{part}_filmed"
    write_kinect_folder(source, filmed, cameras=cameras or CAMERAS)
    out = []
    for view, raw in (("kinect", filmed), ("clean", source)):
        out.append(tmp / f"{part}_{view}.npz")
        prepare(raw, out[-1], split="subject", **prepare_kwargs)
    return out


def mix_dataset(cache_dir: str | os.PathLike | None = None, name: str = MIX) -> Path:
    """Path of a training mix (:data:`MIX`, :data:`WORKSPACE_MIX`, :data:`CMU_MIX`), built on
    first use (a minute or two) and cached as the default set is: the shipped HDM05 set filmed
    by the virtual Kinect and as it is, both prepared with actor ``tr`` held out (and the
    workspace source, filmed by one camera and as it is, four performers held out; or the CMU
    subjects set, filmed and as it is, subject 03 held out), merged with the synthetic set."""
    from c3po.data.merge import merge_prepared

    root = cache_root(cache_dir)
    key = mix_dataset_key(name)
    final = root / key
    data = final / "data.npz"
    if data.is_file():
        return data
    print(f"c3po: building the training mix {name} (first use; cached in {final})",
          file=sys.stderr, flush=True)  # fmt: skip
    synthetic = default_dataset(cache_dir)
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=root))
    try:
        parts = [synthetic]
        parts += _both_views(tmp, "hdm05", "hdm05", classes=list(HDM05_TRAINING_CLASSES),
                             test_subjects=[HDM05_TEST_ACTOR],
                             noise_threshold=HDM05_NOISE_CM)  # fmt: skip
        repeat = list(MIX_REPEAT)
        if name == WORKSPACE_MIX:
            from c3po.data.workspace import write_workspace_set

            write_workspace_set(tmp / "workspace.npz", WORKSPACE_CLIPS)
            parts += _both_views(tmp, "workspace", tmp / "workspace.npz", cameras=(1,),
                                 test_subjects=list(WORKSPACE_TEST_SUBJECTS))  # fmt: skip
            repeat += list(WORKSPACE_REPEAT)
        if name == CMU_MIX:
            parts += _both_views(tmp, "cmu", CMU_SET, classes="all",
                                 test_subjects=list(CMU_TEST_SUBJECTS),
                                 noise_threshold=HDM05_NOISE_CM)  # fmt: skip
            repeat += list(CMU_REPEAT)
        merge_prepared(parts, tmp / "data.npz", repeat=repeat)
        for folder in tmp.glob("*_filmed"):
            shutil.rmtree(folder, ignore_errors=True)
        if final.exists() and not data.is_file():
            shutil.rmtree(final, ignore_errors=True)
        try:
            os.rename(tmp, final)
        except OSError:
            if not data.is_file():
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return data


def _is_default(data: str | os.PathLike | None) -> bool:
    """True for the names of the embedded synthetic set: None, ``""``, ``default``."""
    return data is None or str(data) in ("", "default")


def is_named_dataset(data: str | os.PathLike | None) -> bool:
    """True for ``None`` (the synthetic set) and the names of the built datasets (:data:`MIXES`)."""
    return _is_default(data) or str(data) in MIXES


def dataset_path(data: str | os.PathLike | None) -> Path:
    """The prepared file of a recipe's ``data`` / a ``--data``: None (or ``default``) is the
    embedded synthetic set, :data:`MIX` the training mix, :data:`WORKSPACE_MIX` and
    :data:`CMU_MIX` the mix with the workspace source or the CMU subjects (each built on first
    use), anything else a path."""
    if _is_default(data):
        return default_dataset()
    if str(data) in MIXES:
        return mix_dataset(name=str(data))
    return Path(data)


def dataset_key(data: str | os.PathLike | None) -> str:
    """What a run records of its data: the built sets' keys, or the path as given."""
    if _is_default(data):
        return default_dataset_key()
    return mix_dataset_key(str(data)) if str(data) in MIXES else str(data)
