"""Phase 3's ground truth: the file format's importer, the simulated teacher, ``c3po teach``."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from skeleton_fixtures import FACING_CAMERA, standing_pose

from c3po.cli import main
from c3po.data.align import align
from c3po.data.prepare import save_npz
from c3po.data.skeleton import JOINT
from c3po.robots import load_robot
from c3po.teach import (
    GroundTruth,
    RobotFrames,
    TeacherConfig,
    load_ground_truth,
    save_ground_truth,
    teach,
    teacher_quality,
    wrist_head_errors,
)
from c3po.teach.frames import angle, neutral_head, rotation_angle, skeleton_head
from c3po.teach.teacher import (
    fit_hands_head,
    free_joint_mask,
    head_visibility,
    sample_training_rows,
)
from c3po.utils.errors import InputFileError

FAST = {"starts": 3, "iters": 120, "wrist_iters": 100}


@pytest.fixture(scope="module")
def small_data(tmp_path_factory):
    from c3po.data.prepare import prepare
    from c3po.data.prepared import load_prepared
    from c3po.data.synth import generate_dataset

    root = tmp_path_factory.mktemp("teach_data")
    generate_dataset(root / "raw", scenes_per_class=8, seed=5, clean=True)
    prepare(root / "raw", root / "data.npz", seed=5)
    return load_prepared(root / "data.npz")


@pytest.fixture(scope="module")
def taught(nao, small_data):
    return teach(nao, small_data, TeacherConfig(frames_per_class=12, noise=0.0, **FAST),
                 show_progress=False)  # fmt: skip


# ------------------------------------------------------------------------------ the importer
def _arrays(robot, n=5, seed=0):
    """The members of a valid hand-written ground-truth file for ``robot``."""
    gen = torch.Generator().manual_seed(seed)
    q = robot.random_q(n, generator=gen).numpy()
    skel = np.repeat(standing_pose()[None].astype(np.float32), n, 0)
    return {
        "skeleton": skel, "q": q, "scene": np.zeros(n, np.int32), "class": np.arange(n) % 2,
        "frame": np.arange(n, dtype=np.int32), "scenes": np.array(["S001C001P001R001A022"]),
        "classes": np.array(["cheer_up", "salute"]), "robot": np.asarray(robot.name),
        "joint_names": np.array(robot.joint_names), "skeleton_space": np.asarray("torso"),
        "meta": np.asarray(json.dumps({"format_version": 1,
                                       "provenance": {"source": "recorded", "who": "test"}})),
    }  # fmt: skip


def _write(tmp_path, arrays, name="gt.npz"):
    path = tmp_path / name
    save_npz(path, arrays)
    return path


def test_recorded_file_imports_and_fills_keypoints(tmp_path, nao):
    arrays = _arrays(nao)
    gt = load_ground_truth(_write(tmp_path, arrays), nao)
    assert len(gt) == 5 and gt.robot == "nao" and gt.provenance["source"] == "recorded"
    np.testing.assert_array_equal(gt.q, arrays["q"])
    np.testing.assert_allclose(
        gt.keypoints, nao.keypoints(torch.as_tensor(arrays["q"])).numpy(), atol=1e-6
    )
    assert gt.classes == ("cheer_up", "salute") and gt.frame.tolist() == [0, 1, 2, 3, 4]


def test_permuted_joint_names_are_put_into_command_order(tmp_path, nao):
    arrays = _arrays(nao)
    perm = np.random.default_rng(1).permutation(nao.n)
    arrays["joint_names"] = arrays["joint_names"][perm]
    q = arrays["q"].copy()
    arrays["q"] = q[:, perm]
    gt = load_ground_truth(_write(tmp_path, arrays), nao)
    np.testing.assert_array_equal(gt.q, q)


def test_camera_space_skeleton_is_aligned_on_import(tmp_path, nao):
    arrays = _arrays(nao)
    camera = arrays["skeleton"].astype(np.float64) @ FACING_CAMERA.T + np.array([0.3, 0.1, 2.5])
    arrays["skeleton"], arrays["skeleton_space"] = camera, np.asarray("camera")
    gt = load_ground_truth(_write(tmp_path, arrays), nao)
    np.testing.assert_allclose(gt.skeleton, align(camera), atol=1e-6)
    # the hand-made pose was already in the torso frame (shoulders level, spine vertical)
    np.testing.assert_allclose(gt.skeleton, np.broadcast_to(standing_pose(), (5, 25, 3)), atol=1e-5)


def _broken(nao, change):
    arrays = _arrays(nao)
    change(arrays)
    return arrays


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.pop("q"), "missing key 'q'"),
        (lambda a: a.update(joint_names=a["joint_names"][:-1], q=a["q"][:, :-1]),
         "key 'joint_names': 13 joints, robot 'nao' has 14"),
        (lambda a: a["joint_names"].__setitem__(3, "LShoulderYaw"),
         "key 'joint_names': unknown joint 'LShoulderYaw' for robot 'nao'"),
        (lambda a: a.update(robot=np.asarray("baxter")),
         "key 'robot': the file is for robot 'baxter', not 'nao'"),
        (lambda a: a["q"].__setitem__((2, 1), np.nan),
         "key 'q': non-finite value at frame 2, 'HeadPitch'"),
        (lambda a: a["skeleton"].__setitem__((4, JOINT["Head"], 0), np.inf),
         "key 'skeleton': non-finite value at frame 4, 'Head'"),
        (lambda a: a["q"].__setitem__((3, 0), 2.5),
         "key 'q': frame 3: joint 'HeadYaw' = 2.5000 is outside its limits [-2.0857, 2.0857]"),
        (lambda a: a.update(skeleton=a["skeleton"][:, :24]),
         "key 'skeleton': shape (5, 24, 3), expected (N, 25, 3)"),
        (lambda a: a.update(q=a["q"][:4]), "key 'q': shape (4, 14), expected (5, 14)"),
        (lambda a: a.update(keypoints=np.zeros((5, 5, 3))),
         "key 'keypoints': shape (5, 5, 3), expected (5, 6, 3)"),
        (lambda a: a["scene"].__setitem__(0, 3), "key 'scene': indexes past 'scenes'"),
        (lambda a: a.update(**{"class": np.zeros(4, np.int64)}), "key 'class': shape (4,)"),
        (lambda a: a.update(skeleton_space=np.asarray("world")),
         "key 'skeleton_space': 'world' is neither 'torso' nor 'camera'"),
        (lambda a: a.update(meta=np.asarray('{"format_version": 9, "provenance": {}}')),
         "key 'meta': format_version 9 is newer"),
        (lambda a: a.update(meta=np.asarray('{"format_version": 1}')),
         "key 'meta': 'provenance' must be an object"),
        (lambda a: a.update(meta=np.asarray("{oops")), "key 'meta': not valid JSON"),
    ],
)  # fmt: skip
def test_importer_errors_name_file_and_field(tmp_path, nao, change, message):
    path = _write(tmp_path, _broken(nao, change))
    with pytest.raises(InputFileError) as exc:
        load_ground_truth(path, nao)
    text = str(exc.value)
    assert text.startswith(f"{path}: ") and message in text and "\n" not in text


def test_importer_rejects_missing_and_foreign_files(tmp_path, nao):
    with pytest.raises(InputFileError, match="not found"):
        load_ground_truth(tmp_path / "none.npz", nao)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(InputFileError, match="not a complete zip archive"):
        load_ground_truth(junk, nao)


# ------------------------------------------------------------------------------- the teacher
def test_teacher_file_reimports_unchanged(tmp_path, nao, taught):
    path = save_ground_truth(tmp_path / "taught.npz", taught)
    back = load_ground_truth(path, nao)
    for key in ("skeleton", "q", "keypoints", "scene", "cls", "frame"):
        np.testing.assert_array_equal(getattr(back, key), getattr(taught, key), err_msg=key)
    assert back.scenes == taught.scenes and back.classes == taught.classes
    assert back.provenance == taught.provenance and back.provenance["source"] == "teacher"


def test_teacher_uses_only_training_scenes(small_data, taught):
    train = {str(small_data.scenes[s]) for s in np.unique(small_data.train.scene)}
    test = {str(small_data.scenes[s]) for s in np.unique(small_data.test.scene)}
    assert set(taught.scenes) <= train and not set(taught.scenes) & test
    assert len(taught) == 12 * 6 and np.bincount(taught.cls).tolist() == [12] * 6
    # the stored skeleton is the raw aligned frame of that training scene and frame
    split, names = small_data.train, [str(s) for s in small_data.scenes]
    for i in (0, 40, 71):
        row = np.flatnonzero((split.scene == names.index(taught.scenes[taught.scene[i]]))
                             & (split.frame == taught.frame[i]))  # fmt: skip
        np.testing.assert_array_equal(taught.skeleton[i], split.x[row[0]])


def test_teacher_matches_arm_directions(nao, small_data, taught):
    quality = teacher_quality(nao, taught, small_data)
    # measured: 0.91 against the clean skeleton the teacher watches with the default settings
    assert quality["reward_clean"] > 0.85
    assert quality["reward_clean"] > quality["reward_raw"]
    assert quality["head_deg"] < 3.0 and quality["left_thumb_deg"] < 25.0


def test_noise_zero_is_deterministic_and_noise_is_gaussian(nao, small_data, taught):
    again = teach(nao, small_data, TeacherConfig(frames_per_class=12, noise=0.0, **FAST),
                  show_progress=False)  # fmt: skip
    np.testing.assert_array_equal(again.q, taught.q)
    noisy = teach(nao, small_data, TeacherConfig(frames_per_class=12, noise=0.05, **FAST),
                  show_progress=False)  # fmt: skip
    lim = nao.limits.numpy()
    inside = (taught.q > lim[:, 0] + 0.2) & (taught.q < lim[:, 1] - 0.2)
    hands = nao.joints_in("hand")
    inside[:, hands] = False
    diff = (noisy.q - taught.q)[inside]
    assert abs(diff.std() - 0.05) < 0.01 and abs(diff.mean()) < 0.01
    np.testing.assert_array_equal(noisy.q[:, hands], taught.q[:, hands])


def test_sampling_is_reproducible_and_per_class(small_data):
    a = sample_training_rows(small_data.train, 10, seed=3)
    b = sample_training_rows(small_data.train, 10, seed=3)
    c = sample_training_rows(small_data.train, 10, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c) and len(np.unique(a)) == 60


def _head_pose(yaw: float, pitch: float, roll: float = 0.0) -> np.ndarray:
    """The standing pose with the head turned by ``yaw`` (left +), nodded by ``pitch``
    (down +) and leaned sideways by ``roll`` (about the forward axis) about the neck."""
    pose = standing_pose()
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    rot = (
        np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    )
    neck = pose[JOINT["Neck"]]
    pose[JOINT["Head"]] = neck + rot @ (pose[JOINT["Head"]] - neck)
    return pose


@pytest.mark.parametrize("name", ["nao", "c3po"])
def test_head_joints_follow_the_head_direction(name):
    robot = load_robot(name)
    frames = RobotFrames(robot)
    free = free_joint_mask(robot, frames)
    turns = [(0.5, 0.0), (-0.5, 0.0), (0.0, 0.3), (0.0, -0.3), (0.0, 0.0)]
    skel = torch.as_tensor(np.stack([_head_pose(*t) for t in turns]), dtype=torch.float32)
    neutral = neutral_head(standing_pose()[None])
    q = fit_hands_head(robot, frames, robot.rest.expand(len(turns), -1).clone(), skel,
                       neutral, free, iters=150)  # fmt: skip
    yaw, pitch = (robot.joint_names.index(j) for j in ("HeadYaw", "HeadPitch"))
    np.testing.assert_allclose(q[:, yaw].numpy(), [0.5, -0.5, 0.0, 0.0, 0.0], atol=0.03)
    np.testing.assert_allclose(q[:, pitch].numpy(), [0.0, 0.0, 0.3, -0.3, 0.0], atol=0.03)
    head = frames.head_vector(q, neutral)
    assert torch.rad2deg(angle(head, skeleton_head(skel))).max() < 1.0


def test_rest_prior_keeps_a_sideways_lean_from_turning_the_head(nao):
    """A lean of 2 degrees barely moves the Neck-to-Head direction sideways; without the prior
    the fit explains it by a large HeadYaw, with the teacher's default prior by a small one,
    while nods, a large one too, are followed as before (a nod is fully visible: no prior)."""
    frames = RobotFrames(nao)
    free = free_joint_mask(nao, frames)
    poses = [_head_pose(0.0, 0.0, np.radians(2.0)), _head_pose(0.0, 0.3), _head_pose(0.0, -0.6)]
    skel = torch.as_tensor(np.stack(poses), dtype=torch.float32)
    neutral = neutral_head(standing_pose()[None])
    yaw, pitch = (nao.joint_names.index(j) for j in ("HeadYaw", "HeadPitch"))
    seen = head_visibility(nao, frames, neutral)
    lean = float(torch.linalg.norm(neutral[:2]))  # sine of the neutral direction's lean
    assert float(seen[pitch]) == pytest.approx(1.0, abs=1e-4)
    assert float(seen[yaw]) == pytest.approx(lean, abs=1e-3) and float(seen[yaw]) < 0.5
    assert float(seen[nao.joints_in("arm", "wrist")].abs().sum()) == 0.0
    start = nao.rest.expand(len(poses), -1).clone()
    weights = (0.0, TeacherConfig().rest_weight)
    fits = {w: fit_hands_head(nao, frames, start, skel, neutral, free, 150, rest_weight=w)
            for w in weights}  # fmt: skip
    free_yaw, damped_yaw = (abs(float(q[0, yaw])) for q in fits.values())
    assert free_yaw > 0.1 and damped_yaw < 0.25 * free_yaw
    damped = fits[TeacherConfig().rest_weight]
    np.testing.assert_allclose(damped[1:, pitch].numpy(), [0.3, -0.6], atol=0.03)


def _forward_arm(roll: float) -> np.ndarray:
    """The standing pose with the left arm reaching forward, the elbow bent 30 degrees
    inwards, the thumb up, and the hand then rolled by ``roll`` about the forearm."""
    pose = standing_pose()
    s = pose[JOINT["ShoulderLeft"]]
    e = s + np.array([0.28, 0.0, 0.0])
    forearm = np.array([np.cos(0.5236), -np.sin(0.5236), 0.0])
    w = e + 0.25 * forearm
    thumb = np.array([0.0, 0.0, 1.0])
    c, si = np.cos(roll), np.sin(roll)  # Rodrigues rotation about the forearm
    thumb = thumb * c + np.cross(forearm, thumb) * si + forearm * (forearm @ thumb) * (1 - c)
    pose[JOINT["ElbowLeft"]], pose[JOINT["WristLeft"]] = e, w
    pose[JOINT["HandLeft"]] = w + 0.07 * forearm
    pose[JOINT["HandTipLeft"]] = w + 0.14 * forearm
    pose[JOINT["ThumbLeft"]] = w + 0.04 * forearm + 0.03 * thumb
    return pose


def test_wrist_follows_the_thumb(nao):
    """Rolling the human hand about the forearm rolls NAO's wrist by the same angle."""
    from c3po.objectives.reward import arm_keypoints, phase2_reward
    from c3po.reference.fitting import fit_directions

    frames = RobotFrames(nao)
    free = free_joint_mask(nao, frames)
    assert [nao.joint_names[i] for i in np.flatnonzero(free.numpy())] == [
        "HeadYaw", "HeadPitch", "LWristYaw", "RWristYaw"]  # fmt: skip
    skel = torch.as_tensor(
        np.stack([_forward_arm(r) for r in (-0.6, 0.0, 0.6)]), dtype=torch.float32
    )
    arm = fit_directions(nao, arm_keypoints(skel), starts=4, iters=200).q
    q = fit_hands_head(nao, frames, arm, skel, neutral_head(skel), free, iters=200)
    kp = arm_keypoints(skel)
    assert (
        phase2_reward(kp, nao.keypoints(q)) > phase2_reward(kp, nao.keypoints(arm)) - 0.01
    ).all()
    lw = nao.joint_names.index("LWristYaw")
    np.testing.assert_allclose(np.abs(np.diff(q[:, lw].numpy())), 0.6, atol=0.05)
    assert abs(float(q[1, lw])) < 0.05  # thumb up with the arm forward: NAO's zero wrist
    hand = frames.rotations(q)["left"]
    np.testing.assert_allclose(rotation_angle(hand[1:], hand[:-1]).numpy(), 0.6, atol=0.05)


