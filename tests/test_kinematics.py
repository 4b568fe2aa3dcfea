"""Torch forward kinematics equals MuJoCo's own, is batched, differentiable and dtype-following."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch

from c3po.data.skeleton import KEYPOINT_NAMES
from c3po.robots import list_robots, load_robot


def _random_q(robot, count: int, seed: int = 0, dtype=torch.float64) -> torch.Tensor:
    gen = torch.Generator().manual_seed(seed)
    lo, hi = robot.limits[:, 0].to(dtype), robot.limits[:, 1].to(dtype)
    return lo + (hi - lo) * torch.rand(count, robot.n, generator=gen, dtype=dtype)


def _mujoco_keypoints(robot, q: np.ndarray) -> np.ndarray:
    """Keypoints from ``mj_kinematics`` in the torso frame, the reference for the torch FK."""
    model = robot.mj_model()
    data = mujoco.MjData(model)
    out = []
    for row in q:
        data.qpos[:] = model.qpos0
        data.qpos[robot.qpos_index] = row
        mujoco.mj_kinematics(model, data)
        rot = data.xmat[robot.torso_body].reshape(3, 3)
        origin = data.xpos[robot.torso_body]
        pts = []
        for key in KEYPOINT_NAMES:
            name = robot.spec.keypoints[key]
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
            if sid >= 0:
                pts.append(data.site_xpos[sid])
            else:
                pts.append(data.xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)])
        out.append((np.array(pts) - origin) @ rot)
    return np.stack(out)


def _robots(toy_robot_dir: Path) -> list:
    return [load_robot(toy_robot_dir)] + [load_robot(name) for name in list_robots()]


def test_keypoints_match_mujoco_on_random_poses(toy_robot_dir: Path) -> None:
    for robot in _robots(toy_robot_dir):
        q = _random_q(robot, 64, seed=1)
        ours = robot.keypoints(q).numpy()
        ref = _mujoco_keypoints(robot, q.numpy())
        assert ours.shape == (64, 6, 3)
        np.testing.assert_allclose(ours, ref, atol=1e-5, err_msg=robot.name)
        # float32 stays within 1e-5 m as well
        ours32 = robot.keypoints(q.float()).numpy()
        np.testing.assert_allclose(ours32, ref, atol=1e-5, err_msg=robot.name)


def test_toy_zero_pose_geometry_in_torso_frame(toy_robot_dir: Path) -> None:
    # The toy's torso is yawed by 30 degrees in the world; keypoints are in the torso frame.
    robot = load_robot(toy_robot_dir)
    kp = robot.keypoints(torch.zeros(robot.n, dtype=torch.float64))
    expected = [[0, 0.1, 0], [0.12, 0.1, 0], [0.22, 0.1, 0], [0, -0.1, 0], [0.12, -0.1, 0]]
    np.testing.assert_allclose(kp[:5].numpy(), expected, atol=1e-12)
    # RElbowYaw has ref=0.2 (qpos0 = 0.2): at q = 0 the right forearm is rolled by -0.2 rad,
    # which does not move the wrist on the forearm axis, but RElbowRoll then swings it.
    q = torch.zeros(robot.n, dtype=torch.float64)
    q[9] = torch.pi / 2  # RElbowRoll about z: forearm turns to +y
    q[8] = 0.2  # RElbowYaw at its qpos0: the elbow-roll axis is the unrotated z
    np.testing.assert_allclose(robot.keypoints(q)[5].numpy(), [0.12, 0.0, 0.0], atol=1e-12)


def test_batch_shapes_and_dtype(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    q = _random_q(robot, 12, dtype=torch.float32).reshape(3, 4, robot.n)
    kp = robot.keypoints(q)
    assert kp.shape == (3, 4, 6, 3) and kp.dtype == torch.float32
    single = robot.keypoints(q[1, 2])
    assert single.shape == (6, 3)
    torch.testing.assert_close(single, kp[1, 2])
    with pytest.raises(ValueError, match="expected q"):
        robot.keypoints(torch.zeros(3, robot.n + 1))


def test_gradients_match_finite_differences(toy_robot_dir: Path) -> None:
    robot = load_robot("nao") if "nao" in list_robots() else load_robot(toy_robot_dir)
    q = _random_q(robot, 4, seed=3).requires_grad_(True)
    weights = torch.randn(4, 6, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0))

    def f(x: torch.Tensor) -> torch.Tensor:
        return (robot.keypoints(x) * weights).sum()

    assert torch.autograd.gradcheck(f, (q,), eps=1e-6, atol=1e-6)


def test_clamp(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    q = torch.full((2, robot.n), 10.0)
    q[1] = -10.0
    clamped = robot.clamp(q)
    torch.testing.assert_close(clamped[0], robot.limits[:, 1])
    torch.testing.assert_close(clamped[1], robot.limits[:, 0])


def test_joints_outside_the_command_vector_are_frozen(toy_robot_dir: Path, tmp_path: Path) -> None:
    folder = tmp_path / "extra"
    folder.mkdir()
    for name in ("robot.yaml", "motions.yaml"):
        (folder / name).write_text((toy_robot_dir / name).read_text())
    xml = (toy_robot_dir / "toy.xml").read_text()
    xml = xml.replace(
        '<body name="torso" pos="0 0 0.12">',
        '<body name="torso" pos="0 0 0.12">\n<joint name="TorsoYaw" axis="0 0 1" ref="0.3" range="-1 1"/>'
        '<inertial pos="0 0 0" mass="0.5" diaginertia="0.01 0.01 0.01"/>',
    ).replace(
        '<body name="l_lower" pos="0.12 0 0">',
        '<body name="l_lower" pos="0.12 0 0">\n<joint name="LTwist" axis="0 1 0" ref="-0.4" range="-1 1"/>',
    )
    (folder / "toy.xml").write_text(xml)
    robot = load_robot(folder)
    raw = mujoco.MjModel.from_xml_path(str(folder / "toy.xml"))
    assert raw.nq == robot.n + 2 and robot.mj_model().nq == robot.n
    q = _random_q(robot, 16, seed=4)
    # equal to the raw MJCF at qpos0 of the extra joints, and to the simulation model
    data = mujoco.MjData(raw)
    expected = []
    for row in q.numpy():
        data.qpos[:] = raw.qpos0
        for name, value in zip(robot.joint_names, row, strict=True):
            data.qpos[raw.joint(name).qposadr[0]] = value
        mujoco.mj_kinematics(raw, data)
        torso = raw.body("torso").id
        sites = [raw.site(robot.spec.keypoints[k]).id for k in KEYPOINT_NAMES]
        expected.append((data.site_xpos[sites] - data.xpos[torso]) @ data.xmat[torso].reshape(3, 3))
    np.testing.assert_allclose(robot.keypoints(q).numpy(), np.stack(expected), atol=1e-9)
    np.testing.assert_allclose(
        robot.keypoints(q).numpy(), _mujoco_keypoints(robot, q.numpy()), atol=1e-9
    )
    sim = robot.simulator(batch=2, seed=0)
    for _ in range(10):
        out = sim.step(robot.rest.expand(2, robot.n))
    assert (out - robot.rest).abs().max() < 0.02


def test_random_q_is_uniform_inside_the_limits_and_seeded(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    q = robot.random_q(4000, 2, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    assert q.shape == (4000, 2, robot.n) and q.dtype == torch.float64
    lo, hi = robot.limits[:, 0].double(), robot.limits[:, 1].double()
    assert ((q >= lo) & (q <= hi)).all()
    # uniform: mean at the middle of the range, std (hi - lo) / sqrt(12)
    torch.testing.assert_close(
        q.mean((0, 1)), (lo + hi) / 2, atol=0.03 * float((hi - lo).max()), rtol=0
    )
    torch.testing.assert_close(q.std((0, 1)), (hi - lo) / 12**0.5, rtol=0.05, atol=0)
    again = robot.random_q(4000, 2, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    assert torch.equal(q, again)
    # the same draws as the project's tests take by hand
    torch.testing.assert_close(
        robot.random_q(5, generator=torch.Generator().manual_seed(0), dtype=torch.float64),
        _random_q(robot, 5, seed=0),
        rtol=0,
        atol=0,
    )
