"""Benchmarks live in c3po.bench (shipped); benchmarks/ holds thin entry points into it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from c3po.bench import AREAS, available
from c3po.cli import main

REPO = Path(__file__).resolve().parents[1]


def test_every_area_is_a_module_with_run() -> None:
    benches = available()
    assert list(benches) == list(AREAS)
    assert all(callable(run) for run in benches.values())


def test_keypoint_figures_run_on_one_thread(capsys: pytest.CaptureFixture) -> None:
    threads = torch.get_num_threads()
    assert main(["bench", "--only", "robots", "--quick", "--json"]) == 0
    assert torch.get_num_threads() == threads  # the count is restored
    lines = capsys.readouterr().out.strip().splitlines()
    figures = json.loads(lines[-1])["robots"]
    kinematics = [k for k in figures if k.startswith("keypoints")]
    assert sorted(kinematics) == [
        "keypoints_grad_poses_per_s_b4096_1thread", "keypoints_poses_per_s_b4096_1thread",
    ]  # fmt: skip
    assert all(figures[k] > 0 for k in kinematics)
    assert any("keypoints_poses_per_s_b4096_1thread" in line for line in lines[:-1])


@pytest.fixture(scope="module")
def small_data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from c3po.data.prepare import prepare
    from c3po.data.synth import generate_dataset

    root = tmp_path_factory.mktemp("bench-data")
    generate_dataset(root / "raw", scenes_per_class=2, seed=0, clean=True)
    prepare(root / "raw", root / "data.npz", seed=0)
    return root / "data.npz"


def test_phase1_beta_sweep(small_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from c3po.bench.phase1 import BETA_COLUMNS, beta_main

    out = tmp_path / "rows.json"
    args = ["budget=smoke", f"data={small_data}", "--betas", "0", "0.01", "--normalize", "off"]
    assert beta_main([*args, "--json", str(out)]) == 0
    rows = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [r["beta"] for r in rows] == [0.0, 0.01] and rows == json.loads(out.read_text())
    for row in rows:
        assert set(BETA_COLUMNS) <= set(row) and row["normalize"] is False
        assert row["skeleton_err_cm"] > 0 and len(row["robot_latent_std"]) == 7


def test_phase1_beta_bad_override_is_one_line(capsys: pytest.CaptureFixture) -> None:
    from c3po.bench.phase1 import beta_main

    assert beta_main(["phase1.nosuch=1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("phase1_beta: error:") and "nosuch" in err and "\n" not in err


def test_benchmark_script_is_an_entry_point() -> None:
    res = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "phase1_beta.py"), "--help"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "--betas" in res.stdout and "--normalize" in res.stdout
