"""``c3po robots``: list, show, render, motion, keyframes; errors exit 2 with one line."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
from PIL import Image

from c3po.cli import main
from c3po.reference import reference_recordings
from c3po.robots import list_robots, load_robot
from c3po.robots.spec import parse_motions_yaml


def _run(capsys: pytest.CaptureFixture, *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_list(capsys: pytest.CaptureFixture) -> None:
    status, out, _ = _run(capsys, "robots", "list", "--json")
    assert status == 0
    rows = json.loads(out.strip().splitlines()[-1])["robots"]
    assert [r["name"] for r in rows] == list_robots()
    nao = next(r for r in rows if r["name"] == "nao")
    assert nao["joints"] == 14 and "NAO" in nao["title"]


def test_show_json(capsys: pytest.CaptureFixture, toy_robot_dir: Path) -> None:
    status, out, _ = _run(capsys, "robots", "show", str(toy_robot_dir), "--json")
    assert status == 0
    data = json.loads(out.strip().splitlines()[-1])
    robot = load_robot(toy_robot_dir)
    assert data["joint_names"] == robot.joint_names
    np.testing.assert_allclose(data["limits"], robot.limits.numpy(), atol=1e-6)
    assert data["keypoint_names"] == ["LS", "LE", "LW", "RS", "RE", "RW"]
    assert set(data["keypoints"]) == set(data["keypoint_names"])
    np.testing.assert_allclose(data["keypoints"]["LW"], [0.22, 0.1, 0.0], atol=1e-9)
    assert 0.5 < data["step_response_0p5rad"] < 0.75
    assert "RElbowYaw" in out  # the table before the JSON line


def test_render_png_with_pose(
    capsys: pytest.CaptureFixture, toy_robot_dir: Path, tmp_path: Path
) -> None:
    out_a, out_b = tmp_path / "a.png", tmp_path / "b.png"
    status, _, _ = _run(capsys, "robots", "render", str(toy_robot_dir), "--out", str(out_a),
                        "--width", "160", "--height", "120")  # fmt: skip
    assert status == 0
    status, _, _ = _run(capsys, "robots", "render", str(toy_robot_dir), "--out", str(out_b),
                        "--q", "RShoulderPitch=-80", "--q", "RElbowRoll=45", "--deg",
                        "--width", "160", "--height", "120")  # fmt: skip
    assert status == 0
    a, b = imageio.imread(out_a), imageio.imread(out_b)
    assert a.shape == (120, 160, 3) and np.abs(a.astype(int) - b.astype(int)).mean() > 0.5
    values = ",".join(["0"] * 11)
    assert _run(capsys, "robots", "render", str(toy_robot_dir), "--out", str(out_a),
                "--q", values, "--width", "80", "--height", "60")[0] == 0  # fmt: skip


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--q", "1,2"], "--q: expected 11 comma-separated values for toy"),
        (["--q", "Elbow=3"], "--q: unknown joint 'Elbow' for toy"),
        (["--q", "RHand=abc"], "--q: RHand: not a number"),
    ],
)
def test_render_bad_pose(
    capsys: pytest.CaptureFixture, toy_robot_dir: Path, tmp_path: Path, argv: list, message: str
) -> None:
    out = tmp_path / "x.png"
    status, _, err = _run(capsys, "robots", "render", str(toy_robot_dir), "--out", str(out), *argv)
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    ("command", "out", "argv", "message"),
    [
        ("render", "x.jpg", [], "--out: "),
        ("render", "x.png", ["--width", "0"], "--width: must be at least 1 pixel, got 0"),
        ("render", "x.png", ["--height", "-3"], "--height: must be at least 1 pixel, got -3"),
        ("motion", "x.png", ["--class", "hand_waving"], "expected a .gif file name"),
    ],
)
def test_bad_output_is_one_line_and_keeps_the_old_file(
    capsys: pytest.CaptureFixture,
    toy_robot_dir: Path,
    tmp_path: Path,
    command: str,
    out: str,
    argv: list,
    message: str,
) -> None:
    target = tmp_path / out
    target.write_bytes(b"previous")
    status, _, err = _run(
        capsys, "robots", command, str(toy_robot_dir), "--out", str(target), *argv
    )
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1
    assert target.read_bytes() == b"previous"


def test_render_larger_than_the_default_framebuffer(
    capsys: pytest.CaptureFixture, toy_robot_dir: Path, tmp_path: Path
) -> None:
    out = tmp_path / "wide.png"
    status, _, err = _run(capsys, "robots", "render", str(toy_robot_dir), "--out", str(out),
                          "--width", "800", "--height", "96")  # fmt: skip
    assert status == 0, err
    assert imageio.imread(out).shape == (96, 800, 3)


def test_motion_gif(capsys: pytest.CaptureFixture, toy_robot_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "wave.gif"
    status, stdout, _ = _run(capsys, "robots", "motion", str(toy_robot_dir), "--class",
                             "hand_waving", "--out", str(out), "--width", "96", "--height", "72")  # fmt: skip
    assert status == 0
    frames = imageio.mimread(out)
    recording = reference_recordings(load_robot(toy_robot_dir))["hand_waving"]
    assert frames[0].shape[:2] == (72, 96) and len(frames) > len(recording) // 2
    with Image.open(out) as gif:  # identical frames are merged; the playback time is kept
        total_ms = 0
        for index in range(gif.n_frames):
            gif.seek(index)
            total_ms += gif.info["duration"]
    assert total_ms == 50 * len(recording)
    assert "frames" in stdout
    # a class the folder's motions.yaml lacks is generated automatically
    out.unlink()
    status, _, _ = _run(capsys, "robots", "motion", str(toy_robot_dir), "--class", "salute",
                        "--out", str(out))  # fmt: skip
    assert status == 0 and out.stat().st_size > 0
    with pytest.raises(SystemExit) as exc:  # a usage error, as for every argparse choice
        main(["robots", "motion", str(toy_robot_dir), "--class", "dance", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1 and "invalid choice: 'dance'" in err[0]


def test_unknown_robot_exits_2(capsys: pytest.CaptureFixture) -> None:
    status, _, err = _run(capsys, "robots", "show", "r2d2")
    assert status == 2
    assert err.startswith("c3po: error: unknown robot 'r2d2' (available: ") and "nao" in err


def test_invalid_folder_exits_2(
    capsys: pytest.CaptureFixture, toy_robot_dir: Path, tmp_path: Path
) -> None:
    folder = tmp_path / "bad"
    folder.mkdir()
    for name in ("toy.xml", "motions.yaml"):
        (folder / name).write_text((toy_robot_dir / name).read_text())
    text = (toy_robot_dir / "robot.yaml").read_text().replace("LS: l_shoulder, ", "")
    (folder / "robot.yaml").write_text(text)
    status, _, err = _run(capsys, "robots", "show", str(folder))
    assert status == 2 and "keypoints: expected 6 entries LS, LE, LW, RS, RE, RW" in err


def test_keyframes_command_writes_motions(
    capsys: pytest.CaptureFixture, toy_robot_dir: Path, tmp_path: Path
) -> None:
    out = tmp_path / "motions.yaml"
    status, stdout, _ = _run(
        capsys, "robots", "keyframes", str(toy_robot_dir), "--out", str(out), "--json"
    )
    assert status == 0
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert set(summary["keyframes"]) == {"cheer_up", "hand_waving", "pointing", "wipe_face",
                                         "salute", "palms_together"}  # fmt: skip
    motions = parse_motions_yaml(out, load_robot(toy_robot_dir).joint_names)
    assert len(motions.classes["salute"]) == summary["keyframes"]["salute"]


def test_show_prints_hand_openings_as_fractions(capsys: pytest.CaptureFixture) -> None:
    status, out, _ = _run(capsys, "robots", "show", "nao", "--json")
    assert status == 0
    lines = out.strip().splitlines()
    rows = {line.split()[1]: line.split() for line in lines[2:16]}
    assert set(rows) == set(load_robot("nao").joint_names)
    for hand in ("LHand", "RHand"):  # opening fractions 0-1, not 0.0-57.3 "degrees"
        assert rows[hand][2:6] == ["hand", "0.00", "1.00", "fraction"]
    assert rows["LShoulderRoll"][2:6] == ["arm", "-18.0", "76.0", "deg"]
    data = json.loads(lines[-1])
    units = dict(zip(data["joint_names"], data["units"], strict=True))
    assert units["LHand"] == units["RHand"] == "fraction"
    assert {u for j, u in units.items() if not j.endswith("Hand")} == {"rad"}
    hand = data["joint_names"].index("LHand")
    assert data["limits"][hand] == [0.0, 1.0]


def test_pose_in_degrees_keeps_hand_openings(toy_robot_dir: Path) -> None:
    from c3po.commands.robots import parse_pose

    robot = load_robot(toy_robot_dir)
    q = parse_pose(robot, ["RElbowRoll=45", "RHand=0.5"], degrees=True)
    assert float(q[robot.joint_names.index("RElbowRoll")]) == pytest.approx(np.pi / 4)
    assert float(q[robot.joint_names.index("RHand")]) == pytest.approx(0.5)
    assert robot.units[robot.joint_names.index("RHand")] == "fraction"


def test_motion_help_lists_the_classes(capsys: pytest.CaptureFixture) -> None:
    from c3po.data.skeleton import CLASSES

    with pytest.raises(SystemExit) as exc:
        main(["robots", "motion", "--help"])
    assert exc.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert all(cls in text for cls in CLASSES)
