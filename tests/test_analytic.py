"""The closed-form NAO / Pepper solver against the public URDFs compiled with MuJoCo."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import torch

from c3po.baselines.analytic import (
    GEOMETRIES,
    NAO_JOINTS,
    AnalyticSolver,
    clip_circular,
    forward_fill,
)
from c3po.data.skeleton import ARM_KEYPOINTS

KEYPOINT_JOINTS = (
    "LShoulderPitch", "LElbowRoll", "LWristYaw", "RShoulderPitch", "RElbowRoll", "RWristYaw",
)  # fmt: skip


class UrdfArms:
    """Keypoints of a URDF compiled by MuJoCo (meshes stripped): the ground truth of the robot
    models (docs/robot_models.md)."""

    def __init__(self, path) -> None:
        import mujoco

        root = ET.parse(path).getroot()
        for link in root.iter("link"):
            for tag in ("visual", "collision"):
                for el in link.findall(tag):
                    link.remove(el)
        for el in list(root):
            if el.tag in ("gazebo", "transmission"):
                root.remove(el)
        self.mujoco = mujoco
        self.model = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
        self.data = mujoco.MjData(self.model)
        self.adr = [self.model.jnt_qposadr[self.model.joint(j).id] for j in NAO_JOINTS]
        self.kp = [self.model.joint(j).id for j in KEYPOINT_JOINTS]

    def keypoints(self, q: np.ndarray) -> np.ndarray:
        out = np.empty((len(q), 6, 3))
        for i, row in enumerate(q):
            self.data.qpos[:] = 0.0
            self.data.qpos[self.adr] = row
            self.mujoco.mj_kinematics(self.model, self.data)
            out[i] = self.data.xanchor[self.kp]
        return out


def segments(kp: np.ndarray) -> np.ndarray:
    return np.stack(
        (kp[:, 1] - kp[:, 0], kp[:, 2] - kp[:, 1], kp[:, 4] - kp[:, 3], kp[:, 5] - kp[:, 4]), 1
    )


def angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = (a * b).sum(-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def as_skeleton(kp: np.ndarray) -> torch.Tensor:
    sk = np.zeros((len(kp), 25, 3))
    sk[:, ARM_KEYPOINTS] = kp
    return torch.tensor(sk, dtype=torch.float32)


@pytest.mark.parametrize("robot", ["nao", "pepper"])
def test_reproduces_random_in_limit_arm_directions(reference_dir, robot):
    urdf = UrdfArms(reference_dir / f"{robot}.urdf")
    lim = np.array(GEOMETRIES[robot].limits)
    q = np.random.default_rng(0).uniform(lim[:, 0], lim[:, 1], size=(300, 14))
    target = urdf.keypoints(q)
    solved = AnalyticSolver(geometry=robot)(as_skeleton(target)).double().numpy()
    err = angles_deg(segments(target), segments(urdf.keypoints(solved)))
    assert err.max() < 1.0, err.max(0)
    assert (solved >= lim[:, 0] - 1e-6).all() and (solved <= lim[:, 1] + 1e-6).all()


def test_nao_joint_angles_are_recovered_exactly(reference_dir):
    urdf = UrdfArms(reference_dir / "nao.urdf")
    lim = np.array(GEOMETRIES["nao"].limits)
    q = np.random.default_rng(1).uniform(lim[:, 0], lim[:, 1], size=(100, 14))
    solved = AnalyticSolver(geometry="nao")(as_skeleton(urdf.keypoints(q))).double().numpy()
    arm = [2, 3, 4, 5, 8, 9, 10, 11]  # NAO's arm solution is unique within its limits
    np.testing.assert_allclose(solved[:, arm], q[:, arm], atol=1e-4)


def test_unreachable_targets_are_clipped_and_finite(reference_dir):
    urdf = UrdfArms(reference_dir / "nao.urdf")
    rng = np.random.default_rng(2)
    sk = torch.tensor(rng.normal(size=(200, 25, 3)), dtype=torch.float32)
    sk[:5, ARM_KEYPOINTS[1]] = sk[:5, ARM_KEYPOINTS[0]]  # zero-length upper arms
    solver = AnalyticSolver(geometry="nao")
    q = solver(sk)
    lim = solver.limits
    assert torch.isfinite(q).all()
    assert (q >= lim[:, 0] - 1e-6).all() and (q <= lim[:, 1] + 1e-6).all()
    # Clipping keeps the upper arm as close as the limits allow: never worse than the zero pose.
    target = segments(sk[5:, ARM_KEYPOINTS].double().numpy())
    got = angles_deg(target, segments(urdf.keypoints(q[5:].double().numpy())))
    zero = angles_deg(target, segments(urdf.keypoints(np.zeros((195, 14)))))
    assert (got[:, 0] <= zero[:, 0] + 1e-3).all()


def test_straight_elbow_keeps_the_last_defined_yaw(reference_dir):
    urdf = UrdfArms(reference_dir / "nao.urdf")
    q = np.zeros((3, 14))
    q[:, 2] = 0.4  # LShoulderPitch
    q[:, 4] = (-1.0, 0.0, 0.7)  # LElbowYaw: a defined bend, then straight arms
    q[:, 5] = (-0.8, 0.0, 0.0)  # LElbowRoll: frame 0 bent, frames 1-2 straight
    kp = urdf.keypoints(q)
    solver = AnalyticSolver(geometry="nao")
    out = solver(as_skeleton(kp))
    assert out[0, 4] == pytest.approx(-1.0, abs=1e-4)
    assert out[1, 4] == pytest.approx(-1.0, abs=1e-4) and out[2, 4] == pytest.approx(-1.0, abs=1e-4)
    assert out[1, 5] == pytest.approx(-0.0349066, abs=1e-5)  # straight is outside the range
    # The memory carries over calls until reset.
    again = solver(as_skeleton(kp[1:2]))
    assert again[0, 4] == pytest.approx(-1.0, abs=1e-4)
    solver.reset()
    assert solver(as_skeleton(kp[1:2]))[0, 4] == pytest.approx(0.0, abs=1e-6)


def test_helpers():
    a = torch.tensor([0.0, 2.5, -2.5, 3.2, 3.0])
    out = clip_circular(a, -2.0, 2.0)
    assert out.tolist() == pytest.approx([0.0, 2.0, -2.0, -2.0, 2.0])
    v = torch.tensor([1.0, math.nan, 3.0, math.nan])
    filled = forward_fill(v, ~torch.isnan(v), torch.tensor(9.0))
    assert filled.tolist() == [1.0, 1.0, 3.0, 3.0]
    assert forward_fill(v[1:2], torch.tensor([False]), torch.tensor(9.0)).tolist() == [9.0]


@pytest.mark.parametrize("robot_name", ["nao", "pepper"])
def test_packaged_robot_models_agree(robot_name):
    from c3po.robots import load_robot

    robot = load_robot(robot_name)
    solver = AnalyticSolver.for_robot(robot)
    lo, hi = robot.limits[:, 0].double(), robot.limits[:, 1].double()
    q = lo + (hi - lo) * torch.rand(
        300, robot.n, generator=torch.Generator().manual_seed(4), dtype=torch.float64
    )
    target = robot.keypoints(q).numpy()
    solved = solver(as_skeleton(target)).double()
    err = angles_deg(segments(target), segments(robot.keypoints(solved).numpy()))
    assert err.max() < 1.0, err.max(0)


def test_a_user_folder_named_nao_with_other_arms_is_refused(tmp_path):
    """The closed form is picked by name; a folder called nao with longer offsets must not
    silently get NAO's angles (one-line error; compare leaves analytic out; oracle skips it)."""
    import shutil
    from pathlib import Path

    from c3po.baselines import make_method
    from c3po.baselines.analytic import has_closed_form
    from c3po.baselines.oracle import Oracle
    from c3po.commands.compare import default_methods
    from c3po.robots import load_robot
    from c3po.utils.errors import C3POError

    folder = tmp_path / "nao"
    shutil.copytree(Path(__file__).resolve().parents[1] / "robots" / "nao", folder)
    xml = folder / "nao.xml"
    text = xml.read_text()
    assert text.count('pos="0.105 0.015 0"') == 1
    xml.write_text(text.replace('pos="0.105 0.015 0"', 'pos="0.105 0.06 0.03"'))
    robot = load_robot(folder)
    assert robot.name == "nao" and not has_closed_form(robot)
    assert has_closed_form(load_robot("nao"))
    with pytest.raises(C3POError, match="does not have the nao arm geometry"):
        make_method("analytic", robot)
    assert default_methods(robot, None) == ["ik", "oracle"]
    assert Oracle(robot, continuation=False)._closed_form is None
