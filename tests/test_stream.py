"""``c3po stream``: JSON lines in, joint angles out, bad lines reported and skipped."""

from __future__ import annotations

import io
import json
import subprocess
import sys

import numpy as np
import pytest
import torch
from skeleton_fixtures import motion

from c3po.baselines.base import Method
from c3po.data.align import align
from c3po.deploy.retarget import commands_for, load_method
from c3po.deploy.stream import FrameError, LiveRetargeter, parse_frame, run_stream
from c3po.robots import load_robot

BAD_LINES = {
    7: "not json at all",
    30: json.dumps([[0.0, 0.0, 0.0]] * 24),  # 24 joints
    61: json.dumps({"frame": 3}),  # no "joints"
    100: json.dumps([[0.0, 0.0]] * 25),  # a joint of two values
    150: '{"joints": [' + ",".join(["[NaN, 0, 0]"] * 25) + "]}",
    222: json.dumps("twenty-five joints"),
}


def _lines(joints: np.ndarray) -> tuple[list[str], list[int]]:
    """300 input lines: the frames of ``joints`` in the three accepted shapes, some bad."""
    lines, good, k = [], [], 0
    for number in range(1, 301):
        if number in BAD_LINES:
            lines.append(BAD_LINES[number])
            continue
        frame = joints[k].tolist()
        shape = k % 3
        if shape == 0:
            lines.append(json.dumps(frame))
        elif shape == 1:
            lines.append(json.dumps({"joints": frame, "time": k}))
        else:
            lines.append(json.dumps(np.asarray(frame).reshape(-1).tolist()))
        good.append(number)
        k += 1
    return lines, good


