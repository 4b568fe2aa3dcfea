"""The one evaluation path for every retargeting method (SPEC 6.6 protocol, SPEC 8 metrics).

:func:`protocol_stream` picks the frames: held-out test scenes in class-interleaved order, the
first ``frames`` of them, with the raw (aligned, noisy) skeleton, the clean skeleton where the
data has one (synthetic sets) and, given a phase-1 checkpoint, the filtered skeleton
``psi_s(rho_s(x))``. :func:`evaluate` feeds the raw frames to a :class:`~c3po.baselines.base.Method`
in temporal order (the oracle instead sees the skeleton it is asked to match), optionally
low-passes the commands (0.9/0.1, the authors' evaluation filter), plays them through the
robot's simulator (servo by default, as the paper's evaluation did; kinematic on request) and
scores the reached poses, and also the commanded poses themselves.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from c3po import metrics
from c3po.baselines.base import Method
from c3po.data.skeleton import ARM_KEYPOINTS, JOINT
from c3po.errors import C3POError, InputFileError

TARGETS: tuple[str, ...] = ("filtered", "raw", "clean")
DEFAULT_FRAMES = 5000


@dataclass
class EvalStream:
    """The frames of one evaluation, in the order they are played.

    ``raw``, ``clean`` and ``filtered`` are ``[T, 25, 3]`` aligned skeletons (the latter two may
    be None: no clean skeleton in the data, no phase-1 model given); ``scene`` and ``cls`` are
    ``[T]`` int64 (scene index, class index), used to keep smoothness within scenes.
    """

    raw: torch.Tensor
    clean: torch.Tensor | None
    filtered: torch.Tensor | None
    scene: torch.Tensor
    cls: torch.Tensor
    source: str = ""

    def __len__(self) -> int:
        return int(self.raw.shape[0])

    def skeleton(self, target: str) -> torch.Tensor | None:
        """The ``raw``, ``clean`` or ``filtered`` frames (None when absent)."""
        if target not in TARGETS:
            raise C3POError(f"unknown skeleton {target!r} (have {', '.join(TARGETS)})")
        return getattr(self, target)

    def head(self, frames: int) -> EvalStream:
        """The first ``frames`` frames."""
        cut = slice(0, frames)
        return replace(
            self,
            raw=self.raw[cut],
            clean=None if self.clean is None else self.clean[cut],
            filtered=None if self.filtered is None else self.filtered[cut],
            scene=self.scene[cut],
            cls=self.cls[cut],
        )


def protocol_stream(
    data: str | Path | None = None, frames: int | None = DEFAULT_FRAMES, split: str = "test"
) -> EvalStream:
    """The SPEC 6.6 frames of a prepared dataset (default: the embedded synthetic set)."""
    from c3po.data.default import default_dataset
    from c3po.data.prepared import load_prepared

    if frames is not None and frames < 1:
        raise C3POError(f"--frames: must be at least 1, got {frames}")
    path = Path(data) if data is not None else default_dataset()
    prepared = load_prepared(path)
    part = getattr(prepared, split)
    rows = part.class_interleaved(frames)
    if len(rows) == 0:
        raise InputFileError(path, f"the {split} split holds no frames")
    raw = torch.from_numpy(np.ascontiguousarray(part.x[rows], dtype=np.float32))
    clean = None
    if part.clean is not None:
        clean = torch.from_numpy(np.ascontiguousarray(part.clean[rows], dtype=np.float32))
    return EvalStream(
        raw=raw,
        clean=clean,
        filtered=None,
        scene=torch.from_numpy(part.scene[rows].astype(np.int64)),
        cls=torch.from_numpy(part.cls[rows].astype(np.int64)),
        source=str(path),
    )


def with_filtered(stream: EvalStream, phase1: str | Path, robot: Any = None) -> EvalStream:
    """``stream`` plus the filtered skeleton ``psi_s(rho_s(x))`` of a phase-1 checkpoint or run.

    The encoder mean is used (deterministic), as at run time by default.
    """
    from c3po.phase1 import load_phase1

    models = load_phase1(phase1, robot)
    with torch.no_grad():
        flat = stream.raw.reshape(len(stream), -1)
        filtered = models.skeleton.reconstruct(flat, sample=False).reshape(stream.raw.shape)
    return replace(stream, filtered=filtered.float().contiguous())


# Noise of the robustness sweep: per-joint standard deviation relative to ``sigma``.
_NOISE_SCALE = {
    JOINT["WristLeft"]: 2.0, JOINT["WristRight"]: 2.0,
    JOINT["HandLeft"]: 2.0, JOINT["HandRight"]: 2.0,
    JOINT["HandTipLeft"]: 2.0, JOINT["HandTipRight"]: 2.0,
    JOINT["ThumbLeft"]: 2.0, JOINT["ThumbRight"]: 2.0,
    JOINT["ElbowLeft"]: 1.5, JOINT["ElbowRight"]: 1.5,
}  # fmt: skip


def kinect_noise(skeletons: torch.Tensor, sigma: float, seed: int = 0) -> torch.Tensor:
    """Skeletons ``[T, 25, 3]`` with Kinect-like per-joint Gaussian jitter of ``sigma`` metres.

    Isotropic, independent per frame and joint, ``sigma`` at the trunk and shoulders, 1.5x at
    the elbows, 2x at wrists and hands (Kinect v2 is least precise at the distal joints). It is
    added in the torso frame of the aligned skeleton; being isotropic it has the same
    distribution as camera-space noise, except that the torso frame itself is not re-estimated.
    """
    if sigma <= 0:
        return skeletons.clone()
    scale = torch.ones(skeletons.shape[-2])
    for j, s in _NOISE_SCALE.items():
        scale[j] = s
    gen = torch.Generator().manual_seed(seed)
    noise = torch.randn(skeletons.shape, generator=gen, dtype=skeletons.dtype)
    return skeletons + sigma * scale[:, None].to(skeletons) * noise


def play(robot: Any, commands: torch.Tensor, mode: str = "servo") -> torch.Tensor:
    """Joint states ``[T, n]`` reached when ``commands [T, n]`` are sent one per 50 ms step.

    One simulated robot, started at rest at the first command, so a sequence's start is not
    scored against an arbitrary reset pose; ``kinematic`` is perfect tracking.
    """
    if mode == "kinematic":
        return robot.clamp(commands.float())
    sim = robot.simulator(batch=1, mode=mode, seed=0)
    if len(commands) == 0:
        return commands.float().clone()
    sim.reset(q=commands[:1].float())
    out = torch.empty(commands.shape, dtype=torch.float32)
    for t in range(len(commands)):
        out[t] = sim.step(commands[t : t + 1].float())[0]
    return out


def run_method(
    method: Method, skeletons: torch.Tensor, latency_frames: int = 20
) -> tuple[torch.Tensor, dict[str, float], dict[str, Any]]:
    """Commands of ``method`` for ``skeletons [T, 25, 3]``, its speed and its own figures.

    ``fps`` is frames per second over the whole sequence (one call for batched methods; a
    sequential method runs frame by frame inside its call anyway). ``latency_ms`` is the time
    of one frame: the mean over the sequence for sequential methods, else the median of
    ``latency_frames`` single-frame calls. One single-frame call warms the method up first
    (skipped with ``latency_frames=0``). The figures are ``method.info()`` after the full
    sequence (taken before the timing calls).
    """
    if latency_frames > 0 and len(skeletons):
        with torch.no_grad():
            method(skeletons[:1])  # warm-up: lazy imports and first-call allocations
    method.reset()
    start = time.perf_counter()
    with torch.no_grad():
        commands = method(skeletons)
    elapsed = time.perf_counter() - start
    t = len(skeletons)
    speed = {"fps": t / max(elapsed, 1e-12), "seconds": elapsed}
    info = method.info()
    if method.sequential or t == 0 or latency_frames <= 0:
        speed["latency_ms"] = 1e3 * elapsed / max(t, 1)
    else:
        times = []
        for i in np.linspace(0, t - 1, min(latency_frames, t)).round().astype(int):
            tic = time.perf_counter()
            with torch.no_grad():
                method(skeletons[i : i + 1])
            times.append(time.perf_counter() - tic)
        speed["latency_ms"] = 1e3 * float(np.median(times))
        method.reset()
    return commands.float(), speed, info


def score(
    robot: Any, stream: EvalStream, q: torch.Tensor, kp: torch.Tensor | None = None
) -> dict[str, Any]:
    """Reward (mean, population std) and per-segment angle errors of poses ``q [T, n]``.

    One entry per skeleton (filtered, raw, clean); an absent skeleton is reported as None.
    """
    if kp is None:
        with torch.no_grad():
            kp = robot.keypoints(q.float())
    reward, angles = {}, {}
    for target in TARGETS:
        skel = stream.skeleton(target)
        if skel is None:
            reward[target], angles[target] = None, None
            continue
        target_kp = skel[:, ARM_KEYPOINTS, :]
        reward[target] = metrics.reward_stats(metrics.frame_rewards(target_kp, kp))
        angles[target] = metrics.angle_error_summary(target_kp, kp)
    return {"reward": reward, "angle_err_deg": angles}


def evaluate(
    method: Method,
    robot: Any,
    stream: EvalStream,
    mode: str = "servo",
    low_pass: float | None = None,
    method_input: str = "raw",
    contacts: bool = True,
    latency_frames: int = 20,
) -> dict[str, Any]:
    """All SPEC 8 metrics of ``method`` on ``stream`` (see the module docstring).

    Args:
        method: the method; it receives ``stream.skeleton(method_input)`` in temporal order.
        robot: the loaded robot.
        stream: the protocol frames.
        mode: ``servo`` (commands played through the servo simulator, scored on the reached
            pose) or ``kinematic`` (the commanded pose is the reached pose).
        low_pass: ``alpha`` of the command filter ``y = alpha y + (1 - alpha) q`` (None: off).
        method_input: the skeleton the method sees: ``raw`` for every causal method; the
            oracle is given the skeleton it should match.
        contacts: count self-collisions (MuJoCo contacts) at the reached poses.
        latency_frames: single-frame calls timed for the latency of batched methods.

    Returns:
        A JSON-ready dict: ``reward`` / ``angle_err_deg`` per skeleton on the reached poses,
        ``commanded`` (the same on the commands), ``limit_violations`` of the commands,
        ``self_collision``, ``smoothness`` (reached) and ``smoothness_commanded``, ``fps``,
        ``latency_ms`` and ``info`` (the method's own figures, e.g. the oracle's convergence).
    """
    if mode not in ("servo", "kinematic"):
        raise C3POError(f"mode: expected servo or kinematic, got {mode!r}")
    if low_pass is not None and not 0.0 <= low_pass < 1.0:
        raise C3POError(f"--low-pass: alpha must be in [0, 1), got {low_pass}")
    inputs = stream.skeleton(method_input)
    if inputs is None:
        why = "needs a phase-1 model (--run DIR)" if method_input == "filtered" else "is absent"
        raise C3POError(f"--oracle-target {method_input}: the {method_input} skeleton {why}")
    commands, speed, info = run_method(method, inputs, latency_frames)
    violations = metrics.limit_violations(commands, robot.limits)
    sent = metrics.low_pass(commands, low_pass) if low_pass is not None else commands
    reached = play(robot, sent, mode)
    result: dict[str, Any] = {
        "method": method.name,
        "robot": robot.name,
        "frames": len(stream),
        "mode": mode,
        "low_pass": low_pass,
        "method_input": method_input,
        "data": stream.source,
    }
    result.update(score(robot, stream, reached))
    result["commanded"] = score(robot, stream, robot.clamp(sent))
    result["limit_violations"] = violations
    if contacts:
        counter = metrics.ContactCounter(robot.mj_model(), robot.qpos_index)
        result["self_collision"] = counter.summary(reached)
    else:
        result["self_collision"] = None
    result["smoothness"] = metrics.smoothness(reached, metrics.CONTROL_DT, stream.scene)
    result["smoothness_commanded"] = metrics.smoothness(sent, metrics.CONTROL_DT, stream.scene)
    result["fps"] = speed["fps"]
    result["latency_ms"] = speed["latency_ms"]
    result["info"] = info
    return result


def per_frame_reward(
    robot: Any, skeletons: torch.Tensor, q: torch.Tensor
) -> torch.Tensor:  # used by compare and by tests
    """Per-frame reward ``[T]`` of poses ``q [T, n]`` against skeletons ``[T, 25, 3]``."""
    with torch.no_grad():
        return metrics.frame_rewards(skeletons[:, ARM_KEYPOINTS, :], robot.keypoints(q.float()))


# --------------------------------------------------------------------------------------------
# Run folders and the learned policy


@dataclass
class RunInfo:
    """What an evaluation takes from a ``c3po train`` run folder (or a ``phase1.pt`` file)."""

    path: Path
    robot: str | None
    data: str | None
    phase1: Path | None
    phase2: Path | None


def read_run(path: str | Path) -> RunInfo:
    """The robot, data file and checkpoints of a run folder; a bare ``phase1.pt`` also works."""
    path = Path(path)
    if path.is_file():
        return RunInfo(path, None, None, path, None)
    if not path.is_dir():
        raise C3POError(f"--run: {path}: no such run folder")
    robot = data = None
    recipe = path / "recipe.yaml"
    if recipe.is_file():
        import yaml

        try:
            cfg = yaml.safe_load(recipe.read_text()) or {}
        except yaml.YAMLError as exc:
            line = getattr(getattr(exc, "problem_mark", None), "line", None)
            where = None if line is None else line + 1
            raise InputFileError(recipe, "not valid YAML", where) from None
        if isinstance(cfg, dict):
            robot = cfg.get("robot") if isinstance(cfg.get("robot"), str) else None
            data = cfg.get("data") if isinstance(cfg.get("data"), str) else None
    phase1 = path / "phase1.pt"
    phase2 = path / "phase2.pt"
    return RunInfo(
        path,
        robot,
        data,
        phase1 if phase1.is_file() else None,
        phase2 if phase2.is_file() else None,
    )


def policy_method(run: RunInfo, robot: Any) -> Method:
    """The learned phase-2 policy of a run as a :class:`Method`.

    The policy plugs in through ``c3po.phase2.policy_method(run_dir, robot) -> Method``; until
    a run holds a phase-2 checkpoint and that loader exists, this is a one-line error.
    """
    if run.phase2 is None:
        raise C3POError(f"--run: {run.path}: phase-2 policy not available in this run")
    try:
        from c3po.phase2 import policy_method as load
    except ImportError:
        raise C3POError(
            f"--run: {run.path}: phase-2 policy not available in this run "
            "(this build cannot load phase-2 checkpoints)"
        ) from None
    return load(run.path, robot)