def test_wrist_head_errors_in_degrees(nao):
    q = nao.rest.expand(3, -1).clone()
    other = q.clone()
    other[1, nao.joint_names.index("HeadYaw")] += 0.3
    other[2, nao.joint_names.index("LWristYaw")] += 0.4
    err = wrist_head_errors(nao, other, q)
    np.testing.assert_allclose(err["head_deg"].numpy(), [0, np.degrees(0.3), 0], atol=0.05)
    np.testing.assert_allclose(err["wrist_deg"].numpy(), [0, 0, np.degrees(0.4) / 2], atol=0.05)
    baxter = load_robot("baxter")
    assert "head_deg" not in wrist_head_errors(baxter, baxter.rest[None], baxter.rest[None])


# ------------------------------------------------------------------------------ the command
def test_teach_command_writes_an_importable_file(tmp_path, small_data, capsys, nao):
    out = tmp_path / "gt.npz"
    code = main(["teach", "--robot", "nao", "--out", str(out), "--frames-per-class", "2",
                 "--data", str(small_data.path), "--noise", "0.02", "--seed", "3",
                 "--no-progress", "--json"])  # fmt: skip
    assert code == 0
    lines = capsys.readouterr().out.strip().splitlines()
    result = json.loads(lines[-1])
    assert result["frames"] == 12 and 0.0 < result["reward_raw"] <= 1.0
    gt = load_ground_truth(out, nao)
    assert gt.provenance["noise"] == 0.02 and gt.provenance["seed"] == 3
    assert gt.provenance["watch"] == "clean" and isinstance(gt, GroundTruth)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--noise", "-0.1"], "teaching noise must be a finite angle >= 0"),
        (["--rest-weight", "-1"], "rest weight must be finite and >= 0, got -1.0"),
        (["--frames-per-class", "0"], "frames per class must be at least 1"),
        (["--robot", "nosuch"], "unknown robot 'nosuch'"),
    ],
)
def test_teach_command_errors_are_one_line(tmp_path, capsys, args, message):
    base = {"--robot": "nao", "--out": str(tmp_path / "x.npz")}
    for flag, value in zip(args[::2], args[1::2], strict=True):
        base[flag] = value
    argv = ["teach", *[x for kv in base.items() for x in kv]]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "x.npz").exists()


