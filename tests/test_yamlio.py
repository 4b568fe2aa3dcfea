"""The one YAML reader: content, and one-line errors naming the file and line."""

from __future__ import annotations

from pathlib import Path

import pytest

from c3po.utils.errors import InputFileError
from c3po.utils.yamlio import read_yaml


def test_reads_content_and_an_empty_file(tmp_path: Path) -> None:
    good = tmp_path / "good.yaml"
    good.write_text("a: 1\nb: [x, y]\n")
    assert read_yaml(good) == {"a": 1, "b": ["x", "y"]}
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert read_yaml(empty) is None


def test_syntax_error_names_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: 1\nb: [1, 2\nc: 3\n")
    with pytest.raises(InputFileError) as info:
        read_yaml(bad)
    message = str(info.value)
    assert message.startswith(f"{bad}:") and "invalid YAML" in message and "\n" not in message
    assert info.value.line in (2, 3, 4) and info.value.path == bad
    with pytest.raises(InputFileError, match=r"^robots/x.yaml:\d+: invalid YAML"):
        read_yaml(bad, shown="robots/x.yaml")


def test_unreadable_and_binary_files(tmp_path: Path) -> None:
    with pytest.raises(InputFileError, match=r"missing.yaml: cannot read"):
        read_yaml(tmp_path / "missing.yaml")
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"a: \xff\xfe\n")
    with pytest.raises(InputFileError, match=r"binary.yaml: not a text file"):
        read_yaml(binary)
