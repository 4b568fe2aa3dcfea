"""Recordings to robot-ready joint trajectories: the library behind ``c3po retarget``.

A recording (an NTU ``.skeleton`` file, or a ``.npy`` / ``.csv`` of camera-space joints) is
read (:func:`read_recording`), aligned to the torso frame with the same function and precision
as the prepared datasets (:func:`c3po.data.align.align`, paper Eq. 4-5), given to a retargeting
method of the evaluation registry (:func:`c3po.evaluate.methods.build_method`), clamped to the
joint limits and time-stamped (:func:`retarget_recording`); :func:`write_trajectory` writes the
result as CSV (Baxter: the SDK's joint-trajectory file playback layout), ``.npz`` or NAOqi JSON.
docs/retarget.md describes every format.

Timing (``timing``):

- ``input`` (default): one command per input frame, stamped at the input rate (frame ``k`` at
  ``k / fps``; NTU: 30 Hz): the robot moves at the performer's speed, and the commands are the
  very ones ``c3po eval`` scores on those frames (the prepared data keeps every 30 Hz frame and
  plays it as one control step; nothing is resampled there);
- ``control``: the camera-space joints resampled to the 20 Hz control rate
  (:data:`c3po.data.skeleton.CONTROL_DT`) by linear interpolation, one command per 50 ms: real
  time at the robot's control step, the step a closed-loop method's servo simulation assumes;
- ``step``: one command per input frame, stamped every 50 ms: the timing of the paper's
  simulators (each frame one 50 ms step, as training and ``c3po eval`` play them), 1.5x slower
  than the performer at 30 Hz.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import time as _time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from c3po.data.skeleton import CONTROL_DT, FPS, NUM_JOINTS
from c3po.utils.errors import C3POError, InputFileError

if TYPE_CHECKING:
    import torch

    from c3po.baselines.base import Method
    from c3po.evaluate.runs import RunInfo

INPUT_SUFFIXES: tuple[str, ...] = (".skeleton", ".npy", ".csv")
OUTPUT_SUFFIXES: tuple[str, ...] = (".csv", ".npz", ".json")
TIMINGS: tuple[str, ...] = ("input", "control", "step")
#: Robots whose controller is NAOqi (``.json`` output: ``ALMotion.angleInterpolation``).
NAOQI_ROBOTS: tuple[str, ...] = ("nao", "pepper")
#: Extra columns the Baxter SDK's joint-trajectory file playback requires after the arm joints:
#: the grippers' positions in percent (0 closed, 100 open). They are not retargeted: open.
BAXTER_GRIPPERS: tuple[str, ...] = ("left_gripper", "right_gripper")
BAXTER_GRIPPER_OPEN = 100.0
#: Time of the first keyframe of a NAOqi ``.json`` by default: NAOqi needs times > 0, and the
#: robot travels from wherever it stands to the first pose within that time.
NAOQI_START_S = 1.0
CSV_COLUMNS = NUM_JOINTS * 3


# --------------------------------------------------------------------------------------------
# Reading recordings


@dataclass
class Recording:
    """Camera-space joints of one performer, in temporal order.

    ``joints``: float64 ``[T, 25, 3]`` (metres, Kinect camera space, NTU joint order);
    ``frames``: float64 ``[T]``, the position of each row in the source (frame index; fractional
    after resampling); ``fps``: the source's frame rate; ``source``: what was read.
    """

    joints: np.ndarray
    frames: np.ndarray
    fps: float
    source: str

    def __len__(self) -> int:
        return len(self.joints)


def read_recording(path: str | os.PathLike, fps: float = FPS, body: int | None = None) -> Recording:
    """Read a ``.skeleton``, ``.npy`` or ``.csv`` recording (chosen by the suffix).

    ``body``: for ``.skeleton`` files, the 0-based index of the body to follow among the file's
    bodies in order of first appearance (None: the only body, else the main actor that
    ``c3po data prepare --main-actor`` picks). Leading and trailing frames without that body
    are dropped; a frame without it in between is an error (nothing to retarget there).
    """
    path = Path(path)
    if not math.isfinite(fps) or fps <= 0:
        raise C3POError(f"--fps: must be a positive number, got {fps}")
    suffix = path.suffix.lower()
    if suffix not in INPUT_SUFFIXES:
        raise InputFileError(
            path, f"unknown recording type {suffix or '(none)'!r} (use {', '.join(INPUT_SUFFIXES)})"
        )
    if not path.is_file():
        raise InputFileError(path, "no such file")
    if body is not None and suffix != ".skeleton":
        raise C3POError(f"--body: only .skeleton files hold several bodies, not {path.name}")
    if suffix == ".skeleton":
        joints, frames = _skeleton_joints(path, body)
    elif suffix == ".npy":
        joints = _npy_joints(path)
        frames = np.arange(len(joints), dtype=np.float64)
    else:
        joints = read_joints_csv(path)
        frames = np.arange(len(joints), dtype=np.float64)
    if len(joints) == 0:
        raise InputFileError(path, "holds no frame")
    return Recording(joints, frames, float(fps), str(path))


def _skeleton_joints(path: Path, body: int | None) -> tuple[np.ndarray, np.ndarray]:
    from c3po.data.ntu import body_positions, read_skeleton
    from c3po.data.refine import RefineResult, select_main_actor, select_single_body

    sk = read_skeleton(path)
    if body is not None:
        chosen: Any = _select_body(sk, body, path)
    else:
        counts = sk.body_counts()
        chosen = select_main_actor(sk) if (counts > 1).any() else select_single_body(sk)
    if isinstance(chosen, RefineResult):
        hint = " (choose a body with --body K)" if chosen.reason == "multi_body" else ""
        raise InputFileError(path, f"{chosen.detail}{hint}")
    frames, slot = chosen
    return body_positions(sk, frames, slot), frames.astype(np.float64)


def _select_body(sk: Any, body: int, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(frames, slots) of the ``body``-th body (by first appearance) of a skeleton file."""
    order: list[int] = []
    where: dict[int, list[tuple[int, int]]] = {}
    for f, bodies in enumerate(sk.frames):
        for s, b in enumerate(bodies):
            if b.body_id not in where:
                order.append(b.body_id)
                where[b.body_id] = []
            where[b.body_id].append((f, s))
    if not 0 <= body < len(order):
        raise C3POError(
            f"--body: {path.name} holds {len(order)} body(ies) (K = 0..{len(order) - 1}), "
            f"got {body}"
        )
    seen = where[order[body]]
    frames = np.array([f for f, _ in seen], dtype=np.int64)
    missing = np.flatnonzero(np.diff(frames) != 1)
    if missing.size:
        gap = int(frames[missing[0]]) + 1
        raise InputFileError(path, f"body {body} is missing in frame {gap + 1}")
    return frames, np.array([s for _, s in seen], dtype=np.int64)