def test_teacher_works_for_a_user_robot_folder(tmp_path, toy_robot_dir, small_data):
    """A user's folder with a head yaw and no wrist joint: the head still follows."""
    toy = load_robot(toy_robot_dir)
    gt = teach(toy, small_data, TeacherConfig(frames_per_class=2, noise=0.0, **FAST),
               show_progress=False)  # fmt: skip
    back = load_ground_truth(save_ground_truth(tmp_path / "toy.npz", gt), toy)
    np.testing.assert_array_equal(back.q, gt.q)
    frames = RobotFrames(toy)
    free = free_joint_mask(toy, frames)
    assert [toy.joint_names[i] for i in np.flatnonzero(free.numpy())] == ["HeadYaw"]
    skel = torch.as_tensor(np.stack([_head_pose(0.4, 0.0), _head_pose(-0.4, 0.0)]),
                           dtype=torch.float32)  # fmt: skip
    q = fit_hands_head(toy, frames, toy.rest.expand(2, -1).clone(), skel,
                       neutral_head(standing_pose()[None]), free, iters=150)  # fmt: skip
    yaw = q[:, toy.joint_names.index("HeadYaw")]
    assert yaw[0] > 0.3 and yaw[1] < -0.3


def test_teach_command_refuses_a_folder_before_any_work(tmp_path, capsys):
    assert main(["teach", "--robot", "nao", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"c3po: error: {tmp_path}: is a folder, expected a file name"]
