import os
import stat

import pytest

from c3po.utils.atomic import atomic_path, write_text


def test_write_replaces_whole_file_with_normal_permissions(tmp_path):
    target = tmp_path / "sub" / "out.txt"
    write_text(target, "first\n")
    write_text(target, "second\n")
    assert target.read_text() == "second\n"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask
    assert [p.name for p in target.parent.iterdir()] == ["out.txt"]


def test_failed_write_keeps_the_previous_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "model.pt"
    write_text(target, "good")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        assert tmp.suffix == ".pt" and tmp.parent == tmp_path
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "good"
    assert [p.name for p in tmp_path.iterdir()] == ["model.pt"]


def test_unusable_targets_are_user_errors(tmp_path):
    from c3po.utils.errors import C3POError

    (tmp_path / "dir").mkdir()
    with pytest.raises(C3POError, match="is a folder"):
        write_text(tmp_path / "dir", "x")
    assert (tmp_path / "dir").is_dir()
    (tmp_path / "file").write_text("keep me")
    with pytest.raises(C3POError, match="cannot write here"):
        write_text(tmp_path / "file" / "out.txt", "x")
    assert (tmp_path / "file").read_text() == "keep me"
