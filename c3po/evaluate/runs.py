"""What an evaluation takes from a ``c3po train`` run folder: robot, data, checkpoints."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from c3po.utils.errors import C3POError


@dataclass
class RunInfo:
    """The parts of a run folder (or of a bare ``phase1.pt`` file) an evaluation uses.

    ``robot`` and ``data`` come from the run's ``recipe.yaml`` (None when it does not say);
    ``phase1`` / ``phase2`` are the checkpoint files present (None when absent).
    """

    path: Path
    robot: str | None
    data: str | None
    phase1: Path | None
    phase2: Path | None

    def checkpoint(self, phase: int) -> Path | None:
        """The phase-1 or phase-2 checkpoint of the run (None when it has none)."""
        return {1: self.phase1, 2: self.phase2}[phase]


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
        from c3po.utils.yamlio import read_yaml

        cfg = read_yaml(recipe) or {}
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
