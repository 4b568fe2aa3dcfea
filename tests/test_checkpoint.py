import pickle

import pytest
import torch

from c3po.policies.checkpoint import load_checkpoint, package_versions, save_checkpoint
from c3po.policies.networks import robot_vae, vae_from_state
from c3po.utils.errors import C3POError, InputFileError

NAO_JOINTS = ["HeadYaw", "HeadPitch", "LShoulderPitch"]


def _save(path, **kw):
    vae = robot_vae(3)
    args = dict(
        kind="phase1",
        robot="nao",
        joint_names=NAO_JOINTS,
        recipe={"name": "nao", "seed": 3, "data": None, "phases": [1]},
        state={"robot_vae": {"spec": vae.spec.to_dict(), "state_dict": vae.state_dict()}},
        extra={"summary": {"robot_err_deg": 1.5}},
    )
    args.update(kw)
    save_checkpoint(path, **args)
    return vae


def test_round_trip(tmp_path):
    path = tmp_path / "sub" / "phase1.pt"
    vae = _save(path)
    ckpt = load_checkpoint(path, kind="phase1", robot="nao", joint_names=NAO_JOINTS)
    assert ckpt.robot == "nao" and ckpt.joint_names == NAO_JOINTS and ckpt.kind == "phase1"
    assert ckpt.recipe["seed"] == 3 and ckpt.recipe["data"] is None
    assert ckpt.extra["summary"]["robot_err_deg"] == 1.5
    assert ckpt.versions["torch"] == package_versions()["torch"]
    twin = vae_from_state(**{k: ckpt.state["robot_vae"][k] for k in ("spec", "state_dict")})
    x = torch.randn(4, 3)
    assert torch.equal(twin.reconstruct(x), vae.reconstruct(x))
    assert [p.name for p in path.parent.iterdir()] == ["phase1.pt"]  # no temp file left


def test_other_robot_fails_with_one_line(tmp_path):
    path = tmp_path / "phase1.pt"
    _save(path)
    with pytest.raises(C3POError) as err:
        load_checkpoint(path, robot="baxter")
    msg = str(err.value)
    assert "nao" in msg and "baxter" in msg and "\n" not in msg


def test_joint_order_mismatch_fails(tmp_path):
    path = tmp_path / "phase1.pt"
    _save(path)
    with pytest.raises(C3POError, match="joint order"):
        load_checkpoint(path, robot="nao", joint_names=list(reversed(NAO_JOINTS)))


def test_wrong_kind_fails(tmp_path):
    path = tmp_path / "phase1.pt"
    _save(path)
    with pytest.raises(InputFileError, match="phase2"):
        load_checkpoint(path, kind="phase2")


def test_truncated_file_gives_clear_error(tmp_path):
    path = tmp_path / "phase1.pt"
    _save(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputFileError) as err:
        load_checkpoint(path)
    msg = str(err.value)
    assert str(path) in msg and "truncated" in msg and "\n" not in msg


def test_missing_and_foreign_files(tmp_path):
    with pytest.raises(InputFileError, match="no such"):
        load_checkpoint(tmp_path / "nothing.pt")
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(2)}, other)
    with pytest.raises(InputFileError, match="not a c3po checkpoint"):
        load_checkpoint(other)
    torch.save({"format": "c3po-checkpoint", "format_version": 1, "kind": "phase1"}, other)
    with pytest.raises(InputFileError, match="other.pt: checkpoint lacks the field 'robot'"):
        load_checkpoint(other)


def test_failed_save_keeps_previous_file(tmp_path):
    path = tmp_path / "phase1.pt"
    _save(path, extra={"summary": {"robot_err_deg": 2.0}})
    before = path.read_bytes()
    with pytest.raises((pickle.PicklingError, AttributeError)):
        _save(path, state={"bad": lambda: None})  # not picklable: the write fails midway
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["phase1.pt"]
    assert load_checkpoint(path).extra["summary"]["robot_err_deg"] == 2.0
