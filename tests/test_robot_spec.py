"""Validation of robot folders: one-line errors naming the file and the field."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
import torch

from c3po.robots import list_robots, load_robot
from c3po.robots.spec import parse_motions_yaml, parse_robot_yaml
from c3po.utils.errors import C3POError, InputFileError


def _copy(toy_robot_dir: Path, tmp_path: Path) -> Path:
    folder = tmp_path / "toy"
    shutil.copytree(toy_robot_dir, folder)
    return folder


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new))


def _error(folder: Path) -> str:
    with pytest.raises(InputFileError) as info:
        load_robot(folder)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_toy_loads_with_limits_groups_and_rest(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    assert robot.name == "toy" and robot.n == 11
    assert robot.joint_names[:3] == ["HeadYaw", "LShoulderPitch", "LShoulderRoll"]
    assert robot.limits.dtype == torch.float32 and robot.limits.shape == (11, 2)
    # MJCF range, and the narrowed range of RElbowYaw from robot.yaml
    assert robot.limits[4].tolist() == pytest.approx([-1.5, -0.03])
    assert robot.limits[8].tolist() == pytest.approx([-1.8, 1.8])
    assert robot.groups == {"head": [0], "arm": [1, 2, 3, 4, 6, 7, 8, 9], "hand": [5, 10]}
    assert robot.velocity_limits.tolist() == [10.0] * 11
    # rest from motions.yaml in degrees; omitted joints at 0, clamped into the limits
    assert robot.rest[1].item() == pytest.approx(80 * torch.pi / 180, abs=1e-6)
    assert robot.rest[4].item() == pytest.approx(-0.03)
    assert robot.qpos_index == list(range(11))


def test_packaged_robots_load() -> None:
    names = list_robots()
    assert "nao" in names
    nao = load_robot("nao")
    assert nao.n == 14 and nao.joint_names[0] == "HeadYaw"
    assert nao.limits[0, 1].item() == pytest.approx(2.0857, abs=1e-4)


def test_unknown_robot_names_the_available_ones() -> None:
    with pytest.raises(C3POError, match=r"unknown robot 'nao2' \(available: .*nao"):
        load_robot("nao2")


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("{name: LElbowRoll, group: arm}", "{name: LElbo, group: arm}",
         r"robot\.yaml: joints\[4\]\.name: unknown joint 'LElbo' \(not in toy\.xml\)"),
        ("{name: LHand, group: hand}", "{name: LHand, group: finger}",
         r"joints\[5\]\.group: unknown group 'finger'"),
        ("limits: [-1.8, 1.8]", "limits: [1.8, -1.8]", r"joints\[8\]\.limits: inverted limits"),
        ("limits: [-1.8, 1.8]", "limits: [-2.5, 1.8]",
         r"joints\[8\]\.limits: \[-2\.5, 1\.8\] outside the MJCF range"),
        ("RW: r_wrist}", "}", r"keypoints: expected 6 entries LS, LE, LW, RS, RE, RW"),
        ("RW: r_wrist}", "RW: r_wristx}", r"keypoints\.RW: unknown site or body 'r_wristx'"),
        ("torso: torso", "torso: chest", r"torso: unknown body 'chest'"),
        ("model: toy.xml", "model: missing.xml", r"model: file not found: missing\.xml"),
        ("servo: {velocity_limit: 10.0}", "servo: {velocity_limit: -1}",
         r"servo\.velocity_limit: must be > 0"),
        ("servo: {velocity_limit: 10.0}", "servo: {kp: 3}", r"servo\.kp: unknown field"),
        ("kind: shared_uniform", "kind: gaussian", r"reset_noise\.kind: unknown kind 'gaussian'"),
        ("  - {name: RHand, group: hand}\n", "  - {name: RHand, group: hand}\n  - {name: RHand}\n",
         r"joints\[11\]\.name: duplicate joint 'RHand'"),
    ],
)  # fmt: skip
def test_robot_yaml_errors_name_the_field(
    toy_robot_dir: Path, tmp_path: Path, old: str, new: str, expected: str
) -> None:
    folder = _copy(toy_robot_dir, tmp_path)
    _edit(folder / "robot.yaml", old, new)
    message = _error(folder)
    assert re.search(expected, message), message


def test_mjcf_problems_are_reported(toy_robot_dir: Path, tmp_path: Path) -> None:
    folder = _copy(toy_robot_dir, tmp_path)
    _edit(folder / "toy.xml", '<joint name="HeadYaw" axis="0 0 1" range="-1.5 1.5"/>',
          '<joint name="HeadYaw" axis="0 0 1"/>')  # fmt: skip
    assert "joints[0].name: joint 'HeadYaw' has no range in toy.xml" in _error(folder)
    _edit(folder / "toy.xml", "<worldbody>", "<worldbody><oops>")
    assert "toy.xml: invalid MJCF" in _error(folder)


def test_invalid_yaml_names_the_line(toy_robot_dir: Path, tmp_path: Path) -> None:
    folder = _copy(toy_robot_dir, tmp_path)
    _edit(folder / "robot.yaml", "torso: torso", "torso: [torso")
    message = _error(folder)
    assert "robot.yaml:" in message and "invalid YAML" in message


def test_motions_errors_name_file_and_key(toy_robot_dir: Path, tmp_path: Path) -> None:
    folder = _copy(toy_robot_dir, tmp_path)
    _edit(folder / "motions.yaml", "  cheer_up:", "  cheering:")
    assert "motions.yaml: classes.cheering: unknown class 'cheering'" in _error(folder)
    folder2 = _copy(toy_robot_dir, tmp_path / "b")
    _edit(folder2 / "motions.yaml", "RElbowRoll: 30}", "RElbowRol: 30}")
    assert "classes.hand_waving[1].q.RElbowRol: unknown joint" in _error(folder2)
    folder3 = _copy(toy_robot_dir, tmp_path / "c")
    _edit(folder3 / "motions.yaml", "units: deg", "units: grad")
    assert "units: expected deg or rad" in _error(folder3)


def test_motions_are_converted_to_radians(toy_robot_dir: Path) -> None:
    spec = parse_robot_yaml(toy_robot_dir / "robot.yaml")
    motions = parse_motions_yaml(spec.motions, [j.name for j in spec.joints])
    first = motions.classes["hand_waving"][0]
    assert first.q["RShoulderPitch"] == pytest.approx(-60 * torch.pi / 180)
    assert (first.move, first.hold) == (0.6, 0.2)
    assert list(motions.classes) == ["hand_waving", "cheer_up"]
