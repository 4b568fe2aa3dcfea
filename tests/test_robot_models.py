"""The four robot models of the paper (``robots/{nao,pepper,baxter,c3po}``), checked against the
joint tables of their ``robots/<name>/README.md`` (docs/robot_models.md) and, for NAO, Pepper and
Baxter, against the public URDFs in ``tests/data/reference``.

The URDF checks compile the URDF with MuJoCo after stripping its meshes, set the same joint values
by name in both models and compare the keypoints (joint anchors) in the torso frame.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch
import yaml

from c3po.data.skeleton import CLASSES, KEYPOINT_NAMES

REPO = Path(__file__).resolve().parents[1]
ROBOTS = ("nao", "pepper", "baxter", "c3po")
URDF_ROBOTS = ("nao", "pepper", "baxter")
N_RANDOM = 1000

_NAO_ORDER = [
    "HeadYaw", "HeadPitch",
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw", "LHand",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw", "RHand",
]  # fmt: skip
_BAXTER_ARM = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
_C3PO_ARM = ["ShoulderRoll", "ShoulderPitch", "ElbowYaw", "ElbowRoll", "WristYaw", "WristPitch"]
EXPECTED_JOINTS = {
    "nao": _NAO_ORDER,
    "pepper": _NAO_ORDER,
    "baxter": [f"left_{j}" for j in _BAXTER_ARM] + [f"right_{j}" for j in _BAXTER_ARM],
    "c3po": ["HeadPitch", "HeadYaw"] + [f"L{j}" for j in _C3PO_ARM] + [f"R{j}" for j in _C3PO_ARM],
}

# The documented limits (robots/<name>/README.md) in radians (4 decimals there), C-3PO in degrees.
_NAO_LIMITS = {
    "HeadYaw": (-2.0857, 2.0857), "HeadPitch": (-0.6720, 0.5149),
    "LShoulderPitch": (-2.0857, 2.0857), "RShoulderPitch": (-2.0857, 2.0857),
    "LShoulderRoll": (-0.3142, 1.3265), "RShoulderRoll": (-1.3265, 0.3142),
    "LElbowYaw": (-2.0857, 2.0857), "RElbowYaw": (-2.0857, 2.0857),
    "LElbowRoll": (-1.5446, -0.0349), "RElbowRoll": (0.0349, 1.5446),
    "LWristYaw": (-1.8239, 1.8239), "RWristYaw": (-1.8239, 1.8239),
    "LHand": (0.0, 1.0), "RHand": (0.0, 1.0),
}  # fmt: skip
_PEPPER_LIMITS = {
    **_NAO_LIMITS,
    "LShoulderRoll": (0.0087, 1.5621), "RShoulderRoll": (-1.5621, -0.0087),
    "LElbowRoll": (-1.5621, -0.0087), "RElbowRoll": (0.0087, 1.5621),
    "HeadPitch": (-0.7069, 0.6370),
    "LHand": (0.02, 0.98), "RHand": (0.02, 0.98),  # the URDF's opening range
}  # fmt: skip
_BAXTER_ONE = {
    "s0": (-1.7017, 1.7017), "s1": (-2.147, 1.047), "e0": (-3.0542, 3.0542),
    "e1": (-0.05, 2.618), "w0": (-3.059, 3.059), "w1": (-1.5708, 2.094), "w2": (-3.059, 3.059),
}  # fmt: skip
_C3PO_DEG = {
    "HeadPitch": (-60, 60), "HeadYaw": (-100, 100),
    "LShoulderRoll": (-180, 180), "RShoulderRoll": (-180, 180),
    "LShoulderPitch": (-60, 140), "RShoulderPitch": (-130, 70),
    "LElbowYaw": (-180, 120), "RElbowYaw": (-180, 120),
    "LElbowRoll": (-130, 5), "RElbowRoll": (-5, 130),
    "LWristYaw": (-180, 120), "RWristYaw": (-180, 120),
    "LWristPitch": (-90, 90), "RWristPitch": (-90, 90),
}  # fmt: skip
EXPECTED_LIMITS = {
    "nao": _NAO_LIMITS,
    "pepper": _PEPPER_LIMITS,
    "baxter": {f"{s}_{j}": v for s in ("left", "right") for j, v in _BAXTER_ONE.items()},
    "c3po": {k: (math.radians(a), math.radians(b)) for k, (a, b) in _C3PO_DEG.items()},
}
# The joints whose anchors are the keypoints LS, LE, LW, RS, RE, RW (docs/robot_models.md).
KEYPOINT_JOINTS = {
    "nao": ["LShoulderPitch", "LElbowRoll", "LWristYaw", "RShoulderPitch", "RElbowRoll", "RWristYaw"],
    "baxter": ["left_s1", "left_e1", "left_w1", "right_s1", "right_e1", "right_w1"],
    "c3po": ["LShoulderRoll", "LElbowRoll", "LWristPitch", "RShoulderRoll", "RElbowRoll", "RWristPitch"],
}  # fmt: skip
KEYPOINT_JOINTS["pepper"] = KEYPOINT_JOINTS["nao"]

# Left-right mirror: right joint value = sign * left joint value gives the mirrored pose.
MIRROR = {
    "nao": {"ShoulderPitch": 1, "ShoulderRoll": -1, "ElbowYaw": -1, "ElbowRoll": -1, "WristYaw": -1},
    "baxter": {"s0": -1, "s1": 1, "e0": -1, "e1": 1, "w0": -1, "w1": 1, "w2": -1},
    "c3po": {"ShoulderRoll": 1, "ShoulderPitch": -1, "ElbowYaw": 1, "ElbowRoll": -1,
             "WristYaw": 1, "WristPitch": 1},
}  # fmt: skip
MIRROR["pepper"] = MIRROR["nao"]
# Wrist keypoint to the middle of the palm (m), from each model's hand geoms.
HAND_LENGTH = {"nao": 0.07, "pepper": 0.09, "baxter": 0.2, "c3po": 0.1}


# ------------------------------------------------------------------------------------ helpers
@functools.cache
def robot_yaml(name: str) -> dict:
    return yaml.safe_load((REPO / "robots" / name / "robot.yaml").read_text())


@functools.cache
def mjcf_model(name: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(REPO / "robots" / name / robot_yaml(name)["model"]))


@functools.cache
def urdf_model(path: Path) -> mujoco.MjModel:
    """The URDF compiled by MuJoCo with visual/collision meshes stripped and link frames kept."""
    root = ET.parse(path).getroot()
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(extension, "compiler", {"discardvisual": "false", "fusestatic": "false"})
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def set_joints(model: mujoco.MjModel, data: mujoco.MjData, q: dict[str, float]) -> None:
    data.qpos[:] = model.qpos0
    for joint, value in q.items():
        data.qpos[model.joint(joint).qposadr[0]] = value
    mujoco.mj_kinematics(model, data)


def in_torso(
    model: mujoco.MjModel, data: mujoco.MjData, torso: str, points: np.ndarray
) -> np.ndarray:
    body = model.body(torso).id
    return (points - data.xpos[body]) @ data.xmat[body].reshape(3, 3)


def anchors(
    model: mujoco.MjModel, data: mujoco.MjData, torso: str, joints: list[str]
) -> np.ndarray:
    """Torso-frame positions [6, 3] of the joint anchors (after ``set_joints``)."""
    points = np.array([data.xanchor[model.joint(j).id] for j in joints])
    return in_torso(model, data, torso, points)


def mjcf_keypoints(name: str, q: dict[str, float]) -> np.ndarray:
    """Torso-frame keypoint sites [6, 3] of the project's MJCF at joint values ``q`` (rad)."""
    model, spec = mjcf_model(name), robot_yaml(name)
    data = mujoco.MjData(model)
    set_joints(model, data, q)
    sites = np.array([data.site_xpos[model.site(spec["keypoints"][k]).id] for k in KEYPOINT_NAMES])
    return in_torso(model, data, spec["torso"], sites)


