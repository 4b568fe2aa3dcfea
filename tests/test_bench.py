"""Benchmarks live in c3po.bench (shipped); benchmarks/ holds thin entry points into it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from c3po.bench import AREAS, ON_REQUEST, available
from c3po.cli import main

REPO = Path(__file__).resolve().parents[1]


def test_every_area_is_a_module_with_run() -> None:
    benches = available()
    assert list(benches) == list(AREAS)
    assert all(callable(run) for run in benches.values())
    assert set(ON_REQUEST) <= set(AREAS)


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


# Phase-2 areas, run with tiny sizes: the figure names and their relations, never the speed.
TINY_PPO = (
    "phase2.ppo.frames_per_batch=32", "phase2.ppo.minibatch_size=16", "phase2.ppo.epochs=1",
    "phase2.model.hidden_size=16", "phase2.model.num_layers=1", "phase2.env.num_envs=4",
)  # fmt: skip


def test_env_area_figures() -> None:
    from c3po.bench import env

    figures = env.run(steps=2, repeats=1)
    assert sorted(figures) == sorted(
        f"{kind}_frames_per_s_n{n}" for kind in ("env", "base_env") for n in (8, 32, 64)
    )
    assert all(v > 0 for v in figures.values())


def test_env_sweep_prints_one_line_per_setting(capsys: pytest.CaptureFixture) -> None:
    from c3po.bench.env import main as env_main

    args = ["--num-envs", "2", "3", "--sim", "kinematic", "--steps", "2", "--repeats", "1"]
    assert env_main(args) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("robot nao, 2 steps") and len(lines) == 3
    assert [line.split()[:2] for line in lines[1:]] == [["kinematic", "N=2"], ["kinematic", "N=3"]]
    with pytest.raises(SystemExit) as exc:
        env_main(["--sim", "nosuch"])
    assert exc.value.code == 2


def test_phase2_area_figures() -> None:
    from c3po.bench import phase2

    figures = phase2.run(rollouts=1, overrides=TINY_PPO, collectors=[("async", 1)])
    assert sorted(figures) == [
        "phase2_async_collect_frames_per_s", "phase2_async_frames_per_s",
        "phase2_async_over_single", "phase2_async_update_frames_per_s",
        "phase2_collect_frames_per_s", "phase2_frames_per_s", "phase2_recipe_frames_estimate_min",
        "phase2_update_frames_per_s",
    ]  # fmt: skip
    for kind in ("", "async_"):
        collect = figures[f"phase2_{kind}collect_frames_per_s"]
        update = figures[f"phase2_{kind}update_frames_per_s"]
        # one rollout: the total is the harmonic combination of its two parts
        assert figures[f"phase2_{kind}frames_per_s"] == pytest.approx(
            1 / (1 / collect + 1 / update)
        )
    assert figures["phase2_async_over_single"] == pytest.approx(
        figures["phase2_async_frames_per_s"] / figures["phase2_frames_per_s"]
    )
    assert figures["phase2_recipe_frames_estimate_min"] == pytest.approx(
        1_000_000 / figures["phase2_frames_per_s"] / 60  # nao-paper: the paper's 1M frames
    )


def test_phase2_trainer_is_the_recipe_setup() -> None:
    from c3po.bench.env import load_bench_recipe
    from c3po.bench.phase2 import make_trainer

    trainer = make_trainer(load_bench_recipe("nao-paper", TINY_PPO))
    assert trainer.env.batch_size == torch.Size([4])
    assert trainer.critic.in_keys == ["cyclic_state"]  # the paper's cyclic critic
    assert type(trainer.loss.value_estimator).__name__ == "GAE"
    assert trainer.optim.defaults["fused"] is True
    ((data, seconds),) = trainer.batches(1)
    assert data.numel() == 32 and seconds > 0
    before = [p.clone() for p in trainer.policy.parameters()]
    stats = trainer.update(data)
    assert {"train/loss_objective", "train/loss_critic"} <= set(stats)
    assert any(
        not torch.equal(a, b) for a, b in zip(before, trainer.policy.parameters(), strict=True)
    )


def test_phase2_choices_figures() -> None:
    from c3po.bench.phase2 import run_choices

    figures = run_choices(repeats=1, rollouts=1, overrides=TINY_PPO, compile_nets=False)
    variants = [  # (metric, the recipe's choice, the alternatives)
        ("update_frames_per_s", "threads1", ["threads2"]),
        ("update_frames_per_s", "fused", ["foreach", "forloop"]),
        ("update_frames_per_s", "nonfunctional", ["functional"]),
        ("update_frames_per_s", "unshifted", ["shifted"]),
        ("update_frames_per_s", "float32", ["bfloat16"]),
        ("update_frames_per_s", "torchrl", ["bare"]),
        ("collect_frames_per_s", "n8", ["n32"]),
    ]
    expected = set()
    for metric, base, others in variants:
        expected |= {f"{metric}_{v}" for v in [base, *others]}
        for other in others:
            ratio = figures[f"{metric}_{other}_over_{base}"]
            assert ratio == pytest.approx(
                figures[f"{metric}_{other}"] / figures[f"{metric}_{base}"]
            )
            expected.add(f"{metric}_{other}_over_{base}")
    assert set(figures) == expected | {"gae_pass_s", "update_gae_share"}
    assert all(v > 0 for v in figures.values())


def test_choices_run_only_when_named(monkeypatch: pytest.MonkeyPatch) -> None:
    import c3po.bench as bench

    calls: list[str] = []

    def fake(area: str):
        return lambda quick=False: calls.append(area) or {"x": 1.0}

    monkeypatch.setattr(bench, "available", lambda: {a: fake(a) for a in AREAS})
    assert main(["bench", "--quick"]) == 0
    assert calls == [a for a in AREAS if a != "phase2_choices"]
    calls.clear()
    assert main(["bench", "--only", "phase2_choices"]) == 0
    assert calls == ["phase2_choices"]


def test_inference_area_figures() -> None:
    """Every way of running the deployed policy is timed (after its commands were checked
    against the step function), with its ratio to RetargetPolicy's figure."""
    from c3po.bench import inference

    tiny = ["phase2.model.hidden_size=16", "phase2.model.num_layers=1"]
    figures = inference.run(quick=True, overrides=tiny, other=(8, 1), batch=8, repeats=1)
    ways = ["policy", "step", "jit", "onnx", "onnx_noopt"]
    expected = {f"{w}_latency_ms" for w in ways}
    expected |= {f"{w}_frames_per_s" for w in [*ways, "onnx_threads2", "step_threads2"]}
    expected |= {f"paper_{name}" for name in expected}
    expected |= {f"{w}_latency_over_policy" for w in ways[1:]}
    expected |= {
        f"{w}_throughput_over_policy" for w in [*ways[1:], "onnx_threads2", "step_threads2"]
    }
    assert set(figures) == expected
    assert all(v > 0 for v in figures.values())
    assert figures["onnx_latency_over_policy"] == pytest.approx(
        figures["policy_latency_ms"] / figures["onnx_latency_ms"]
    )
    assert figures["step_throughput_over_policy"] == pytest.approx(
        figures["step_frames_per_s"] / figures["policy_frames_per_s"]
    )
