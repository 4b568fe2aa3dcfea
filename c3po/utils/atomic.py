"""Atomic file output: a file is either written whole or left as it was.

Every output of c3po (datasets, checkpoints, run records, images, robot files) goes through
:func:`atomic_path`: the content is written to a temporary file in the target's folder, which is
renamed onto the target only when writing succeeded. An interrupted or failed write never leaves
a half-written file and never destroys the previous one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from c3po.utils.errors import C3POError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()  # what open() would give a new file


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, fsync: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` for the block to write; on success it replaces
    ``path``, on any error it is removed. It keeps the target's suffix, so libraries that choose
    the format from the file name (imageio, matplotlib) work on it. ``fsync`` flushes the data to
    disk before the rename (checkpoints)."""
    path = Path(path)
    if path.is_dir():
        raise C3POError(f"{path}: is a folder, expected a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=path.suffix or ".tmp", dir=path.parent
        )
    except OSError as exc:
        where = exc.filename or path.parent
        raise C3POError(f"{path}: cannot write here ({where}: {exc.strerror})") from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, _FILE_MODE)
        if fsync:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (``\\n`` line ends on every platform)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding=encoding, newline="\n") as fh:
            fh.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
