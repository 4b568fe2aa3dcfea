"""Side-by-side videos of a retargeted motion: the input skeleton beside the robot (``--video``).

Each video frame holds two panes of the same MuJoCo view (the camera of
:class:`c3po.robots.render.RobotRenderer`, rendered offscreen): on the left the aligned input
skeleton, the bones of the 25-joint NTU skeleton (:data:`c3po.data.skeleton.BONES`) drawn as
capsules and spheres; on the right the robot posed at the commanded joint values, the values
the trajectory file holds. The aligned skeleton lives in the torso frame of paper Eq. 4-5, which
is the robot's torso frame, so it is drawn there, in the robot's world, scaled by one factor per
recording so that its arms are as long as the robot's (the reward of Eq. 6-7 compares
directions only, so the scale changes nothing it measures) and shifted so that its mean
shoulder midpoint sits on the robot's. Each frame carries its time and its reward (Eq. 6-7 of
the shown pose against that frame's skeleton, :func:`c3po.objectives.metrics.frame_rewards`);
a frame whose skeleton was bridged over a tracking loss (``Trajectory.bridged``) has a red time
band that says ``tracking lost, bridged``.

Video time runs with the trajectory's time stamps: by default one video frame per command at
the trajectory's rate; another ``fps`` shows, at each video time, the command in force then
(the last one stamped at or before it), so the video still plays in real time.
``.mp4`` is written by imageio's ffmpeg plugin (``imageio-ffmpeg``, H.264), ``.gif`` by Pillow.
"""

from __future__ import annotations

import importlib.util
import math
import os
import time as _time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from c3po.data.skeleton import BONES, CONTROL_DT, JOINT_NAMES
from c3po.utils.errors import C3POError

if TYPE_CHECKING:
    import mujoco

    from c3po.deploy.retarget import Trajectory

VIDEO_SUFFIXES: tuple[str, ...] = (".mp4", ".gif")
#: Both panes together (each pane is half as wide).
DEFAULT_SIZE: tuple[int, int] = (640, 360)
MIN_SIZE: tuple[int, int] = (32, 16)
#: Multisample anti-aliasing of the video frames: none (MuJoCo's default of 4 doubles the time
#: of a frame on a software GL such as Mesa's llvmpipe).
VIDEO_SAMPLES = 0

# Colours as ``c3po data show`` draws skeletons: the performer's left blue, right red, centre grey.
_LEFT = np.array([0.12, 0.47, 0.71, 1.0], np.float32)
_RIGHT = np.array([0.84, 0.15, 0.16, 1.0], np.float32)
_MID = np.array([0.55, 0.55, 0.55, 1.0], np.float32)
_JOINT_RGBA = np.array([0.15, 0.15, 0.15, 1.0], np.float32)
# Radii as fractions of the robot's arm length (shoulder to wrist).
_BONE_RADIUS, _ARM_RADIUS, _JOINT_RADIUS = 0.04, 0.065, 0.07
_BAND_RGB, _TEXT_RGB = (24, 24, 24), (240, 240, 240)
#: A bridged frame (a tracking loss interpolated over): its time band turns red and says so.
_BRIDGED_RGB = (170, 24, 24)
BRIDGED_LABEL = "tracking lost, bridged"


