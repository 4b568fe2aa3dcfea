"""``c3po retarget --video``: the input skeleton beside the robot, one frame per command."""

from __future__ import annotations

import importlib.util
import json

import imageio.v3 as iio
import numpy as np
import pytest
import torch
from PIL import Image

from c3po.cli import main
from c3po.data.align import align
from c3po.data.skeleton import ARM_KEYPOINTS, BONES, FPS, JOINT
from c3po.deploy.video import (
    SideBySide,
    SkeletonPlacement,
    check_video,
    frame_rewards_of,
    gif_durations,
    parse_size,
    trajectory_rate,
    video_rows,
)
from c3po.utils.errors import C3POError
from tests.skeleton_fixtures import motion

FRAMES = 12


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A 12-frame camera-space recording (the left arm waving) as ``.npy``."""
    path = tmp_path_factory.mktemp("video") / "wave.npy"
    np.save(path, motion(FRAMES, seed=3))
    return path


@pytest.fixture(scope="module")
def aligned():
    return align(motion(FRAMES, seed=3)).astype(np.float32)


def _last_json(capsys) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def _changed(a: np.ndarray, b: np.ndarray) -> int:
    """How many pixels of two images differ visibly (RGB distance over 30)."""
    return int((np.abs(a.astype(np.int32) - b.astype(np.int32)).sum(-1) > 30).sum())


def _crop(image: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
    x0, y0, x1, y1 = box
    return image[y0:y1, x0:x1]


# ------------------------------------------------------------------------------ the command


def test_gif_has_one_frame_per_command_at_the_trajectory_rate(recording, tmp_path, capsys):
    out, video = tmp_path / "wave.csv", tmp_path / "wave.gif"
    argv = ["retarget", str(recording), "--robot", "nao", "--out", str(out), "--video",
            str(video), "--video-size", "96x48", "--json"]  # fmt: skip
    assert main(argv) == 0
    summary = _last_json(capsys)["video"]
    assert summary["frames"] == FRAMES and summary["fps"] == pytest.approx(FPS)
    assert (summary["width"], summary["height"], summary["path"]) == (96, 48, str(video))
    frames = iio.imread(video, index=None)
    assert frames.shape == (FRAMES, 48, 96, 3)
    with Image.open(video) as gif:  # 30 fps: 30/40 ms frames, 33.3 ms on average
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
    np.testing.assert_allclose(np.cumsum(durations), np.arange(1, FRAMES + 1) * 1000 / FPS, atol=5)
    assert out.is_file()  # the trajectory is written as without --video


def test_video_fps_shows_the_command_in_force(recording, tmp_path, capsys):
    video = tmp_path / "slow.gif"
    argv = ["retarget", str(recording), "--robot", "nao", "--out", str(tmp_path / "w.npz"),
            "--video", str(video), "--video-size", "64x32", "--video-fps", "10", "--json"]  # fmt: skip
    assert main(argv) == 0
    # 12 frames at 30 Hz span 0.367 s: video frames at 0, 0.1, 0.2, 0.3 s, still in real time
    assert _last_json(capsys)["video"]["frames"] == 4
    assert iio.imread(video, index=None).shape == (4, 32, 64, 3)


def test_mp4_frame_count_size_and_rate(recording, tmp_path, capsys):
    video = tmp_path / "wave.mp4"
    argv = ["retarget", str(recording), "--robot", "nao", "--out", str(tmp_path / "w.csv"),
            "--video", str(video), "--video-size", "96x48", "--timing", "step"]  # fmt: skip
    assert main(argv) == 0
    assert "12 frames, 96x48 at 20 fps" in capsys.readouterr().out
    frames = iio.imread(video, index=None, plugin="FFMPEG")
    assert frames.shape == (FRAMES, 48, 96, 3)
    assert iio.immeta(video, plugin="FFMPEG")["fps"] == pytest.approx(20.0)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--video", "clip.avi"],
            "--video: clip.avi: unknown video format '.avi' (use .mp4, .gif)",
        ),
        (["--video", "clip"], "unknown video format '(none)'"),
        (["--video", "c.gif", "--video-size", "640"], "--video-size: expected WIDTHxHEIGHT"),
        (["--video", "c.gif", "--video-size", "641x360"], "--video-size: the width must be even"),
        (["--video", "c.gif", "--video-fps", "0"], "--video-fps: must be a positive number"),
    ],
)
def test_bad_video_options_fail_before_any_work(tmp_path, capsys, extra, message):
    out = tmp_path / "never.csv"
    # the input does not exist either: the video options are checked first
    status = main(["retarget", str(tmp_path / "missing.npy"), "--robot", "nao", "--out",
                   str(out), *extra])  # fmt: skip
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith("c3po: error: ") and message in err
    assert not out.exists()


def test_bad_extension_exits_2_from_the_shell(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "c3po.cli", "retarget", "x.npy", "--robot", "nao", "--out",
         str(tmp_path / "x.csv"), "--video", "x.webm"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "c3po: error: --video: x.webm: unknown video format '.webm' (use .mp4, .gif)"
    )


def test_mp4_without_the_ffmpeg_plugin_is_a_one_line_error(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "imageio_ffmpeg" else real(name, *a),
    )
    with pytest.raises(
        C3POError, match=r"needs imageio's ffmpeg plugin: pip install imageio-ffmpeg"
    ):
        check_video("v.mp4", (64, 32), None)
    assert check_video("v.gif", (64, 32), None) == ".gif"  # a GIF needs only Pillow


def test_mp4_needs_an_even_height():  # imageio-ffmpeg comes with the dev extra
    with pytest.raises(C3POError, match="an .mp4 needs an even height"):
        check_video("v.mp4", parse_size("64x33"), None)
    assert parse_size("64X33") == (64, 33)


# ------------------------------------------------------------------------------ timing, rewards


def test_video_rows_hold_each_command_until_the_next():
    time = 0.5 + np.arange(7) / 30.0
    rows, times = video_rows(time, trajectory_rate(time))
    np.testing.assert_array_equal(rows, np.arange(7))
    np.testing.assert_allclose(times, time)
    rows, times = video_rows(time, 10.0)
    np.testing.assert_array_equal(rows, [0, 3, 6])
    rows, _ = video_rows(time, 60.0)
    np.testing.assert_array_equal(rows, np.repeat(np.arange(7), 2)[:13])
    assert video_rows(np.array([2.0]), 30.0)[0].tolist() == [0]
    assert trajectory_rate(np.array([0.0])) == pytest.approx(20.0)  # one row: the control rate


def test_gif_durations_keep_real_time():
    d = gif_durations(30, 30.0)
    assert set(d) == {30, 40} and sum(d) == 1000
    assert gif_durations(3, 10.0) == [100, 100, 100]


def test_frame_rewards_are_eq_6_7_of_the_shown_pose(nao, aligned):
    q = nao.random_q(FRAMES, generator=torch.Generator().manual_seed(1)).numpy()
    got = frame_rewards_of(nao, q, aligned)
    kp = nao.keypoints(torch.from_numpy(q).double()).numpy()
    sk = aligned[:, list(ARM_KEYPOINTS)].astype(np.float64)
    want = np.zeros(FRAMES)
    for base, tip in ((0, 1), (1, 2), (3, 4), (4, 5)):  # LS-LE, LE-LW, RS-RE, RE-RW
        a, b = sk[:, tip] - sk[:, base], kp[:, tip] - kp[:, base]
        cos = (a * b).sum(-1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
        want += np.exp(-2.0 * np.arccos(np.clip(cos, -1.0, 1.0))) / 4.0
    np.testing.assert_allclose(got, want, atol=1e-5)
    assert got.std() > 0.01  # random poses: rewards that differ from frame to frame


# ------------------------------------------------------------------------------ the panes


@pytest.fixture(scope="module")
def panes(nao, aligned):
    p = SideBySide(nao, aligned, (192, 120))
    yield p
    p.close()


def test_skeleton_is_placed_in_the_robot_torso_frame_at_its_arm_length(nao, aligned, panes):
    place = panes.placement
    world = place.world(aligned)
    kp = world[:, list(ARM_KEYPOINTS)]
    arm = np.linalg.norm(kp[:, [1, 2, 4, 5]] - kp[:, [0, 1, 3, 4]], axis=-1).sum(-1) / 2
    robot_kp = nao.keypoints(nao.rest).numpy().astype(np.float64)
    robot_arm = np.linalg.norm(robot_kp[[1, 2, 4, 5]] - robot_kp[[0, 1, 3, 4]], axis=-1).sum() / 2
    assert np.median(arm) == pytest.approx(robot_arm, rel=1e-6)
    torso = panes.renderer.data.xpos[nao.torso_body]
    mid_world = np.median((kp[:, 0] + kp[:, 3]) / 2, axis=0)
    np.testing.assert_allclose(mid_world, torso + (robot_kp[0] + robot_kp[3]) / 2, atol=1e-6)
    # directions are kept: one scale, a rotation and a shift
    assert isinstance(place, SkeletonPlacement) and place.scale > 0


def test_robot_pane_follows_the_joints(nao, panes):
    rest = nao.rest.numpy()
    raised = rest.copy()
    raised[nao.joint_names.index("LShoulderPitch")] = -1.5  # the left arm up, forward
    a, b = panes.robot_pane(rest), panes.robot_pane(raised)
    assert a.shape == (120, 96, 3) and a.dtype == np.uint8
    assert np.array_equal(a, panes.robot_pane(rest))  # deterministic
    changed = np.abs(a.astype(int) - b.astype(int)).sum(-1) > 30
    assert changed.mean() > 0.01


def test_skeleton_pane_draws_the_bones_where_the_joints_project(aligned, panes):
    stage = panes.skeleton_pane(None)
    image = panes.skeleton_pane(aligned[0])
    world = panes.placement.world(aligned[0])
    pix = np.round(panes.renderer.project(world)).astype(int)
    h, w = image.shape[:2]
    inside = (pix[:, 0] >= 0) & (pix[:, 0] < w) & (pix[:, 1] >= panes.band_height) & (pix[:, 1] < h)
    assert inside.sum() >= 20  # the standing figure is in view
    drawn = np.abs(image.astype(int) - stage.astype(int)).sum(-1) > 30
    hits = drawn[pix[inside, 1], pix[inside, 0]]
    assert hits.mean() > 0.9
    assert drawn.mean() < 0.2  # a stick figure, not a filled pane
    # far from every joint the pane is the empty stage (no robot drawn there)
    far = np.ones((h, w), bool)
    for c, r in pix:
        far[max(r - 12, 0) : r + 13, max(c - 12, 0) : c + 13] = False
    assert not drawn[far].any()
    # the performer's left arm blue, the right red, as `c3po data show` draws them
    for side, channel in (("Left", 2), ("Right", 0)):
        mid = (world[JOINT["Shoulder" + side]] + world[JOINT["Elbow" + side]]) / 2
        c, r = np.round(panes.renderer.project(mid)).astype(int)
        rgb = image[r, c].astype(int)
        assert rgb[channel] > rgb[2 - channel] + 40, (side, rgb)
    assert len(BONES) == 24


def test_reward_and_time_are_written_in_their_own_bands(nao, aligned, panes):
    q = nao.rest.numpy()
    f1 = panes.frame(aligned[0], q, 0.0, 0.25, "nao analytic")
    f2 = panes.frame(aligned[0], q, 0.0, 0.75, "nao analytic")
    f3 = panes.frame(aligned[0], q, 1.0, 0.25, "nao analytic")
    assert f1.shape == (120, 192, 3)
    assert _changed(_crop(f1, panes.reward_box), _crop(f2, panes.reward_box)) >= 5  # 0.250/0.750
    assert np.array_equal(_crop(f1, panes.reward_box), _crop(f3, panes.reward_box))
    assert _changed(_crop(f1, panes.time_box), _crop(f3, panes.time_box)) >= 5
    assert np.array_equal(_crop(f1, panes.time_box), _crop(f2, panes.time_box))
    # below the bands the frame is the two panes themselves
    below = slice(panes.band_height, None)
    left = panes.skeleton_pane(aligned[0])
    assert np.array_equal(f1[below, :96], left[below])
    assert np.array_equal(f1[below, 96:], panes.robot_pane(q)[below])


def test_video_frames_with_different_rewards_differ_in_the_reward_band(nao, recording, tmp_path):
    from c3po.data.recording import read_recording
    from c3po.deploy.retarget import load_method, retarget_recording
    from c3po.deploy.video import write_video

    name, method = load_method("ik", nao, None)
    traj = retarget_recording(read_recording(recording), nao, method, name)
    traj.q[1] = nao.rest.numpy()  # frame 1 at rest: another reward than frame 0's
    traj.q[2], traj.skeleton[2] = traj.q[0], traj.skeleton[0]  # frame 2: frame 0's reward
    rewards = frame_rewards_of(nao, traj.q, traj.skeleton)
    assert abs(rewards[0] - rewards[1]) > 0.01 and rewards[0] == rewards[2]
    result = write_video(traj, nao, tmp_path / "r.gif", (192, 120))
    frames = iio.imread(result.path, index=None)
    p = SideBySide(nao, traj.skeleton, (192, 120))
    try:
        box = p.reward_box
    finally:
        p.close()
    assert _changed(_crop(frames[0], box), _crop(frames[2], box)) == 0
    assert _changed(_crop(frames[0], box), _crop(frames[1], box)) >= 5


def test_render_scene_without_the_robot_keeps_only_the_floor(nao, panes):
    renderer = panes.renderer
    with_robot = renderer.render_scene(None)
    kp = nao.keypoints(torch.zeros(nao.n)).double().numpy()  # qpos0 is the zero command
    torso = renderer.data.xpos[nao.torso_body]
    rot = renderer.data.xmat[nao.torso_body].reshape(3, 3)
    pix = np.round(renderer.project(torso + kp @ rot.T)).astype(int)
    stage = renderer.render_scene(None, robot=False)
    gone = np.abs(with_robot.astype(int) - stage.astype(int)).sum(-1) > 30
    assert gone[pix[:, 1], pix[:, 0]].all()  # the robot's shoulders, elbows, wrists vanish
    assert 0.02 < gone.mean() < 0.5
    corner = (slice(-4, None), slice(0, 4))  # the floor in the near corner stays
    assert np.array_equal(with_robot[corner], stage[corner])


def _red(band: np.ndarray) -> float:
    """Share of a band's pixels that are red (the bridged mark)."""
    rgb = band.astype(int)
    return float(((rgb[..., 0] > 120) & (rgb[..., 1] < 70) & (rgb[..., 2] < 70)).mean())