def test_subprocess_answers_every_valid_line_in_order():
    robot = load_robot("nao")
    joints = motion(300, seed=4)
    lines, good = _lines(joints)
    proc = subprocess.run(
        [sys.executable, "-m", "c3po", "stream", "--robot", "nao", "--latency"],
        input="\n".join(lines) + "\n",
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    out = [json.loads(line) for line in proc.stdout.splitlines()]
    assert [o["t"] for o in out] == list(range(len(good)))
    assert [o["line"] for o in out] == good
    assert all(list(o["q"]) == robot.joint_names for o in out)
    assert all(o["ms"] >= 0 for o in out)
    err = proc.stderr.strip().splitlines()
    reported = [line for line in err if line.startswith("<stdin>:")]
    assert [int(line.split(":")[1]) for line in reported] == sorted(BAD_LINES)
    assert all(line.endswith("(skipped)") for line in reported)
    assert f"{len(good)} frames answered, {len(BAD_LINES)} bad line(s)" in err[-1]
    # the same commands as retargeting the whole recording (the default: the pretrained
    # policy, its frame history carried over)
    name, method = load_method(None, robot, None)
    expected = commands_for(
        method, robot, torch.from_numpy(align(joints[: len(good)]).astype(np.float32))
    )
    got = np.array([[o["q"][n] for n in robot.joint_names] for o in out])
    np.testing.assert_allclose(got, expected.numpy(), atol=2e-6)
    lim = robot.limits.numpy()
    assert np.all(got >= lim[:, 0] - 1e-6) and np.all(got <= lim[:, 1] + 1e-6)


def test_empty_input_ends_cleanly():
    proc = subprocess.run(
        [sys.executable, "-m", "c3po", "stream", "--robot", "pepper", "--method", "ik"],
        input="", capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0 and proc.stdout == ""
    assert "0 frames answered, 0 bad line(s)" in proc.stderr


@pytest.mark.parametrize("lowpass", [None, 0.9])
def test_live_ik_matches_the_batch_commands(lowpass):
    """Frame by frame (IK warm-started from the previous frame) = the whole sequence at once."""
    robot = load_robot("baxter")
    joints = motion(25, seed=7)
    _, method = load_method("ik", robot, None)
    expected = commands_for(
        method, robot, torch.from_numpy(align(joints).astype(np.float32)), lowpass
    )
    _, live_method = load_method("ik", robot, None)
    stdin = io.StringIO("".join(json.dumps(f.tolist()) + "\n\n" for f in joints))
    stdout, stderr = io.StringIO(), io.StringIO()
    stats = run_stream(LiveRetargeter(live_method, robot, lowpass), stdin, stdout, stderr)
    assert stats.frames == 25 and stats.bad == [] and stderr.getvalue() == ""
    got = np.array([list(json.loads(s)["q"].values()) for s in stdout.getvalue().splitlines()])
    np.testing.assert_allclose(got, expected.numpy(), atol=1e-5)
    assert [json.loads(s)["line"] for s in stdout.getvalue().splitlines()][:2] == [1, 3]


def test_parse_frame_shapes_and_errors():
    frame = motion(1)[0]
    for text in (
        json.dumps(frame.tolist()),
        json.dumps({"joints": frame.tolist()}),
        json.dumps(frame.reshape(-1).tolist()),
    ):
        np.testing.assert_array_equal(parse_frame(text), frame)
    for text, message in (
        ("[1, 2", "not JSON"),
        ("[]", "expected 25 joints, got 0"),
        (json.dumps([[0, 0, True]] * 25), "joint 0 is not [x, y, z]"),
        ('{"joints": [' + ",".join(["[Infinity, 0, 0]"] * 25) + "]}", "Infinity is not"),
        ("null", "got NoneType"),
    ):
        with pytest.raises(FrameError, match=message.replace("[", r"\[")):
            parse_frame(text)


class Chase(Method):
    """Closed loop: move every joint a quarter of the way from the measured state to the
    analytic solution of the frame (so the command depends on q)."""

    name = "chase"
    closed_loop = True

    def __init__(self, robot):
        super().__init__(robot)
        from c3po.baselines import make_method

        self.inner = make_method("analytic", robot)

    def reset(self) -> None:
        self.inner.reset()

    def act(self, skeleton, q):
        return q + 0.25 * (self.inner(skeleton) - q)

    def solve(self, skeletons):
        raise AssertionError("a closed-loop method is never solved open loop")


def test_closed_loop_method_sees_the_servo_state_in_retarget_and_stream(monkeypatch, tmp_path):
    from c3po.cli import main
    from c3po.evaluate import methods
    from c3po.evaluate.scoring import closed_loop_rollout

    monkeypatch.setattr(methods, "_REGISTRY", dict(methods._REGISTRY))
    methods.register_method("chase", lambda robot, run: Chase(robot), "closed-loop test method")
    robot = load_robot("nao")
    joints = motion(30, seed=9)
    aligned = torch.from_numpy(align(joints).astype(np.float32))
    _, sent, _, _, _ = closed_loop_rollout(Chase(robot), robot, aligned, "servo", 0.5)
    expected = robot.clamp(sent).numpy()
    np.save(tmp_path / "rec.npy", joints)
    out = tmp_path / "chase.npz"
    args = ["retarget", str(tmp_path / "rec.npy"), "--robot", "nao", "--method", "chase",
            "--lowpass", "0.5", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    with np.load(out) as z:
        np.testing.assert_allclose(z["q"], expected, atol=1e-6)
    stdin = io.StringIO("".join(json.dumps(f.tolist()) + "\n" for f in joints))
    stdout = io.StringIO()
    run_stream(LiveRetargeter(Chase(robot), robot, 0.5), stdin, stdout, io.StringIO())
    got = np.array([list(json.loads(s)["q"].values()) for s in stdout.getvalue().splitlines()])
    np.testing.assert_allclose(got, expected, atol=2e-6)
    # open loop would differ: the servo lag is what the method reacts to
    assert not np.allclose(expected, Chase(robot).inner(aligned).numpy(), atol=1e-3)
