"""Closed-form arm angles for NAO and Pepper (the Shahverdi & Masouleh solver; docs/baselines.md).

Derivation (left arm, torso frame x forward, y left, z up; everything batched in torch).
The shoulder chain is ``R_s = Ry(pitch) Rz(roll)`` and the elbow joint sits at ``R_s o`` with
``o = (L2, L1, h)`` (NAO: ``L2 = 0.105``, ``L1 = 0.015``, ``h = 0``). Writing
``rho = |o_xy|`` and ``phi = atan2(L1, L2)``, the unit upper-arm direction is

    u = Ry(pitch) (rho cos(roll + phi), rho sin(roll + phi), h) / |o|,

so ``roll = asin(u_y |o| / rho) - phi`` (the "asin(a_z / d) -/+ atan(L1 / L2)" of the authors,
whose frame is this one turned by Rx(90 deg)) and ``pitch = atan2(-u_z, u_x) - atan2(-h, rho
cos(roll + phi))``. The elbow frame is ``R_e = R_s Ry(beta)`` (Pepper: ``beta = -0.157``) and the
forearm is ``R_e Rx(yaw) Rz(roll_e) x``, so the forearm direction seen from the elbow frame,
``f = R_e^T w``, equals ``(cos e, sin e cos y, sin e sin y)``: ``|e| = acos(f_x)`` with the sign
fixed by the robot's elbow-roll range (negative on the left arm, positive on the right) and
``yaw = atan2(sign(e) f_z, sign(e) f_y)``. The right arm is the mirror (``L1 -> -L1``).

Limits: shoulder angles are clipped first, and the forearm is then solved in the *clipped*
shoulder frame, so an unreachable upper arm still gets the best forearm. With a straight elbow
(``|sin e|`` below ``straight_tol``) the elbow yaw is undefined; the solver keeps the last
defined yaw of the sequence (or ``rest_yaw`` before any), which also avoids yaw flips while the
arm passes through the straight pose. Yaw outside its range goes to the circularly nearer limit.
Head, wrist-yaw and hand joints are held at zero (clamped into range).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from c3po.baselines.base import Method
from c3po.data.align import unit
from c3po.objectives.metrics import angle_errors_deg
from c3po.objectives.reward import arm_keypoints, arm_skeleton
from c3po.utils.errors import C3POError

NAO_JOINTS: tuple[str, ...] = (
    "HeadYaw", "HeadPitch",
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw", "LHand",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw", "RHand",
)  # fmt: skip


#: The four arm joints the closed form solves, without the side's L / R prefix.
ARM_JOINTS: tuple[str, ...] = ("ShoulderPitch", "ShoulderRoll", "ElbowYaw", "ElbowRoll")


@dataclass(frozen=True)
class ArmGeometry:
    """Left-arm geometry of a NAO-like arm (the right arm is its mirror).

    ``elbow_offset`` is the elbow-yaw joint position in the shoulder-roll frame, ``elbow_pitch``
    the fixed pitch of the elbow frame relative to that frame (URDF ``rpy``), and ``limits`` the
    default joint ranges in NAO joint order (used when the robot does not supply its own).
    """

    elbow_offset: tuple[float, float, float]
    elbow_pitch: float
    limits: tuple[tuple[float, float], ...]


_Y, _H, _SP, _WY = 2.08567, (0, 1), 2.08567, 1.82387
GEOMETRIES: dict[str, ArmGeometry] = {
    "nao": ArmGeometry(
        elbow_offset=(0.105, 0.015, 0.0),
        elbow_pitch=0.0,
        limits=(
            (-_Y, _Y), (-0.6720, 0.5149),
            (-_SP, _SP), (-0.314159, 1.32645), (-_Y, _Y), (-1.54462, -0.0349066), (-_WY, _WY), _H,
            (-_SP, _SP), (-1.32645, 0.314159), (-_Y, _Y), (0.0349066, 1.54462), (-_WY, _WY), _H,
        ),
    ),
    "pepper": ArmGeometry(
        elbow_offset=(0.1812, 0.015, 0.00013),
        elbow_pitch=-0.157079,
        limits=(
            (-_Y, _Y), (-0.7069, 0.6370),
            (-_SP, _SP), (0.00872665, 1.56207), (-_Y, _Y), (-1.56207, -0.00872665), (-_WY, _WY), _H,
            (-_SP, _SP), (-1.56207, -0.00872665), (-_Y, _Y), (0.00872665, 1.56207), (-_WY, _WY), _H,
        ),
    ),
}  # fmt: skip


def _rot_y(a: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(a), torch.sin(a)
    z, o = torch.zeros_like(a), torch.ones_like(a)
    return torch.stack((c, z, s, z, o, z, -s, z, c), -1).reshape(*a.shape, 3, 3)


def _rot_x(a: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(a), torch.sin(a)
    z, o = torch.zeros_like(a), torch.ones_like(a)
    return torch.stack((o, z, z, z, c, -s, z, s, c), -1).reshape(*a.shape, 3, 3)


def _rot_z(a: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(a), torch.sin(a)
    z, o = torch.zeros_like(a), torch.ones_like(a)
    return torch.stack((c, -s, z, s, c, z, z, z, o), -1).reshape(*a.shape, 3, 3)


def _wrap(a: torch.Tensor) -> torch.Tensor:
    return torch.remainder(a + math.pi, 2 * math.pi) - math.pi


def clip_circular(a: torch.Tensor, lo: float, hi: float) -> torch.Tensor:
    """Clip angles ``a`` in (-pi, pi] to ``[lo, hi]``, going to the circularly nearer bound."""
    inside = (a >= lo) & (a <= hi)
    to_hi = torch.remainder(a - hi, 2 * math.pi)
    to_lo = torch.remainder(lo - a, 2 * math.pi)
    clipped = torch.where(to_hi <= to_lo, torch.full_like(a, hi), torch.full_like(a, lo))
    return torch.where(inside, a, clipped)


def forward_fill(values: torch.Tensor, valid: torch.Tensor, initial: torch.Tensor) -> torch.Tensor:
    """Replace invalid entries of ``values [T]`` by the last valid one (``initial`` before any)."""
    t = torch.arange(values.shape[0])
    last = torch.cummax(torch.where(valid, t, torch.full_like(t, -1)), 0).values
    filled = values[last.clamp_min(0)]
    return torch.where(last >= 0, filled, initial.expand_as(values))


def solve_arm(
    upper: torch.Tensor,
    lower: torch.Tensor,
    geometry: ArmGeometry,
    side: int,
    limits: torch.Tensor,
    straight_tol: float = 1e-3,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Shoulder pitch, shoulder roll, elbow yaw, elbow roll ``[T]`` of one arm, and a mask.

    ``upper`` and ``lower`` are segment vectors ``[T, 3]`` (elbow - shoulder, wrist - elbow) in
    the torso frame; ``side`` is +1 for the left arm, -1 for the right; ``limits [4, 2]`` are
    the ranges of the four joints. The mask ``[T]`` is True where the elbow yaw is defined;
    elsewhere the returned yaw is NaN for the caller to fill. Angles are clipped to limits.
    """
    ox, oy, oz = geometry.elbow_offset
    oy = side * oy
    rho = math.hypot(ox, oy)
    norm_o = math.sqrt(ox * ox + oy * oy + oz * oz)
    phi = math.atan2(oy, ox)
    u = unit(upper)
    w = unit(lower)
    offset = torch.tensor((ox, oy, oz), dtype=u.dtype) / norm_o
    x_axis = torch.tensor((1.0, 0.0, 0.0), dtype=u.dtype)
    beta = torch.full(u.shape[:-1], geometry.elbow_pitch, dtype=u.dtype)
    e_lo, e_hi = float(limits[3, 0]), float(limits[3, 1])
    sign = -1.0 if e_hi <= 0.0 else 1.0

    # roll + phi and pi - (roll + phi) give the same u_y: two shoulder solutions (the second
    # with the arm turned over). Each is clipped and completed with its forearm; the one whose
    # two segments land closer to the targets is kept.
    base = torch.asin((u[..., 1] * norm_o / rho).clamp(-1.0, 1.0))
    best = None
    for branch in (base, math.pi - base):
        roll = _wrap(branch - phi).clamp(float(limits[1, 0]), float(limits[1, 1]))
        theta0 = torch.atan2(torch.full_like(roll, -oz), rho * torch.cos(roll + phi))
        pitch = _wrap(torch.atan2(-u[..., 2], u[..., 0]) - theta0)
        pitch = clip_circular(pitch, float(limits[0, 0]), float(limits[0, 1]))
        shoulder = _rot_y(pitch) @ _rot_z(roll)
        frame = shoulder @ _rot_y(beta)
        f = (frame.transpose(-1, -2) @ w.unsqueeze(-1)).squeeze(-1)
        elbow = (sign * torch.acos(f[..., 0].clamp(-1.0, 1.0))).clamp(e_lo, e_hi)
        defined = torch.hypot(f[..., 1], f[..., 2]) > straight_tol
        yaw = torch.atan2(sign * f[..., 2], sign * f[..., 1])
        yaw = clip_circular(yaw, float(limits[2, 0]), float(limits[2, 1]))
        yaw = torch.where(defined, yaw, torch.zeros_like(yaw))
        reached_u = (shoulder @ offset.unsqueeze(-1)).squeeze(-1)
        reached_w = (frame @ _rot_x(yaw) @ _rot_z(elbow) @ x_axis.unsqueeze(-1)).squeeze(-1)
        score = (reached_u * u).sum(-1) + (reached_w * w).sum(-1)
        cand = (score, pitch, roll, yaw, elbow, defined)
        if best is None:
            best = cand
        else:
            take = score > best[0] + 1e-9
            best = tuple(torch.where(take, n, o) for n, o in zip(cand, best, strict=True))
    _, pitch, roll, yaw, elbow, defined = best
    yaw = torch.where(defined, yaw, torch.full_like(yaw, float("nan")))
    return pitch, roll, yaw, elbow, defined


