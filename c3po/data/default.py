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