# --------------------------------------------------------------------------------------------
# Checks (before any work)


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` as ``(W, H)`` pixels of the whole video (both panes); a one-line error else."""
    parts = text.lower().split("x")
    try:
        w, h = (int(p) for p in parts) if len(parts) == 2 else (0, 0)
    except ValueError:
        w, h = 0, 0
    if w < MIN_SIZE[0] or h < MIN_SIZE[1]:
        raise C3POError(
            f"--video-size: expected WIDTHxHEIGHT in pixels, at least "
            f"{MIN_SIZE[0]}x{MIN_SIZE[1]} (e.g. 640x360), got {text!r}"
        )
    if w % 2:
        raise C3POError(f"--video-size: the width must be even (two equal panes), got {w}")
    return w, h


def check_video(path: str | os.PathLike, size: tuple[int, int], fps: float | None) -> str:
    """The suffix of ``--video`` if this machine can write it at ``size``; a one-line error else.

    ``.mp4`` needs imageio's ffmpeg plugin (the ``imageio-ffmpeg`` package and its ffmpeg
    binary) and an even height (H.264 in yuv420p).
    """
    suffix = Path(path).suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise C3POError(
            f"--video: {path}: unknown video format {suffix or '(none)'!r} "
            f"(use {', '.join(VIDEO_SUFFIXES)})"
        )
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        raise C3POError(f"--video-fps: must be a positive number of frames per second, got {fps}")
    if suffix == ".mp4":
        if importlib.util.find_spec("imageio_ffmpeg") is None:
            raise C3POError(
                f"--video: {path}: writing .mp4 needs imageio's ffmpeg plugin: pip install "
                "imageio-ffmpeg (or c3po[video]); a .gif needs nothing more"
            )
        import imageio_ffmpeg

        try:
            imageio_ffmpeg.get_ffmpeg_exe()
        except RuntimeError as exc:
            raise C3POError(f"--video: {path}: no ffmpeg binary ({exc})") from None
        if size[1] % 2:
            raise C3POError(f"--video-size: an .mp4 needs an even height (H.264), got {size[1]}")
    return suffix


# --------------------------------------------------------------------------------------------
# Timing and rewards


def trajectory_rate(time: np.ndarray) -> float:
    """Commands per second of time stamps ``[T]`` (the median step; one row: the control rate)."""
    steps = np.diff(np.asarray(time, np.float64))
    return 1.0 / float(np.median(steps)) if len(steps) else 1.0 / CONTROL_DT


def video_rows(time: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, times)``: per video frame at ``fps``, the trajectory row in force and its time.

    Video frame ``k`` is at ``time[0] + k / fps``, up to the last time stamp; it shows the last
    row stamped at or before that time (a command holds until the next one).
    """
    time = np.asarray(time, np.float64)
    count = int(math.floor((time[-1] - time[0]) * fps + 1e-6)) + 1
    times = time[0] + np.arange(count) / fps
    tol = 1e-6 / max(fps, 1e-9)
    rows = np.clip(np.searchsorted(time, times + tol, side="right") - 1, 0, len(time) - 1)
    return rows, times


def frame_rewards_of(robot: Any, q: np.ndarray, skeleton: np.ndarray) -> np.ndarray:
    """Reward ``[T]`` (paper Eq. 6-7) of poses ``q [T, n]`` against aligned skeletons ``[T, 25, 3]``."""
    import torch

    from c3po.objectives.metrics import frame_rewards
    from c3po.objectives.reward import arm_keypoints

    with torch.no_grad():
        kp = robot.keypoints(torch.as_tensor(np.asarray(q), dtype=torch.float32))
        target = arm_keypoints(torch.as_tensor(np.asarray(skeleton), dtype=torch.float32))
        return frame_rewards(target, kp).double().numpy()


# --------------------------------------------------------------------------------------------
# The skeleton in the robot's world


def _arm_length(kp: np.ndarray) -> np.ndarray:
    """Shoulder-elbow plus elbow-wrist length ``[...]``, the mean of both arms, of ``[..., 6, 3]``."""
    seg = np.linalg.norm(kp[..., [1, 2, 4, 5], :] - kp[..., [0, 1, 3, 4], :], axis=-1)
    return seg.sum(-1) / 2.0


@dataclass
class SkeletonPlacement:
    """Torso-frame skeleton joints to the robot's world: ``pos + rot @ (scale * p + shift)``."""

    scale: float
    shift: np.ndarray  # [3], in the torso frame
    rot: np.ndarray  # [3, 3], the torso body's orientation in the world
    pos: np.ndarray  # [3], the torso body's origin in the world
    arm_length: float  # the robot's, metres (sets the drawn radii)

    @classmethod
    def fit(
        cls, robot: Any, skeleton: np.ndarray, rot: np.ndarray, pos: np.ndarray
    ) -> SkeletonPlacement:
        """Scale the recording's arms (median over frames) to the robot's at rest and put the
        mean shoulder midpoint on the robot's."""
        import torch

        from c3po.data.skeleton import ARM_KEYPOINTS

        with torch.no_grad():
            robot_kp = robot.keypoints(robot.rest).double().numpy()
        skel_kp = np.asarray(skeleton, np.float64)[:, list(ARM_KEYPOINTS), :]
        robot_arm = float(_arm_length(robot_kp))
        skel_arm = float(np.median(_arm_length(skel_kp)))
        scale = robot_arm / skel_arm if skel_arm > 1e-6 else 1.0
        robot_mid = (robot_kp[0] + robot_kp[3]) / 2.0
        skel_mid = np.median((skel_kp[:, 0] + skel_kp[:, 3]) / 2.0, axis=0)
        return cls(scale, robot_mid - scale * skel_mid, rot, pos, max(robot_arm, 1e-3))

    def world(self, joints: np.ndarray) -> np.ndarray:
        """World positions ``[..., 3]`` of torso-frame joints ``[..., 3]``."""
        return self.pos + (self.scale * np.asarray(joints, np.float64) + self.shift) @ self.rot.T


def _side_rgba(joint: int) -> np.ndarray:
    name = JOINT_NAMES[joint]
    return _LEFT if name.endswith("Left") else _RIGHT if name.endswith("Right") else _MID


_ARM_JOINTS = {n for n in JOINT_NAMES if n.startswith(("Shoulder", "Elbow", "Wrist"))}


def skeleton_geoms(scene: mujoco.MjvScene, world: np.ndarray, arm_length: float) -> None:
    """Add the bones (capsules) and joints (spheres) of world joints ``[25, 3]`` to ``scene``.

    The arm bones the reward compares (shoulder-elbow, elbow-wrist) are drawn thicker.
    """
    from c3po.robots.render import add_capsule, add_sphere

    for parent, child in BONES:
        arm = JOINT_NAMES[parent] in _ARM_JOINTS and JOINT_NAMES[child] in _ARM_JOINTS
        radius = (_ARM_RADIUS if arm else _BONE_RADIUS) * arm_length
        add_capsule(scene, world[parent], world[child], radius, _side_rgba(child))
    for joint in range(len(world)):
        add_sphere(scene, world[joint], _JOINT_RADIUS * arm_length, _JOINT_RGBA)


# --------------------------------------------------------------------------------------------
# Frames


def _font(size: int) -> Any:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, ValueError, OSError, ImportError):  # Pillow without FreeType
        return ImageFont.load_default()


class SideBySide:
    """Renders the frames of one recording: skeleton pane (left) and robot pane (right).

    One :class:`c3po.robots.render.RobotRenderer` of the pane's size draws both panes with the
    same camera (shadows off: on a software GL the shadow map is most of a frame's cost).
    """

    def __init__(
        self,
        robot: Any,
        skeleton: np.ndarray,
        size: tuple[int, int] = DEFAULT_SIZE,
        samples: int = VIDEO_SAMPLES,
    ) -> None:
        from c3po.robots.render import RobotRenderer

        width, height = size
        self.robot = robot
        self.size = (int(width), int(height))
        self.renderer = RobotRenderer(robot, width // 2, height, samples=samples)
        self.renderer.set_shadows(False)
        data = self.renderer.data  # at qpos0: the torso's pose in the world
        torso = robot.torso_body
        self.placement = SkeletonPlacement.fit(
            robot, skeleton, data.xmat[torso].reshape(3, 3).copy(), data.xpos[torso].copy()
        )
        lowest = self.placement.world(np.asarray(skeleton)).reshape(-1, 3)[:, 2].min()
        self._floor_z = float(lowest) - _JOINT_RADIUS * self.placement.arm_length
        self.font_px = max(8, round(height / 24))
        self._font = _font(self.font_px)
        pad = max(1, self.font_px // 4)
        self.band_height = min(height, self.font_px + 2 * pad)
        self._pad = pad

    # regions (x0, y0, x1, y1) of the text bands, in pixels of the whole frame
    @property
    def time_box(self) -> tuple[int, int, int, int]:
        """The band at the top of the skeleton pane that shows the time."""
        return (0, 0, self.size[0] // 2, self.band_height)

    @property
    def reward_box(self) -> tuple[int, int, int, int]:
        """The band at the top of the robot pane that shows the reward."""
        return (self.size[0] // 2, 0, self.size[0], self.band_height)

    def skeleton_pane(self, joints: np.ndarray | None) -> np.ndarray:
        """The left pane ``[H, W/2, 3]``: the aligned skeleton ``[25, 3]`` alone, robot hidden
        (``None``: the empty stage)."""
        world = None if joints is None else self.placement.world(joints)

        def decorate(scene: mujoco.MjvScene) -> None:
            import mujoco

            for i in range(scene.ngeom):  # the floor under the feet of the scaled skeleton
                geom = scene.geoms[i]
                if geom.type == mujoco.mjtGeom.mjGEOM_PLANE and geom.pos[2] > self._floor_z:
                    geom.pos[2] = self._floor_z
            if world is not None:
                skeleton_geoms(scene, world, self.placement.arm_length)

        return self.renderer.render_scene(None, decorate, robot=False)

    def robot_pane(self, q: np.ndarray) -> np.ndarray:
        """The right pane ``[H, W/2, 3]``: the robot at joint values ``q [n]``."""
        return self.renderer.render_scene(q)

    def frame(
        self,
        joints: np.ndarray,
        q: np.ndarray,
        t: float,
        reward: float,
        label: str = "",
        bridged: bool = False,
    ) -> np.ndarray:
        """One video frame ``[H, W, 3]`` uint8: both panes, the time and the reward written;
        ``bridged``: the skeleton was interpolated over a tracking loss (a red time band that
        says so, :data:`BRIDGED_LABEL`)."""
        image = np.concatenate((self.skeleton_pane(joints), self.robot_pane(q)), axis=1)
        return self.write_text(image, f"t = {t:.2f} s", f"reward {reward:.3f}", label, bridged)

    def write_text(
        self, image: np.ndarray, left: str, right: str, label: str = "", bridged: bool = False
    ) -> np.ndarray:
        """``image`` with ``left`` in :attr:`time_box` and ``right`` (+ ``label``) in
        :attr:`reward_box`, light on a dark band (the bands hold nothing else). ``bridged``: the
        time band is red and adds :data:`BRIDGED_LABEL` (or ``bridged``) where it fits."""
        from PIL import Image, ImageDraw

        pil = Image.fromarray(image)
        draw = ImageDraw.Draw(pil)
        for box in (self.time_box, self.reward_box):
            fill = _BRIDGED_RGB if bridged and box == self.time_box else _BAND_RGB
            draw.rectangle((box[0], box[1], box[2] - 1, box[3] - 1), fill=fill)
        pane = self.size[0] // 2

        def fits(text: str) -> bool:
            return draw.textlength(text, font=self._font) <= pane - 2 * self._pad

        if label and fits(f"{right}   {label}"):
            right = f"{right}   {label}"
        if bridged:
            left = next(
                (f"{left}  {m}" for m in (BRIDGED_LABEL, "bridged") if fits(f"{left}  {m}")), left
            )
        for box, text in ((self.time_box, left), (self.reward_box, right)):
            draw.text((box[0] + self._pad, box[1] + self._pad), text, font=self._font,
                      fill=_TEXT_RGB)  # fmt: skip
        return np.asarray(pil)

    def close(self) -> None:
        self.renderer.close()


# --------------------------------------------------------------------------------------------
# Writing


@dataclass
class VideoResult:
    """What :func:`write_video` wrote: the path, frame count, size, rate and rendering time."""

    path: Path
    frames: int
    width: int
    height: int
    fps: float
    seconds: float

    def summary(self) -> dict[str, Any]:
        """The ``video`` object of ``c3po retarget --json``."""
        return {"path": str(self.path), "frames": self.frames, "width": self.width,
                "height": self.height, "fps": self.fps, "seconds": self.seconds}  # fmt: skip


def gif_durations(count: int, fps: float) -> list[int]:
    """Per-frame GIF durations in ms, multiples of 10 (GIF stores centiseconds), whose running
    sum stays within 5 ms of ``k / fps``: 30 fps alternates 30 and 40 ms, 33.3 on average."""
    ends = np.round(np.arange(1, count + 1) * 100.0 / fps).astype(np.int64)
    cs = np.diff(np.concatenate(([0], ends)))
    return [int(max(c, 1)) * 10 for c in cs]


def _write_frames(path: Path, frames: Iterator[np.ndarray], fps: float) -> int:
    """Write ``frames`` to ``path`` (``.mp4``: H.264 via imageio-ffmpeg; ``.gif``: Pillow)."""
    count = 0
    if path.suffix.lower() == ".mp4":
        import imageio.v2 as imageio

        writer = imageio.get_writer(
            path, format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
            macro_block_size=1, ffmpeg_log_level="error", quality=7,
            output_params=["-preset", "veryfast"],  # a third of the default's time, same size
        )  # fmt: skip
        try:
            for image in frames:
                writer.append_data(image)
                count += 1
        finally:
            writer.close()
        return count
    from PIL import Image

    images = []
    for image in frames:  # a palette image per frame: a byte a pixel while collecting
        images.append(
            Image.fromarray(image).quantize(
                256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
            )  # ten times faster than median cut, and smaller
        )
    count = len(images)
    images[0].save(
        path, format="GIF", save_all=True, append_images=images[1:],
        duration=gif_durations(count, fps), loop=0, optimize=False,
    )  # fmt: skip
    return count


def write_video(
    traj: Trajectory,
    robot: Any,
    out: str | os.PathLike,
    size: tuple[int, int] = DEFAULT_SIZE,
    fps: float | None = None,
) -> VideoResult:
    """Render ``traj`` (with its aligned skeletons) side by side and write it to ``out``.

    ``fps``: video frames per second (default: the trajectory's rate, one frame per command).
    Written atomically; the format follows ``out``'s suffix (:func:`check_video`).
    """
    from c3po.utils.atomic import atomic_path

    if traj.skeleton is None:
        raise C3POError("--video: the trajectory holds no aligned skeleton to draw")
    out = Path(out)
    check_video(out, size, fps)
    tic = _time.perf_counter()
    rate = float(fps) if fps is not None else trajectory_rate(traj.time)
    rows, times = video_rows(traj.time, rate)
    rewards = frame_rewards_of(robot, traj.q, traj.skeleton)
    panes = SideBySide(robot, traj.skeleton, size)
    label = f"{robot.name} {traj.method}"
    bridged = np.asarray(traj.bridged, dtype=bool)

    def frames() -> Iterator[np.ndarray]:
        for row, t in zip(rows.tolist(), times.tolist(), strict=True):
            yield panes.frame(
                traj.skeleton[row], traj.q[row], t, rewards[row], label, bool(bridged[row])
            )

    try:
        with atomic_path(out) as tmp:
            count = _write_frames(tmp, frames(), rate)
    finally:
        panes.close()
    return VideoResult(out, count, size[0], size[1], rate, _time.perf_counter() - tic)