def _npy_joints(path: Path) -> np.ndarray:
    try:
        arr = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise InputFileError(path, f"not a .npy array: {' '.join(str(exc).split())}") from None
    if arr.ndim == 2 and arr.shape[1] == CSV_COLUMNS:
        arr = arr.reshape(len(arr), NUM_JOINTS, 3)
    if arr.ndim != 3 or arr.shape[1:] != (NUM_JOINTS, 3):
        raise InputFileError(path, f"shape {arr.shape}, expected (T, 25, 3) or (T, 75)")
    if not np.issubdtype(arr.dtype, np.number):
        raise InputFileError(path, f"dtype {arr.dtype} is not numeric")
    arr = arr.astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(arr).reshape(len(arr), -1).all(-1))
    if bad.size:
        raise InputFileError(path, f"frame {int(bad[0])} holds NaN or inf")
    return arr


def read_joints_csv(path: str | os.PathLike) -> np.ndarray:
    """Camera-space joints ``[T, 25, 3]`` of a CSV recording (docs/retarget.md).

    One frame per line: 75 comma-separated numbers, ``x, y, z`` of each joint in NTU order
    (SpineBase x, y, z, SpineMid x, y, z, ...); an optional first line of column names (any
    line 1 that is not all numbers) is skipped, blank lines are ignored.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(path, f"cannot read: {exc}") from None
    rows = []
    for number, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not row or all(not cell.strip() for cell in row):
            continue
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            if number == 1:
                continue  # the header
            col = next(k for k, c in enumerate(row) if not _is_float(c))
            raise InputFileError(
                path, f"column {col + 1}: not a number: {row[col].strip()[:30]!r}", line=number
            ) from None
        if len(values) != CSV_COLUMNS:
            raise InputFileError(
                path, f"{len(values)} values, expected {CSV_COLUMNS} (x,y,z of 25 joints)",
                line=number,
            )  # fmt: skip
        if not all(math.isfinite(v) for v in values):
            raise InputFileError(path, "non-finite value", line=number)
        rows.append(values)
    return np.asarray(rows, dtype=np.float64).reshape(len(rows), NUM_JOINTS, 3)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def resample(rec: Recording, dt: float = CONTROL_DT) -> Recording:
    """``rec`` linearly interpolated in camera space at ``t = 0, dt, 2 dt, ...`` (its length)."""
    duration = (len(rec) - 1) / rec.fps
    steps = int(math.floor(duration / dt + 1e-9)) + 1
    pos = np.arange(steps) * dt * rec.fps  # fractional row index
    lo = np.minimum(np.floor(pos).astype(np.int64), len(rec) - 1)
    hi = np.minimum(lo + 1, len(rec) - 1)
    w = (pos - lo)[:, None, None]
    joints = (1.0 - w) * rec.joints[lo] + w * rec.joints[hi]
    frames = rec.frames[0] + pos
    return Recording(joints, frames, 1.0 / dt, rec.source)


# --------------------------------------------------------------------------------------------
# Retargeting


@dataclass
class Trajectory:
    """Joint commands over time, ready for a robot.

    ``time`` float64 ``[T]`` seconds; ``q`` float32 ``[T, n]`` in the robot's joint order
    (radians; NAO/Pepper hands: the fraction open, 0..1, as NAOqi takes them), within the
    limits; ``frames`` float64 ``[T]``, the source frame each row stands for; ``skeleton``
    float32 ``[T, 25, 3]``, the aligned skeleton (torso frame, paper Eq. 4-5) each row was
    retargeted from (what ``--video`` draws and scores).
    """

    time: np.ndarray
    q: np.ndarray
    frames: np.ndarray
    joint_names: list[str]
    units: list[str]
    robot: str
    method: str
    source: str
    timing: str
    seconds: float = 0.0  # processing time (alignment, method, clamping)
    skeleton: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.time)


def default_method(robot: Any, run: RunInfo | None) -> str:
    """``policy`` with a run, else ``pretrained`` where a policy ships for the robot
    (:mod:`c3po.policies.pretrained`), else ``analytic`` where the robot has a closed form, else ``ik``."""
    from c3po.baselines.analytic import has_closed_form
    from c3po.evaluate.methods import has_pretrained

    if run is not None:
        return "policy"
    if has_pretrained(robot):
        return "pretrained"
    return "analytic" if has_closed_form(robot) else "ik"


def load_method(name: str | None, robot: Any, run: str | os.PathLike | None) -> tuple[str, Method]:
    """The method ``name`` (None: :func:`default_method`; ``policy`` without a run: the
    pretrained one, :func:`c3po.evaluate.methods.policy_name`) built for ``robot`` and ``run``."""
    from c3po.evaluate.methods import build_method, policy_name
    from c3po.evaluate.runs import read_run

    info = read_run(run) if run is not None else None
    name = name or default_method(robot, info)
    if name == "policy":
        name = policy_name(robot, info)
    return name, build_method(name, robot, info)


def policy_source(method: Method, run: str | os.PathLike | None) -> dict[str, Any] | None:
    """Which policy ``method`` is, for the commands' output: the pretrained file and its
    provenance (:func:`c3po.policies.pretrained.load_pretrained`), ``{"run": DIR}`` for a run's
    policy, None for a method that is no learned policy."""
    pretrained = getattr(method, "pretrained", None)
    if pretrained is not None:
        return dict(pretrained)
    if method.name == "policy" and run is not None:
        return {"run": str(run)}
    return None


def check_low_pass(alpha: float | None) -> float | None:
    """``alpha`` of the command filter (``--lowpass``), checked as the evaluation checks it."""
    from c3po.evaluate.protocol import check_low_pass as check

    return check(alpha, "--lowpass")


def commands_for(
    method: Method, robot: Any, aligned: torch.Tensor, low_pass: float | None = None
) -> torch.Tensor:
    """Clamped joint commands ``[T, n]`` of ``method`` for aligned skeletons ``[T, 25, 3]``.

    An open-loop method sees the whole sequence (after one reset); a closed-loop one is played
    frame by frame through the servo simulator and fed its measured state
    (:func:`c3po.evaluate.scoring.rollout`). ``low_pass``: the ``alpha`` of the 0.9/0.1-style
    command filter, applied before clamping, exactly as ``c3po eval --low-pass``.
    """
    from c3po.evaluate.scoring import rollout

    sim = "servo" if getattr(method, "closed_loop", False) else "kinematic"
    _, sent, _, _, _ = rollout(method, robot, aligned, sim, low_pass, latency_frames=0)
    return robot.clamp(sent.float())


def retarget_recording(
    rec: Recording,
    robot: Any,
    method: Method,
    method_name: str,
    timing: str = "input",
    low_pass: float | None = None,
    start: float = 0.0,
) -> Trajectory:
    """Align ``rec``, run ``method`` and time-stamp the commands (module docstring: ``timing``).

    ``start``: the time of the first row, in seconds.
    """
    import torch

    from c3po.data.align import align

    if timing not in TIMINGS:
        raise C3POError(f"--timing: expected {', '.join(TIMINGS)}, got {timing!r}")
    if not math.isfinite(start) or start < 0:
        raise C3POError(f"--start: must be a time >= 0 in seconds, got {start}")
    check_low_pass(low_pass)
    if timing == "control":
        rec = resample(rec)
    tic = _time.perf_counter()
    aligned = torch.from_numpy(align(rec.joints).astype(np.float32))  # as c3po data prepare
    q = commands_for(method, robot, aligned, low_pass)
    seconds = _time.perf_counter() - tic
    if timing == "input":
        stamps = (rec.frames - rec.frames[0]) / rec.fps
    else:  # control (resampled at 50 ms) and step (one frame per 50 ms)
        stamps = np.arange(len(rec), dtype=np.float64) * CONTROL_DT
    return Trajectory(
        time=start + stamps,
        q=q.numpy().astype(np.float32),
        frames=rec.frames.copy(),
        joint_names=list(robot.joint_names),
        units=list(robot.units),
        robot=robot.name,
        method=method_name,
        source=rec.source,
        timing=timing,
        seconds=seconds,
        skeleton=aligned.numpy(),
    )


# --------------------------------------------------------------------------------------------
# Writing trajectories


def check_output(path: str | os.PathLike, robot: Any) -> str:
    """The suffix of ``--out`` if it is a format this robot can be given, else a one-line error."""
    suffix = Path(path).suffix.lower()
    if suffix not in OUTPUT_SUFFIXES:
        raise C3POError(
            f"--out: {path}: unknown format {suffix or '(none)'!r} (use {', '.join(OUTPUT_SUFFIXES)})"
        )
    if suffix == ".json" and robot.name not in NAOQI_ROBOTS:
        raise C3POError(
            f"--out: {path}: .json is NAOqi's angleInterpolation format ({', '.join(NAOQI_ROBOTS)}"
            f" only); use .csv or .npz for {robot.name}"
        )
    return suffix


def csv_columns(traj: Trajectory) -> list[str]:
    """The CSV header: ``time``, the joints, and for Baxter the gripper columns."""
    extra = list(BAXTER_GRIPPERS) if traj.robot == "baxter" else []
    return ["time", *traj.joint_names, *extra]


def format_csv(traj: Trajectory) -> str:
    """The CSV text: a header line, then one line per command, comma-separated, no spaces.

    Times with microsecond precision; joints at float32 round-trip precision (9 digits).
    """
    extra = [f"{BAXTER_GRIPPER_OPEN:g}"] * (len(csv_columns(traj)) - 1 - len(traj.joint_names))
    lines = [",".join(csv_columns(traj))]
    for t, row in zip(traj.time.tolist(), traj.q.tolist(), strict=True):
        lines.append(",".join([f"{t:.6f}", *(f"{v:.9g}" for v in row), *extra]))
    return "\n".join(lines) + "\n"


def naoqi_json(traj: Trajectory) -> dict[str, Any]:
    """The arguments of ``ALMotion.angleInterpolation(names, angleLists, timeLists, True)``."""
    times = [round(t, 6) for t in traj.time.tolist()]
    if not times or times[0] <= 0 or any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise C3POError("NAOqi needs strictly increasing times > 0 (give --start > 0)")
    return {
        "names": list(traj.joint_names),
        "angleLists": [[float(v) for v in col] for col in traj.q.T.tolist()],
        "timeLists": [list(times) for _ in traj.joint_names],
        "isAbsolute": True,
    }


def write_trajectory(traj: Trajectory, out: str | os.PathLike) -> Path:
    """Write ``traj`` to ``out`` (atomically), in the format its suffix names."""
    from c3po.data.prepare import save_npz
    from c3po.utils.atomic import write_text

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix == ".csv":
        write_text(out, format_csv(traj))
    elif suffix == ".json":
        write_text(out, json.dumps(naoqi_json(traj)) + "\n")
    elif suffix == ".npz":
        save_npz(
            out,
            {
                "time": traj.time.astype(np.float64),
                "q": traj.q.astype(np.float32),
                "joint_names": np.array(traj.joint_names),
                "units": np.array(traj.units),
                "frame": traj.frames.astype(np.float64),
                "robot": np.array(traj.robot),
                "method": np.array(traj.method),
                "source": np.array(traj.source),
                "timing": np.array(traj.timing),
            },
        )
    else:
        raise C3POError(f"--out: {out}: unknown format {suffix!r}")
    return out


def read_trajectory_csv(path: str | os.PathLike) -> tuple[np.ndarray, list[str], np.ndarray]:
    """``(time [T], column names, values [T, k])`` of a CSV written by :func:`write_trajectory`."""
    with open(path, encoding="utf-8", newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], np.asarray(rows[1:], dtype=np.float64)
    return body[:, 0], header[1:], body[:, 1:]
