"""The ``--json`` line: strict JSON, floats rounded to 6 significant digits."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from c3po.commands.output import emit_json, jsonable, note


def test_floats_are_rounded_to_six_significant_digits(capsys):
    emit_json(
        {
            "sigma": 0.1 + 0.2 - 0.2,  # 0.10000000000000003
            "rate": 387540.123456,
            "tiny": 1.234567890e-9,
            "f32": np.float32(0.1),  # 0.10000000149011612 as a double
            "tensor": torch.tensor([1 / 3, 2 / 3]),
            "array": np.array([[0.5, 1e-3 + 1e-12]]),
            "flag": True,
            "count": 3511,
            "path": Path("runs/nao"),
            "nested": [{"x": 2 / 3}, (1.0, float("nan"), float("inf"))],
        }
    )
    line = capsys.readouterr().out
    assert line.count("\n") == 1
    assert "0.10000000000000003" not in line and "0.100000001" not in line
    out = json.loads(line)
    assert out["sigma"] == 0.1 and out["f32"] == 0.1
    assert out["rate"] == 387540.0 and out["tiny"] == 1.23457e-9
    assert out["tensor"] == [0.333333, 0.666667] and out["array"] == [[0.5, 0.001]]
    assert out["flag"] is True and out["count"] == 3511 and out["path"] == "runs/nao"
    assert out["nested"] == [{"x": 0.666667}, [1.0, None, None]]
    assert list(out) == sorted(out)


def test_jsonable_keeps_types_and_rejects_the_unknown():
    assert jsonable({"a": [1, "b", None, False]}) == {"a": [1, "b", None, False]}
    assert jsonable(0.123456789, digits=3) == 0.123
    with pytest.raises(TypeError, match="not JSON serialisable: object"):
        jsonable(object())


def test_note_is_one_line_on_stderr(capsys):
    note("--frames 5000: the test split has\n 3,511 frames")
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == "note: --frames 5000: the test split has 3,511 frames\n"
