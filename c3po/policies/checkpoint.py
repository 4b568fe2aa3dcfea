"""Checkpoints: atomic, self-describing ``torch.save`` files.

Every checkpoint carries the robot name and joint order it was trained for, the resolved recipe,
the versions of the packages that wrote it and a ``kind`` (e.g. ``"phase1"``). Loading checks
the robot and joint order when asked to, so that a NAO network is never silently driven with
Baxter's joint vector. Files are written to a temporary name in the same folder and moved into
place with :func:`os.replace`: an interrupted write never leaves a half-written checkpoint
under the final name.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from c3po.utils.atomic import atomic_path
from c3po.utils.errors import C3POError, InputFileError

FORMAT = "c3po-checkpoint"
FORMAT_VERSION = 1


def package_versions() -> dict[str, str]:
    """Versions of c3po and of the packages whose behaviour a checkpoint depends on."""
    from importlib import metadata

    out = {}
    for dist in ("c3po", "torch", "torchrl", "tensordict", "mujoco", "numpy"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    return out


@dataclass
class Checkpoint:
    """A loaded checkpoint: metadata plus ``state`` (state dicts and tensors by name)."""

    kind: str
    robot: str
    joint_names: list[str]
    recipe: dict[str, Any]
    state: dict[str, Any]
    extra: dict[str, Any] = field(default_factory=dict)
    versions: dict[str, str] = field(default_factory=dict)
    path: Path | None = None


def save_checkpoint(
    path: str | os.PathLike,
    *,
    kind: str,
    robot: str,
    joint_names: Sequence[str],
    recipe: Mapping[str, Any],
    state: Mapping[str, Any],
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """Write a checkpoint atomically (temp file + fsync + ``os.replace``); returns its path."""
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "kind": kind,
        "robot": robot,
        "joint_names": list(joint_names),
        "recipe": dict(recipe),
        "versions": package_versions(),
        "state": dict(state),
        "extra": dict(extra or {}),
    }
    with atomic_path(path, fsync=True) as tmp:
        torch.save(payload, tmp)
    return path


def load_checkpoint(
    path: str | os.PathLike,
    *,
    kind: str | None = None,
    robot: str | None = None,
    joint_names: Sequence[str] | None = None,
) -> Checkpoint:
    """Read a checkpoint, checking its kind, robot and joint order when given.

    Raises :class:`InputFileError` for a missing, truncated or foreign file and
    :class:`C3POError` when it belongs to another robot or joint order.
    """
    import torch

    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "no such checkpoint file")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, bad pickle, not a torch file at all
        reason = " ".join(str(exc).split())[:120] or type(exc).__name__
        raise InputFileError(
            path, f"not a readable checkpoint (truncated or corrupt: {reason})"
        ) from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise InputFileError(path, "not a c3po checkpoint")
    if payload.get("format_version", 0) > FORMAT_VERSION:
        raise InputFileError(
            path, f"checkpoint format {payload['format_version']} is newer than this c3po reads"
        )
    missing = [k for k in ("kind", "robot", "joint_names") if k not in payload]
    if missing:
        raise InputFileError(path, f"checkpoint lacks the field '{missing[0]}'")
    ckpt = Checkpoint(
        kind=payload["kind"],
        robot=payload["robot"],
        joint_names=list(payload["joint_names"]),
        recipe=payload.get("recipe", {}),
        state=payload.get("state", {}),
        extra=payload.get("extra", {}),
        versions=payload.get("versions", {}),
        path=path,
    )
    if kind is not None and ckpt.kind != kind:
        raise InputFileError(path, f"checkpoint holds {ckpt.kind!r}, expected {kind!r}")
    if robot is not None and ckpt.robot != robot:
        raise C3POError(f"{path}: checkpoint was trained for robot {ckpt.robot!r}, not {robot!r}")
    if joint_names is not None and list(joint_names) != ckpt.joint_names:
        raise C3POError(
            f"{path}: joint order differs from the robot's "
            f"(checkpoint: {', '.join(ckpt.joint_names)})"
        )
    return ckpt


def rng_state() -> dict[str, Any]:
    """The global generators a run draws from: torch's CPU generator and, where CUDA is up,
    every CUDA device's (:func:`set_rng_state` puts them back)."""
    import torch

    state: dict[str, Any] = {"torch": torch.get_rng_state()}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: Any) -> None:
    """Restore :func:`rng_state` (or a bare CPU generator state, as older checkpoints hold)."""
    import torch

    if torch.is_tensor(state):
        state = {"torch": state}
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])
