"""The package ships its robots and recipes, and its citation file is valid CFF 1.2.0."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def test_wheel_contains_robot_folders_and_recipes(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "--no-build-isolation",
         "-q", "-w", str(tmp_path)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    (wheel,) = tmp_path.glob("c3po-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    robots = sorted(p.parent.name for p in (REPO / "robots").glob("*/robot.yaml"))
    assert {"nao", "pepper", "baxter", "c3po"} <= set(robots)
    for robot in robots:
        folder = REPO / "robots" / robot
        for f in folder.iterdir():
            assert f"c3po/robots/{robot}/{f.name}" in names, f"{f} missing from the wheel"
    for recipe in (REPO / "recipes").glob("*.yaml"):
        assert f"c3po/recipes/{recipe.name}" in names
    for sub in ("envs", "objectives", "robots"):
        assert f"c3po/{sub}/__init__.py" in names
        assert not any(n.startswith(f"{sub}/") for n in names), "generic top-level package leaked"
    # every module of the c3po folder ships (c3po bench and the data side import them)
    for module in (REPO / "c3po").rglob("*.py"):
        assert f"c3po/{module.relative_to(REPO / 'c3po').as_posix()}" in names, module


def test_citation_file_is_cff_1_2_with_the_paper_as_preferred_citation():
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    for key in ("message", "title", "authors", "type", "version"):
        assert cff[key], key
    pref = cff["preferred-citation"]
    assert pref["type"] in {"conference-paper", "article"}
    assert "C-3PO" in pref["title"]
    assert [a["family-names"] for a in pref["authors"]] == ["Kim", "Lee"]
    assert all("name" in a or "family-names" in a for a in cff["authors"])