def test_a_bridged_frame_is_marked_in_red_with_a_label(nao, aligned):
    from c3po.deploy.video import BRIDGED_LABEL

    q = nao.rest.numpy()
    p = SideBySide(nao, aligned, (640, 360))
    try:
        plain = p.frame(aligned[0], q, 0.0, 0.5, "nao analytic")
        marked = p.frame(aligned[0], q, 0.0, 0.5, "nao analytic", bridged=True)
        box = p.time_box
        assert _red(_crop(plain, box)) == 0.0 and _red(_crop(marked, box)) > 0.5
        # the label is written: more light text pixels than the time alone
        light = [(_crop(f, box).min(-1) > 200).sum() for f in (plain, marked)]
        assert light[1] > 2 * light[0] > 0
        assert p._font.getlength(f"t = 0.00 s  {BRIDGED_LABEL}") < 320  # it fits a 320 px pane
        # the rest of the frame is the same
        assert np.array_equal(_crop(plain, p.reward_box), _crop(marked, p.reward_box))
        below = slice(p.band_height, None)
        assert np.array_equal(plain[below], marked[below])
    finally:
        p.close()


def test_the_video_marks_the_bridged_frames_of_a_recording(nao, tmp_path, capsys):
    joints = motion(FRAMES, seed=3)
    joints[4:7] = 0.0  # the tracker lost the body for three frames
    np.save(tmp_path / "lost.npy", joints)
    video = tmp_path / "lost.gif"
    argv = ["retarget", str(tmp_path / "lost.npy"), "--robot", "nao", "--method", "analytic",
            "--out", str(tmp_path / "lost.npz"), "--video", str(video), "--video-size", "192x120",
            "--json"]  # fmt: skip
    assert main(argv) == 0
    assert _last_json(capsys)["bridged"]["frames"] == 3
    frames = iio.imread(video, index=None)
    p = SideBySide(nao, align(joints[:1]).astype(np.float32), (192, 120))
    try:
        box = p.time_box
    finally:
        p.close()
    red = [_red(_crop(f, box)) > 0.5 for f in frames]
    assert [k for k, r in enumerate(red) if r] == [4, 5, 6]