def segments(kp: np.ndarray) -> np.ndarray:
    """Upper-left, lower-left, upper-right, lower-right arm vectors [..., 4, 3]."""
    return kp[..., [1, 2, 4, 5], :] - kp[..., [0, 1, 3, 4], :]


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = (a * b).sum(-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def random_q(name: str, count: int, seed: int = 0) -> np.ndarray:
    limits = np.array([mjcf_model(name).joint(j).range for j in EXPECTED_JOINTS[name]])
    return np.random.default_rng(seed).uniform(limits[:, 0], limits[:, 1], (count, len(limits)))


def deg(q: dict[str, float]) -> dict[str, float]:
    return {k: math.radians(v) for k, v in q.items()}


# ------------------------------------------------------------------------------ the folders
@pytest.mark.parametrize("name", ROBOTS)
def test_folder_contract(name: str) -> None:
    spec, model = robot_yaml(name), mjcf_model(name)
    assert spec["name"] == name
    assert [j["name"] for j in spec["joints"]] == EXPECTED_JOINTS[name]
    assert model.nu == 0, "the MJCF carries no actuators"
    # Every hinge of the model is a limited command joint (nothing else moves).
    assert sorted(model.joint(i).name for i in range(model.njnt)) == sorted(EXPECTED_JOINTS[name])
    for joint in EXPECTED_JOINTS[name]:
        assert model.joint(joint).type[0] == mujoco.mjtJoint.mjJNT_HINGE
        assert model.jnt_limited[model.joint(joint).id]
    assert set(spec["keypoints"]) == set(KEYPOINT_NAMES)
    assert model.body(spec["torso"]).id > 0
    upright = mujoco.MjData(model)
    mujoco.mj_kinematics(model, upright)
    np.testing.assert_allclose(
        upright.xmat[model.body(spec["torso"]).id], np.eye(3).ravel(), atol=1e-9
    )
    # Keypoint sites sit exactly on their joint anchors in any pose.
    data = mujoco.MjData(model)
    for q in random_q(name, 20, seed=1):
        set_joints(model, data, dict(zip(EXPECTED_JOINTS[name], q, strict=True)))
        sites = np.array(
            [data.site_xpos[model.site(spec["keypoints"][k]).id] for k in KEYPOINT_NAMES]
        )
        joints = np.array([data.xanchor[model.joint(j).id] for j in KEYPOINT_JOINTS[name]])
        np.testing.assert_allclose(sites, joints, atol=1e-9)
    groups = {j["name"]: j["group"] for j in spec["joints"]}
    if name in ("nao", "pepper"):
        assert groups["LHand"] == groups["RHand"] == "hand"
        assert spec["reset_noise"] == {"kind": "shared_uniform", "scale": 0.05,
                                       "groups": ["head", "arm", "wrist"]}  # fmt: skip
    else:
        assert spec["reset_noise"]["kind"] == "per_joint_uniform"
        assert spec["reset_noise"]["scale"] == pytest.approx(math.radians(10), abs=1e-4)


@pytest.mark.parametrize("name", ROBOTS)
def test_limits_match_spec(name: str) -> None:
    model = mjcf_model(name)
    for joint, (lo, hi) in EXPECTED_LIMITS[name].items():
        np.testing.assert_allclose(model.joint(joint).range, [lo, hi], atol=6e-5, err_msg=joint)


@pytest.mark.parametrize("name", URDF_ROBOTS)
def test_limits_match_urdf(name: str, reference_dir: Path) -> None:
    root = ET.parse(reference_dir / f"{name}.urdf").getroot()
    urdf = {j.get("name"): j.find("limit") for j in root.findall("joint")}
    model = mjcf_model(name)
    for joint in EXPECTED_JOINTS[name]:
        limit = urdf[joint]
        expected = [float(limit.get("lower")), float(limit.get("upper"))]
        np.testing.assert_allclose(model.joint(joint).range, expected, atol=1e-5, err_msg=joint)
    if name == "baxter":
        velocity = {j["name"]: j["velocity"] for j in robot_yaml(name)["joints"]}
        for joint in EXPECTED_JOINTS[name]:
            assert velocity[joint] == pytest.approx(float(urdf[joint].get("velocity")))


# ------------------------------------------------------------------------ URDF fidelity
def _urdf_keypoints(name: str, reference_dir: Path, qs: np.ndarray) -> np.ndarray:
    model = urdf_model(reference_dir / f"{name}.urdf")
    data = mujoco.MjData(model)
    out = []
    for q in qs:
        set_joints(model, data, dict(zip(EXPECTED_JOINTS[name], q, strict=True)))
        out.append(anchors(model, data, "torso", KEYPOINT_JOINTS[name]))
    return np.array(out)


@pytest.mark.parametrize("name", URDF_ROBOTS)
def test_arm_directions_match_urdf(name: str, reference_dir: Path) -> None:
    qs = random_q(name, N_RANDOM)
    qs[0] = 0.0
    expected = _urdf_keypoints(name, reference_dir, qs)
    got = np.array(
        [mjcf_keypoints(name, dict(zip(EXPECTED_JOINTS[name], q, strict=True))) for q in qs]
    )
    assert angle_deg(segments(got), segments(expected)).max() < 1.0
    # The geometry is the URDF's, not just its directions.
    np.testing.assert_allclose(got, expected, atol=1e-5)


@pytest.mark.parametrize("name", URDF_ROBOTS)
def test_load_robot_keypoints_match_urdf(name: str, reference_dir: Path) -> None:
    """The acceptance check: ``load_robot(name).keypoints(q)`` (torch) against the URDF."""
    from c3po.robots import load_robot

    robot = load_robot(name)
    assert robot.joint_names == EXPECTED_JOINTS[name]
    qs = random_q(name, N_RANDOM, seed=2)
    expected = _urdf_keypoints(name, reference_dir, qs)
    got = robot.keypoints(torch.as_tensor(qs, dtype=torch.float64)).detach().double().numpy()
    assert got.shape == (N_RANDOM, 6, 3)
    assert angle_deg(segments(got), segments(expected)).max() < 1.0


def test_load_robot_keypoints_c3po() -> None:
    from c3po.robots import load_robot

    qs = random_q("c3po", 200, seed=3)
    got = load_robot("c3po").keypoints(torch.as_tensor(qs)).detach().double().numpy()
    expected = np.array(
        [mjcf_keypoints("c3po", dict(zip(EXPECTED_JOINTS["c3po"], q, strict=True))) for q in qs]
    )
    assert angle_deg(segments(got), segments(expected)).max() < 1.0


# ---------------------------------------------------- documented zero poses, signs
def test_nao_zero_pose_matches_spec() -> None:
    kp = mjcf_keypoints("nao", {})
    for side, s in (("L", 0), ("R", 3)):
        y = 1.0 if side == "L" else -1.0
        np.testing.assert_allclose(kp[s], [0, 0.098 * y, 0.100], atol=1e-6)
        np.testing.assert_allclose(kp[s + 1] - kp[s], [0.105, 0.015 * y, 0], atol=1e-6)
        np.testing.assert_allclose(kp[s + 2] - kp[s + 1], [0.05595, 0, 0], atol=1e-6)
    model, data = mjcf_model("nao"), mujoco.MjData(mjcf_model("nao"))
    set_joints(model, data, {})
    head = anchors(model, data, "torso", ["HeadYaw", "HeadPitch"])
    np.testing.assert_allclose(head, [[0, 0, 0.1265]] * 2, atol=1e-6)


def test_pepper_zero_pose_matches_spec() -> None:
    kp = mjcf_keypoints("pepper", {})
    pitch = -0.157079
    for s, y in ((0, 1.0), (3, -1.0)):
        np.testing.assert_allclose(kp[s], [-0.057, 0.14974 * y, 0.08682], atol=1e-6)
        np.testing.assert_allclose(kp[s + 1] - kp[s], [0.1812, 0.015 * y, 0.00013], atol=1e-6)
        # The wrist is 0.15 m along the elbow frame's x, pitched by -0.157 rad (tilted up).
        expected = 0.15 * np.array([math.cos(pitch), 0.0, -math.sin(pitch)])
        np.testing.assert_allclose(kp[s + 2] - kp[s + 1], expected, atol=1e-5)


@pytest.mark.parametrize("name", ["nao", "pepper"])
def test_naoqi_signs(name: str) -> None:
    """NAOqi conventions: pitch +90 deg hangs the arm down, roll + moves the left arm out
    (+y), LElbowRoll negative / RElbowRoll positive bend the elbow, head yaw + looks left."""
    zero = mjcf_keypoints(name, {})
    down = mjcf_keypoints(name, deg({"LShoulderPitch": 90, "RShoulderPitch": 90}))
    assert down[2, 2] < down[0, 2] - 0.1 and down[5, 2] < down[3, 2] - 0.1
    out = mjcf_keypoints(name, deg({"LShoulderRoll": 60, "RShoulderRoll": -60}))
    assert out[1, 1] > zero[1, 1] + 0.03 and out[4, 1] < zero[4, 1] - 0.03
    bent = mjcf_keypoints(name, deg({"LElbowRoll": -60, "RElbowRoll": 60}))
    upper, lower = segments(bent)[[0, 2]], segments(bent)[[1, 3]]
    assert (angle_deg(upper, lower) > 50).all()
    assert bent[2, 1] < bent[1, 1] and bent[5, 1] > bent[4, 1]  # forearms swing inward
    model, data = mjcf_model(name), mujoco.MjData(mjcf_model(name))
    set_joints(model, data, deg({"HeadYaw": 45, "HeadPitch": 20}))
    gaze = data.xmat[model.body("Head").id].reshape(3, 3)[:, 0]
    assert gaze[1] > 0.5 and gaze[2] < -0.2  # looks left and down


def test_baxter_signs() -> None:
    """Baxter SDK conventions: s1 negative raises the arm, e1 positive bends the elbow."""
    zero = mjcf_keypoints("baxter", {})
    up = mjcf_keypoints("baxter", {"left_s1": -1.0, "right_s1": -1.0})
    assert up[1, 2] > zero[1, 2] + 0.2 and up[4, 2] > zero[4, 2] + 0.2
    bent = mjcf_keypoints("baxter", {"left_e1": 1.5, "right_e1": 1.5})
    assert (angle_deg(segments(bent)[[0, 2]], segments(bent)[[1, 3]]) > 60).all()
    # Zero pose: arms straight out at 45 deg from the front, at shoulder height.
    up_l, _, up_r, _ = segments(zero)
    assert math.degrees(math.atan2(up_l[1], up_l[0])) == pytest.approx(45.0, abs=1.0)
    assert math.degrees(math.atan2(up_r[1], up_r[0])) == pytest.approx(-45.0, abs=1.0)


def test_c3po_zero_pose_matches_spec() -> None:
    kp = mjcf_keypoints("c3po", {})
    seg = segments(kp)
    for i, y in ((0, 1.0), (2, -1.0)):
        assert angle_deg(seg[i], np.array([-0.03, 0.80 * y, -0.59])) < 1.0
        assert angle_deg(seg[i + 1], np.array([-0.03, 0.76 * y, -0.65])) < 1.0
        assert np.linalg.norm(seg[i]) == pytest.approx(0.275, abs=1e-4)
        assert np.linalg.norm(seg[i + 1]) == pytest.approx(0.245, abs=1e-4)
    assert np.linalg.norm(kp[0] - kp[3]) == pytest.approx(0.33, abs=0.01)
    model, data = mjcf_model("c3po"), mujoco.MjData(mjcf_model("c3po"))
    mujoco.mj_forward(model, data)
    head = model.geom("head").id
    top = data.geom_xpos[head][2] + model.geom_size[head][2]
    assert top == pytest.approx(1.7, abs=0.05), "a droid of about 1.7 m"


def test_c3po_signs() -> None:
    """ShoulderRoll turns about the lateral axis, ShoulderPitch about the forward axis."""
    zero = mjcf_keypoints("c3po", {})
    raised = mjcf_keypoints("c3po", deg({"LShoulderPitch": 60, "RShoulderPitch": -60}))
    assert raised[1, 2] > zero[1, 2] + 0.1 and raised[4, 2] > zero[4, 2] + 0.1
    assert raised[1, 0] == pytest.approx(zero[1, 0], abs=1e-6)  # stays in the frontal plane
    forward = mjcf_keypoints("c3po", deg({"LShoulderRoll": -90, "RShoulderRoll": -90}))
    assert forward[1, 0] > 0.1 and forward[4, 0] > 0.1
    assert forward[1, 1] == pytest.approx(zero[1, 1], abs=1e-6)  # rotation about y keeps y
    bent = mjcf_keypoints("c3po", deg({"LElbowRoll": -90, "RElbowRoll": 90}))
    assert (angle_deg(segments(bent)[[0, 2]], segments(bent)[[1, 3]]) > 80).all()
    assert bent[2, 0] > bent[1, 0] + 0.15 and bent[5, 0] > bent[4, 0] + 0.15  # flexes forward


@pytest.mark.parametrize("name", ROBOTS)
def test_left_right_mirror(name: str) -> None:
    """A left-arm pose copied to the right with the robot's mirror signs mirrors the keypoints."""
    names = EXPECTED_JOINTS[name]
    prefix = ("left_", "right_") if name == "baxter" else ("L", "R")
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = {}
        for joint, sign in MIRROR[name].items():
            lo, hi = mjcf_model(name).joint(prefix[0] + joint).range
            right_lo, right_hi = sorted(
                sign * np.array(mjcf_model(name).joint(prefix[1] + joint).range)
            )
            value = rng.uniform(max(lo, right_lo), min(hi, right_hi))
            q[prefix[0] + joint], q[prefix[1] + joint] = value, sign * value
        assert set(q) <= set(names)
        kp = mjcf_keypoints(name, q)
        np.testing.assert_allclose(kp[3:], kp[:3] * [1, -1, 1], atol=1e-6)


# ------------------------------------------------------------------------------ contacts
def _contacts(name: str, q: dict[str, float]) -> list[tuple[str, str]]:
    model = mjcf_model(name)
    data = mujoco.MjData(model)
    set_joints(model, data, q)
    mujoco.mj_forward(model, data)
    return [(model.geom(c.geom1).name, model.geom(c.geom2).name) for c in data.contact[: data.ncon]]


@pytest.mark.parametrize("name", ROBOTS)
def test_no_contacts_at_zero_and_rest(name: str) -> None:
    motions = yaml.safe_load((REPO / "robots" / name / "motions.yaml").read_text())
    assert _contacts(name, {}) == []
    assert _contacts(name, deg(motions["rest"])) == []


@pytest.mark.parametrize("name", ROBOTS)
def test_only_meaningful_self_collisions(name: str) -> None:
    """Contacts only ever pair a forearm/hand geom with a torso/head/base geom."""
    model = mjcf_model(name)
    torso = model.body(robot_yaml(name)["torso"]).id
    arm_roots = {model.body(model.joint(KEYPOINT_JOINTS[name][i]).bodyid[0]).id for i in (0, 3)}

    def on_arm(body: int) -> bool:
        while body not in (0, torso):
            if body in arm_roots:
                return True
            body = model.body_parentid[body]
        return False

    for q in random_q(name, 300, seed=5):
        data = mujoco.MjData(model)
        set_joints(model, data, dict(zip(EXPECTED_JOINTS[name], q, strict=True)))
        mujoco.mj_forward(model, data)
        for c in data.contact[: data.ncon]:
            sides = sorted(on_arm(model.geom_bodyid[g]) for g in (c.geom1, c.geom2))
            assert sides == [False, True], (model.geom(c.geom1).name, model.geom(c.geom2).name)


# ------------------------------------------------------------------------------- motions
def _keyframe_poses(name: str) -> tuple[dict, dict[str, list[np.ndarray]], float]:
    """Parsed motions, per class the keypoints of every keyframe target, and the arm length."""
    from c3po.robots.spec import parse_motions_yaml

    motions = parse_motions_yaml(REPO / "robots" / name / "motions.yaml", EXPECTED_JOINTS[name])
    poses = {}
    for cls, frames in motions.classes.items():
        poses[cls] = [mjcf_keypoints(name, {**motions.rest, **f.q}) for f in frames]
    zero = segments(mjcf_keypoints(name, {}))
    arm = float(np.linalg.norm(zero[0]) + np.linalg.norm(zero[1]))
    return motions, poses, arm


@pytest.mark.parametrize("name", ROBOTS)
def test_motions_cover_classes_within_limits(name: str) -> None:
    motions, _, _ = _keyframe_poses(name)
    assert set(motions.classes) == set(CLASSES)
    model = mjcf_model(name)
    margin = math.radians(0.2)
    targets = [motions.rest] + [f.q for frames in motions.classes.values() for f in frames]
    for q in targets:
        for joint, value in q.items():
            lo, hi = model.joint(joint).range
            assert lo + margin <= value <= hi - margin, (joint, value)
    # Omitted joints take the rest value, so the rest pose itself must be within limits.
    for joint in EXPECTED_JOINTS[name]:
        lo, hi = model.joint(joint).range
        assert lo <= motions.rest.get(joint, 0.0) <= hi, joint
    for cls, frames in motions.classes.items():
        assert 2.0 <= sum(f.move + f.hold for f in frames) <= 5.0, cls


@pytest.mark.parametrize("name", ROBOTS)
def test_keyframes_free_of_contacts(name: str) -> None:
    """Reference gestures never drive a hand into the body (palms may touch each other)."""
    motions, _, _ = _keyframe_poses(name)
    for cls, frames in motions.classes.items():
        for i, frame in enumerate(frames):
            assert _contacts(name, {**motions.rest, **frame.q}) == [], f"{cls}[{i}]"


@pytest.mark.parametrize("name", ROBOTS)
def test_motions_are_recognisable(name: str) -> None:
    """Forward kinematics of the keyframe targets shows what each class is."""
    _, poses, arm = _keyframe_poses(name)
    ls, rs = 0, 3
    lw, re, rw = 2, 4, 5
    up = [
        p
        for p in poses["cheer_up"]
        if p[lw, 2] > p[ls, 2] + 0.4 * arm and p[rw, 2] > p[rs, 2] + 0.4 * arm
    ]
    assert len(up) >= 2, "cheer up: both wrists well above the shoulders, repeatedly"

    wave = poses["hand_waving"]
    assert all(p[rw, 2] > p[re, 2] for p in wave), "waving: right forearm up"
    lateral = [p[rw, 1] - p[re, 1] for p in wave]
    swings = np.sign(np.diff(lateral))
    assert np.ptp(lateral) > 0.15 * arm and (swings[1:] != swings[:-1]).sum() >= 2

    point = poses["pointing"][0]
    straight = angle_deg(segments(point)[2], segments(point)[3])
    assert straight < 25 and point[rw, 0] - point[rs, 0] > 0.6 * arm, "pointing: right arm forward"

    half_width = abs(poses["salute"][0][ls, 1] - poses["salute"][0][rs, 1]) / 2
    for p in poses["salute"]:
        assert p[rw, 2] > p[rs, 2] + 0.15 * arm and abs(p[rw, 1]) < 1.1 * half_width, "salute"

    wipe = poses["wipe_face"]
    for p in wipe:
        assert p[rw, 2] > p[rs, 2] and p[rw, 0] > p[rs, 0] and abs(p[rw, 1]) < half_width, (
            "wipe face"
        )
    assert np.ptp([p[rw] for p in wipe], axis=0).max() > 0.05 * arm, "wipe face: the hand moves"

    shoulders = np.linalg.norm(poses["palms_together"][0][ls] - poses["palms_together"][0][rs])
    for p in poses["palms_together"]:
        # The palms sit about a hand length beyond the wrists, along the forearms.
        palms = [p[w] + HAND_LENGTH[name] * (p[w] - p[e]) / np.linalg.norm(p[w] - p[e])
                 for w, e in ((lw, 1), (rw, re))]  # fmt: skip
        assert np.linalg.norm(palms[0] - palms[1]) < 0.2 * shoulders, "palms together: hands meet"
        assert p[lw, 0] > p[ls, 0] + 0.25 * arm and p[rw, 0] > p[rs, 0] + 0.25 * arm


@pytest.mark.parametrize("name", ROBOTS)
def test_readme_and_renders(name: str) -> None:
    readme = (REPO / "robots" / name / "README.md").read_text()
    assert "licen" in readme.lower() and "simplification" in readme.lower()
    images = sorted((REPO / "docs" / "img").glob(f"{name}_*.png"))
    assert len(images) >= 2 and any(p.stem == f"{name}_zero" for p in images)
    doc = (REPO / "docs" / "robot_models.md").read_text()
    for image in images:
        assert f"img/{image.name}" in doc
