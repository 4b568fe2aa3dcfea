"""Which robot a name or path means, importable without torch or MuJoCo.

The commands check a robot name before they import the heavy libraries, so a typo fails in a
fraction of a second. A packaged robot's name is matched in any case (``NAO`` is ``nao``); an
unknown name gets the closest packaged one as a suggestion. :func:`c3po.robots.load_robot`
resolves its argument here too, so every command accepts the same spellings.
"""

from __future__ import annotations

import difflib
from pathlib import Path

from c3po.utils.errors import C3POError

PACKAGE_DIR = Path(__file__).resolve().parent

#: The simulation modes, by the one name (``sim``) recipes, commands and the simulator use.
SIM_MODES: tuple[str, ...] = ("servo", "kinematic")


def list_robots() -> list[str]:
    """Names of the robots shipped with the package (folders holding a ``robot.yaml``)."""
    return sorted(p.parent.name for p in PACKAGE_DIR.glob("*/robot.yaml"))


def packaged_name(name: str) -> str | None:
    """The packaged robot ``name`` stands for, matched in any case (None: no such robot).

    Only a bare name (a string without ``/``) can name a packaged robot.
    """
    if "/" in name or "\\" in name:
        return None
    wanted = name.strip().lower()
    return next((robot for robot in list_robots() if robot.lower() == wanted), None)


def suggest_robot(name: str) -> str | None:
    """The packaged robot closest to the unknown ``name`` (difflib), or None if none is close."""
    robots = list_robots()
    lowered = {robot.lower(): robot for robot in robots}
    close = difflib.get_close_matches(name.strip().lower(), list(lowered), n=1, cutoff=0.6)
    return lowered[close[0]] if close else None


def unknown_robot(name: str) -> C3POError:
    """The one-line error for a robot name that is neither packaged nor a path."""
    available = ", ".join(list_robots()) or "none"
    close = suggest_robot(name)
    hint = f"; did you mean {close}?" if close else ""
    return C3POError(
        f"unknown robot {name!r} (available: {available}; or give a robot folder){hint}"
    )


def resolve_robot_yaml(name_or_path: str | Path) -> Path:
    """The ``robot.yaml`` of a packaged robot name (any case), a folder, or the file itself.

    A bare name (no ``/``) given as a string means the packaged robot when one exists; write
    ``./name`` for a folder of the same name in the current directory.
    """
    text = str(name_or_path)
    if isinstance(name_or_path, str):
        packaged = packaged_name(text)
        if packaged is not None:  # a bare name is a packaged robot, even if a folder is named so
            return PACKAGE_DIR / packaged / "robot.yaml"
    path = Path(name_or_path).expanduser()
    if path.is_dir():
        if not (path / "robot.yaml").is_file():
            raise C3POError(f"{path}: no robot.yaml in this folder")
        return path / "robot.yaml"
    if path.is_file():
        return path
    raise unknown_robot(text)


def check_robot(name_or_path: str | Path | None) -> str | Path | None:
    """``name_or_path`` with a packaged name in its canonical spelling (``NAO`` -> ``nao``);
    a one-line error when it names no robot (None passes: the caller's default applies).

    Cheap (no torch, no MuJoCo): a command calls it before its heavy imports.
    """
    if name_or_path is None:
        return None
    resolve_robot_yaml(name_or_path)
    if isinstance(name_or_path, str):
        return packaged_name(name_or_path) or name_or_path
    return name_or_path
