"""Scoring one method on the protocol frames: run it, play its commands, measure.

:func:`evaluate` feeds the frames to a :class:`~c3po.baselines.base.Method` in temporal order
(an oracle instead sees the skeleton it is asked to match), optionally low-passes the commands
(0.9/0.1, the authors' evaluation filter), plays them through the robot's simulator (servo by
default, as the paper's evaluation in V-REP did; kinematic on request) and scores the reached
poses, and the commanded poses themselves, with the metrics of docs/baselines.md: the
phase-2 reward (paper Eq. 6-7) against each skeleton, per-segment angle errors, joint-limit
violations, self-collisions, smoothness and speed.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import torch

from c3po import metrics
from c3po.baselines.base import Method
from c3po.errors import C3POError
from c3po.evaluate.protocol import TARGETS, EvalStream, check_sim
from c3po.objectives.reward import arm_keypoints, skeleton_reward


def play(robot: Any, commands: torch.Tensor, sim: str = "servo") -> torch.Tensor:
    """Joint states ``[T, n]`` reached when ``commands [T, n]`` are sent one per 50 ms step.

    One simulated robot, started at rest at the first command, so a sequence's start is not
    scored against an arbitrary reset pose; ``kinematic`` is perfect tracking.
    """
    check_sim(sim)
    if sim == "kinematic":
        return robot.clamp(commands.float())
    simulator = robot.simulator(1, sim, 0)  # batch, simulation mode, seed
    if len(commands) == 0:
        return commands.float().clone()
    simulator.reset(q=commands[:1].float())
    out = torch.empty(commands.shape, dtype=torch.float32)
    for t in range(len(commands)):
        out[t] = simulator.step(commands[t : t + 1].float())[0]
    return out


def run_method(
    method: Method, skeletons: torch.Tensor, latency_frames: int = 20
) -> tuple[torch.Tensor, dict[str, float], dict[str, Any]]:
    """Commands of ``method`` for ``skeletons [T, 25, 3]``, its speed and its own figures.

    ``fps`` is the throughput with all frames in one call (a batched method processes them at
    once; a sequential one runs frame by frame inside its call anyway). ``latency_ms`` is the
    time of one frame alone: the mean over the sequence for sequential methods, else the
    median of ``latency_frames`` single-frame calls. One single-frame call warms the method up
    first (skipped with ``latency_frames=0``). The figures are ``method.info()`` after the full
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
        target_kp = arm_keypoints(skel)
        reward[target] = metrics.reward_stats(metrics.frame_rewards(target_kp, kp))
        angles[target] = metrics.angle_error_summary(target_kp, kp)
    return {"reward": reward, "angle_err_deg": angles}


def per_frame_reward(robot: Any, skeletons: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
    """Per-frame reward ``[T]`` of poses ``q [T, n]`` against skeletons ``[T, 25, 3]``."""
    with torch.no_grad():
        return skeleton_reward(skeletons, robot.keypoints(q.float()))


def evaluate(
    method: Method,
    robot: Any,
    stream: EvalStream,
    sim: str = "servo",
    low_pass: float | None = None,
    method_input: str = "raw",
    contacts: bool = True,
    latency_frames: int = 20,
    progress: bool = False,
) -> dict[str, Any]:
    """All metrics of ``method`` on ``stream`` (see the module docstring).

    Args:
        method: the method; it receives ``stream.skeleton(method_input)`` in temporal order.
        robot: the loaded robot.
        stream: the protocol frames.
        sim: ``servo`` (commands played through the servo simulator, scored on the reached
            pose) or ``kinematic`` (the commanded pose is the reached pose).
        low_pass: ``alpha`` of the command filter ``y = alpha y + (1 - alpha) q`` (None: off).
        method_input: the skeleton the method sees: ``raw`` for every causal method; an
            oracle is given the skeleton it should match.
        contacts: count self-collisions (MuJoCo contacts) at the reached poses.
        latency_frames: single-frame calls timed for the latency of batched methods.
        progress: show the stage running (commands, simulation, metrics) on stderr.

    Returns:
        A JSON-ready dict: ``reward`` / ``angle_err_deg`` per skeleton on the reached poses,
        ``commanded`` (the same on the commands), ``limit_violations`` of the commands,
        ``self_collision``, ``smoothness`` (reached) and ``smoothness_commanded``, ``fps``,
        ``latency_ms``, ``info`` (the method's own figures, e.g. the oracle's convergence),
        ``frames`` (used) and ``frames_requested``.
    """
    from c3po.progress import progress as progress_display

    check_sim(sim)
    if low_pass is not None and not 0.0 <= low_pass < 1.0:
        raise C3POError(f"--low-pass: alpha must be in [0, 1), got {low_pass}")
    inputs = stream.skeleton(method_input)
    if inputs is None:
        why = "needs a phase-1 model (--run DIR)" if method_input == "filtered" else "is absent"
        raise C3POError(f"--oracle-target {method_input}: the {method_input} skeleton {why}")
    with progress_display(
        total=3, desc=f"{method.name}: commands", unit="stage", enabled=progress, lines=3
    ) as bar:
        commands, speed, info = run_method(method, inputs, latency_frames)
        violations = metrics.limit_violations(commands, robot.limits)
        sent = metrics.low_pass(commands, low_pass) if low_pass is not None else commands
        bar.set_description(f"{method.name}: {sim} simulation")
        bar.update(1)
        reached = play(robot, sent, sim)
        bar.set_description(f"{method.name}: metrics")
        bar.update(1)
        result: dict[str, Any] = {
            "method": method.name,
            "robot": robot.name,
            "frames": len(stream),
            "frames_requested": stream.requested,
            "sim": sim,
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
        bar.set_description(f"{method.name}: done")
        bar.update(1)
    return result
