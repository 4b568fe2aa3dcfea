"""Live retargeting, one skeleton frame at a time: the library behind ``c3po stream``.

Input (docs/retarget.md): JSON lines, one skeleton frame each, 25 Kinect camera-space joints in
NTU order as ``[[x, y, z], ...]``, as ``{"joints": [[x, y, z], ...]}`` (other keys ignored) or
as a flat list of 75 numbers. Blank lines are ignored. Output: one JSON line per valid frame,
``{"t": k, "line": n, "q": {joint: value}}`` (``k``: 0-based index of the answered frame,
``n``: its 1-based input line, values in radians; NAO/Pepper hands: fraction open), flushed at
once. A malformed line is reported on stderr with its line number and skipped; the stream goes
on; the end of input ends it.

Each frame goes through what ``c3po retarget`` does to a recording: the alignment of paper
Eq. 4-5, the method (its state carried from frame to frame; a closed-loop method fed the
measured state of a servo-simulated robot stepped once per frame), the optional low-pass, the
clamp to the joint limits.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from c3po.data.skeleton import NUM_JOINTS

if TYPE_CHECKING:
    import torch

    from c3po.baselines.base import Method


class FrameError(ValueError):
    """A line that is not a skeleton frame; the message says why, in a few words."""


def parse_frame(line: str) -> np.ndarray:
    """Camera-space joints float64 ``[25, 3]`` of one input line (module docstring)."""
    try:
        value = json.loads(line, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise FrameError(f"not JSON ({exc.msg}, column {exc.colno})") from None
    if isinstance(value, dict):
        if "joints" not in value:
            raise FrameError('an object without "joints"')
        value = value["joints"]
    if not isinstance(value, list):
        raise FrameError(f"expected a list of {NUM_JOINTS} [x, y, z], got {type(value).__name__}")
    if len(value) == NUM_JOINTS * 3 and all(_is_number(v) for v in value):
        flat = value
    else:
        if len(value) != NUM_JOINTS:
            raise FrameError(f"expected {NUM_JOINTS} joints, got {len(value)}")
        flat = []
        for j, p in enumerate(value):
            if not (isinstance(p, list) and len(p) == 3 and all(_is_number(v) for v in p)):
                raise FrameError(f"joint {j} is not [x, y, z] numbers")
            flat.extend(p)
    joints = np.asarray(flat, dtype=np.float64).reshape(NUM_JOINTS, 3)
    if not np.isfinite(joints).all():
        raise FrameError("a coordinate is not finite")
    return joints


def _reject_constant(name: str) -> float:
    raise FrameError(f"{name} is not a coordinate")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class LiveRetargeter:
    """One camera-space frame ``[25, 3]`` -> the clamped joint command ``[n]``, causally.

    Open-loop methods are called on one frame at a time (their state, e.g. a warm start, carries
    over); a closed-loop method gets the pose its previous command reached in a servo-simulated
    robot (the rest pose at the first frame, the robot placed at the first command: the start
    convention of :func:`c3po.evaluate.scoring.closed_loop_rollout`). ``low_pass``: ``alpha`` of
    ``y = alpha y + (1 - alpha) q`` on the commands, before the clamp.
    """

    def __init__(self, method: Method, robot: Any, low_pass: float | None = None) -> None:
        self.method = method
        self.robot = robot
        self.low_pass = low_pass
        self.closed_loop = bool(getattr(method, "closed_loop", False))
        self._sent: torch.Tensor | None = None
        self._q: torch.Tensor | None = None
        self._sim: Any = None
        self._warm = False

    def _aligned(self, joints: np.ndarray) -> torch.Tensor:
        import torch

        from c3po.data.align import align

        return torch.from_numpy(align(joints).astype(np.float32))

    def warm_up(self, joints: np.ndarray) -> None:
        """One untimed call (lazy imports, first allocations), then a reset of the method."""
        import torch

        with torch.no_grad():
            x = self._aligned(joints)
            if self.closed_loop:
                self.method.act(x, self.robot.rest.float().clone())
            else:
                self.method(x)
        self.method.reset()
        self._warm = True

    def step(self, joints: np.ndarray) -> torch.Tensor:
        """The command ``[n]`` (float32, within the limits) for one camera-space frame."""
        import torch

        from c3po.utils.errors import C3POError

        if not self._warm:
            self.warm_up(joints)
        x = self._aligned(joints)
        with torch.no_grad():
            if self.closed_loop:
                q = self.robot.rest.float().clone() if self._q is None else self._q
                command = torch.as_tensor(self.method.act(x, q.clone()), dtype=torch.float32)
            else:
                command = self.method(x).float()
        if command.shape != (self.robot.n,) or not bool(torch.isfinite(command).all()):
            raise C3POError(f"{self.method.name}: returned a bad command {command.tolist()}")
        if self.low_pass is None or self._sent is None:
            sent = command
        else:
            sent = self.low_pass * self._sent + (1.0 - self.low_pass) * command
        self._sent = sent
        if self.closed_loop:
            if self._sim is None:
                self._sim = self.robot.simulator(1, "servo", 0)
                self._sim.reset(q=sent[None])
            self._q = self._sim.step(sent[None])[0]
        return self.robot.clamp(sent)


@dataclass
class StreamStats:
    """What one stream did: frames answered, bad lines, per-frame latencies (ms)."""

    frames: int = 0
    bad: list[int] = field(default_factory=list)
    latency_ms: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """Counts and latency figures (mean, median, 95th percentile, max), JSON-ready."""
        lat = np.asarray(self.latency_ms, dtype=np.float64)
        out: dict[str, Any] = {"frames": self.frames, "bad_lines": len(self.bad)}
        for key, fn in (("mean", np.mean), ("median", np.median), ("max", np.max)):
            out[f"latency_ms_{key}"] = float(fn(lat)) if lat.size else None
        out["latency_ms_p95"] = float(np.percentile(lat, 95)) if lat.size else None
        return out


def run_stream(
    retargeter: LiveRetargeter,
    stdin: IO[str] = sys.stdin,
    stdout: IO[str] = sys.stdout,
    stderr: IO[str] = sys.stderr,
    latency: bool = False,
) -> StreamStats:
    """Answer every frame of ``stdin`` on ``stdout`` (module docstring), until end of input.

    ``latency``: add ``"ms"``, the time from the line read to its answer, to every output line.
    """
    names = list(retargeter.robot.joint_names)
    stats = StreamStats()
    number = 0
    while True:
        line = stdin.readline()
        if not line:
            break
        number += 1
        if not line.strip():
            continue
        tic = time.perf_counter()
        try:
            joints = parse_frame(line)
        except FrameError as exc:
            stats.bad.append(number)
            print(f"<stdin>:{number}: {exc} (skipped)", file=stderr, flush=True)
            continue
        if not retargeter._warm:
            retargeter.warm_up(joints)
            tic = time.perf_counter()
        q = retargeter.step(joints).tolist()
        out: dict[str, Any] = {
            "t": stats.frames,
            "line": number,
            "q": {n: _round(v) for n, v in zip(names, q, strict=True)},
        }
        ms = 1e3 * (time.perf_counter() - tic)
        if latency:
            out["ms"] = round(ms, 3)
        stdout.write(json.dumps(out) + "\n")
        stdout.flush()
        stats.latency_ms.append(1e3 * (time.perf_counter() - tic))
        stats.frames += 1
    return stats


def _round(v: float) -> float:
    return round(v, 6) if math.isfinite(v) else v
