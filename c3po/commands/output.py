"""What every ``c3po`` command prints besides its own report: the ``--json`` line and notes.

The command-line contract (docs in README.md, "A tour of the command line"): a subcommand that
reports figures accepts ``--json`` and then prints exactly one JSON object as the last line of
stdout. Notes (a request that was capped, a method left out) go to stderr, one line each, so
they never mix with the report or the JSON line. This module sits below :mod:`c3po.cli`, so a
command module never imports the CLI module that imports it.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

#: Significant digits of the floats in a ``--json`` line: measurement noise such as
#: ``0.10000000000000003`` or float32 round-off goes, every figure keeps ample precision.
JSON_DIGITS = 6


def emit_json(obj: Any, digits: int = JSON_DIGITS) -> None:
    """Print ``obj`` as the single-line JSON object that ends a ``--json`` command's stdout.

    Floats are rounded to ``digits`` significant digits (:func:`jsonable`). A figure that is
    undefined (NaN, e.g. the smoothness of fewer than three frames) or infinite is written as
    ``null``: bare ``NaN`` is not JSON, and strict parsers reject it.
    """
    print(json.dumps(jsonable(obj, digits), sort_keys=True, allow_nan=False))


def jsonable(value: Any, digits: int = JSON_DIGITS) -> Any:
    """``value`` as plain JSON types: floats rounded to ``digits`` significant digits, NaN and
    infinities as None, arrays and tensors as lists, paths as strings."""
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        return float(f"{value:.{digits}g}") if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): jsonable(v, digits) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, digits) for v in value]
    if hasattr(value, "__fspath__"):
        return str(value)
    if hasattr(value, "tolist"):  # numpy arrays and scalars, torch tensors
        return jsonable(value.tolist(), digits)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def note(message: str) -> None:
    """Print ``note: message`` as one line on stderr (information, not an error)."""
    print(f"note: {' '.join(message.split())}", file=sys.stderr)