class AnalyticSolver(Method):
    """The closed-form NAO / Pepper arm solver as a :class:`Method` (see the module docstring)."""

    name = "analytic"
    sequential = False  # the only memory is the last defined elbow yaw, filled in vectorised

    def __init__(
        self,
        robot: object | None = None,
        geometry: ArmGeometry | str = "nao",
        joint_names: tuple[str, ...] | list[str] | None = None,
        limits: torch.Tensor | None = None,
        straight_tol: float = 1e-3,
        rest_yaw: float = 0.0,
    ) -> None:
        super().__init__(robot)
        if isinstance(geometry, str):
            if geometry not in GEOMETRIES:
                raise C3POError(
                    f"analytic solver: no closed form for robot {geometry!r} "
                    f"(available: {', '.join(GEOMETRIES)}); use --method ik or oracle"
                )
            geometry = GEOMETRIES[geometry]
        self.geometry = geometry
        names = tuple(joint_names if joint_names is not None else NAO_JOINTS)
        missing = [j for j in NAO_JOINTS if j not in names]
        if missing:
            raise C3POError(f"analytic solver: robot has no joint {missing[0]!r}")
        self.joint_names = names
        self._index = {j: names.index(j) for j in NAO_JOINTS}
        default = torch.tensor(geometry.limits, dtype=torch.float32)
        if limits is None:
            lim = torch.zeros(len(names), 2)
            lim[:, 0], lim[:, 1] = -math.inf, math.inf
            for k, j in enumerate(NAO_JOINTS):
                lim[self._index[j]] = default[k]
        else:
            lim = torch.as_tensor(limits, dtype=torch.float32)
        self.limits = lim
        self.straight_tol = straight_tol
        self.rest_yaw = rest_yaw
        self._last_yaw = {1: None, -1: None}

    @classmethod
    def for_robot(cls, robot: object, **kwargs: object) -> AnalyticSolver:
        """Solver for a loaded robot, using its joint order and limits; NAO and Pepper only.

        The closed form is chosen by the robot's name, so it is checked against the robot's
        own kinematics first (:func:`closed_form_error_deg`): a user's folder that is called
        ``nao`` but has other arms gets a one-line error, not silently wrong angles.
        """
        name = str(getattr(robot, "name", "")).lower()
        solver = cls(
            robot,
            geometry=name,
            joint_names=tuple(robot.joint_names),
            limits=robot.limits,
            **kwargs,
        )
        error = closed_form_error_deg(robot, solver)
        if error > CLOSED_FORM_TOL_DEG:
            root = getattr(robot, "root", None)
            where = f" ({root})" if root is not None else ""
            raise C3POError(
                f"analytic solver: robot {name!r}{where} does not have the {name} arm geometry "
                f"(the closed form misses its own poses by up to {error:.1f} deg); "
                "use --method ik or oracle"
            )
        return solver

    def reset(self) -> None:
        self._last_yaw = {1: None, -1: None}

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        kp = arm_keypoints(skeletons).double()
        n = len(self.joint_names)
        neutral = torch.zeros(n, dtype=torch.float64).clamp(
            self.limits[:, 0].double(), self.limits[:, 1].double()
        )
        q = neutral.expand(kp.shape[0], n).clone()
        for side, prefix, base in ((1, "L", 0), (-1, "R", 3)):
            idx = [self._index[prefix + j] for j in ARM_JOINTS]
            lim = self.limits[idx].double()
            upper = kp[:, base + 1] - kp[:, base]
            lower = kp[:, base + 2] - kp[:, base + 1]
            pitch, roll, yaw, elbow, defined = solve_arm(
                upper, lower, self.geometry, side, lim, self.straight_tol
            )
            last = self._last_yaw[side]
            initial = torch.tensor(self.rest_yaw if last is None else last, dtype=yaw.dtype).clamp(
                float(lim[2, 0]), float(lim[2, 1])
            )
            yaw = forward_fill(yaw, defined, initial)
            if yaw.numel():
                self._last_yaw[side] = float(yaw[-1])
            q[:, idx[0]], q[:, idx[1]], q[:, idx[2]], q[:, idx[3]] = pitch, roll, yaw, elbow
        return q.float()


CLOSED_FORM_TOL_DEG = 1.0


def closed_form_error_deg(robot: object, solver: AnalyticSolver, poses: int = 64) -> float:
    """Largest arm-segment direction error (deg) of ``solver`` on ``robot``'s own random poses.

    Poses are uniform inside the limits (fixed seed); each is turned into a skeleton by the
    robot's forward kinematics and solved back. Below a degree for NAO and Pepper.
    """
    gen = torch.Generator().manual_seed(0)
    q = robot.random_q(poses, generator=gen, dtype=torch.float64)
    with torch.no_grad():
        target = robot.keypoints(q)
        skeleton = arm_skeleton(target)
        solver.reset()
        reached = robot.keypoints(solver(skeleton).double())
        solver.reset()
    return float(angle_errors_deg(target, reached).max())


def has_closed_form(robot: object) -> bool:
    """True when ``robot`` is NAO or Pepper by name and the closed form fits its kinematics."""
    if str(getattr(robot, "name", "")).lower() not in GEOMETRIES:
        return False
    try:
        AnalyticSolver.for_robot(robot)
    except C3POError:
        return False
    return True
