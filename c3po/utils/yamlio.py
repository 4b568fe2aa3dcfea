"""One reader for every YAML file c3po takes (robot folders, recipes, run records).

A syntax error, an unreadable file or a binary file is a one-line
:class:`~c3po.utils.errors.InputFileError` naming the file and, for a syntax error, the 1-based line,
e.g. ``robots/toy/robot.yaml:7: invalid YAML: mapping values are not allowed here``.
"""

from __future__ import annotations

import os
from typing import Any

from c3po.utils.errors import InputFileError


def read_yaml(path: str | os.PathLike, shown: object | None = None) -> Any:
    """The parsed content of the YAML file ``path`` (``None`` for an empty file).

    ``shown`` is how the file is named in error messages (default: ``path`` as given), e.g. a
    path relative to the working directory.
    """
    import yaml

    where = path if shown is None else shown
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except UnicodeDecodeError as exc:
        raise InputFileError(where, f"not a text file (byte {exc.start} is not UTF-8)") from None
    except OSError as exc:
        raise InputFileError(where, f"cannot read: {exc.strerror or exc}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = " ".join(str(getattr(exc, "problem", None) or "invalid YAML").split())
        raise InputFileError(where, f"invalid YAML: {problem}", line=line) from None
