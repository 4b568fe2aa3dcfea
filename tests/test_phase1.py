import json

import numpy as np
import pytest
import torch

from c3po.cli import main
from c3po.data.prepare import save_npz
from c3po.data.prepared import load_prepared
from c3po.policies.networks import robot_vae, skeleton_vae
from c3po.policies.phase1_models import load_phase1
from c3po.robots import load_robot
from c3po.train import phase1
from c3po.train.loggers import read_scalar
from c3po.train.phase1 import (
    Phase1Data,
    denoising,
    fit,
    joint_distance_cm,
    latent_stats,
    robot_error_deg,
)
from c3po.train.recipe import load_recipe
from c3po.train.run import train
from c3po.utils.errors import C3POError


def _skeletons(rng, n):
    base = rng.normal(0.0, 0.3, size=(1, 25, 3))
    phase = rng.uniform(0, 2 * np.pi, size=(n, 1, 1))
    clean = base + 0.1 * np.sin(phase + np.arange(25)[None, :, None])
    return clean.astype(np.float32), (clean + rng.normal(0, 0.02, clean.shape)).astype(np.float32)


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    """A small prepared dataset file (same layout as `c3po data prepare` writes)."""
    rng = np.random.default_rng(0)
    arrays = {}
    for part, n in (("train", 600), ("test", 120)):
        clean, x = _skeletons(rng, n)
        arrays.update({
            f"{part}_x": x, f"{part}_clean": clean,
            f"{part}_scene": np.zeros(n, np.int32), f"{part}_class": np.zeros(n, np.int64),
            f"{part}_frame": np.arange(n, dtype=np.int32),
        })  # fmt: skip
    arrays.update(scenes=np.array(["S001C001P001R001A022"]), classes=np.array(["cheer_up"]))
    arrays["meta"] = np.array(json.dumps({"source": "test"}))
    path = tmp_path_factory.mktemp("data") / "tiny.npz"
    save_npz(path, arrays)
    load_prepared(path)  # the file is valid for the real loader
    return path


def _smoke(tiny_data, run_dir, *extra):
    return load_recipe(
        "nao",
        ["phases=[1]", "budget=smoke", f"data={tiny_data}", f"run_dir={run_dir}", *extra],
    )


def test_train_phase1_writes_run_folder(tiny_data, tmp_path):
    run_dir = tmp_path / "run"
    summary = train(_smoke(tiny_data, run_dir), progress=False, echo=False)
    for name in ("recipe.yaml", "phase1.pt", "summary.json"):
        assert (run_dir / name).is_file()
    assert not (run_dir / "phase1_last.pt").exists()
    on_disk = json.loads((run_dir / "summary.json").read_text())
    fig = on_disk["phases"]["1"]
    assert fig == summary["phases"]["1"] and fig["skipped"] is False
    assert fig["skeleton_train_frames"] == 600 and fig["robot_train_frames"] == 2700
    assert 0 < fig["skeleton_err_cm"] < 100 and 0 < fig["robot_err_deg"] < 90
    assert len(fig["robot_latent_std"]) == 7
    assert load_recipe(run_dir / "recipe.yaml").phase1.epochs == 1  # resolved, reloadable
    assert [s for s, _ in read_scalar(run_dir, "train/loss_skeleton")] == [1]
    assert read_scalar(run_dir, "eval/skeleton_err_cm")[0][1] == pytest.approx(
        fig["skeleton_err_cm"]
    )

    nao = load_robot("nao")
    models = load_phase1(run_dir, robot=nao)
    q = torch.zeros(3, nao.n)
    assert models.robot.reconstruct(q).shape == (3, nao.n)
    assert models.skeleton.latent(torch.zeros(2, 75)).shape == (2, 7)
    with pytest.raises(C3POError) as err:
        load_phase1(run_dir, robot=load_robot("baxter"))
    assert "nao" in str(err.value) and "baxter" in str(err.value)
    assert "\n" not in str(err.value)

    # Reusing the folder needs resume=true; then phase 1 is skipped, unless settings changed.
    with pytest.raises(C3POError, match="resume=true"):
        train(_smoke(tiny_data, run_dir), progress=False, echo=False)
    again = train(_smoke(tiny_data, run_dir, "resume=true"), progress=False, echo=False)
    assert again["phases"]["1"]["skipped"] is True
    # Keys that change speed or reporting only do not void the finished phase.
    speed_only = _smoke(tiny_data, run_dir, "resume=true", "phase1.num_threads=2")
    assert train(speed_only, progress=False, echo=False)["phases"]["1"]["skipped"] is True
    assert again["phases"]["1"]["skeleton_err_cm"] == fig["skeleton_err_cm"]
    changed = train(
        _smoke(tiny_data, run_dir, "resume=true", "phase1.beta=0.01"), progress=False, echo=False
    )
    assert changed["phases"]["1"]["skipped"] is False
    # The retrained phase replaces the metrics of the first one instead of appending to them.
    assert [s for s, _ in read_scalar(run_dir, "train/loss_skeleton")] == [1]
    assert read_scalar(run_dir, "eval/skeleton_err_cm") == [
        (1, pytest.approx(changed["phases"]["1"]["skeleton_err_cm"]))
    ]
    train(_smoke(tiny_data, run_dir, "overwrite=true"), progress=False, echo=False)
    assert [s for s, _ in read_scalar(run_dir, "perf/phase1_fps")] == [1]


def test_interrupted_phase1_resumes_from_last_epoch(tiny_data, tmp_path, monkeypatch):
    run_dir = tmp_path / "run"

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(phase1, "evaluate", interrupt)
    with pytest.raises(KeyboardInterrupt):
        train(_smoke(tiny_data, run_dir), progress=False, echo=False)
    partial = torch.load(run_dir / "phase1_last.pt", weights_only=True)
    assert partial["extra"]["progress"] == {"epoch": 0} and not (run_dir / "phase1.pt").exists()
    monkeypatch.undo()
    summary = train(_smoke(tiny_data, run_dir, "resume=true"), progress=False, echo=False)
    assert summary["phases"]["1"]["final_loss_skeleton"] is None  # no epoch left to train
    saved = torch.load(run_dir / "phase1.pt", weights_only=True)["state"]["robot_vae"]
    for key, value in partial["state"]["robot_vae"]["state_dict"].items():
        assert torch.equal(saved["state_dict"][key], value)


def test_cli_train_smoke(tiny_data, tmp_path, capsys):
    run_dir = tmp_path / "cli"
    args = ["train", "nao", "phases=[1]", "budget=smoke", f"data={tiny_data}"]
    assert main([*args, f"run_dir={run_dir}", "seed=3", "--no-progress", "--json"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].startswith("c3po train: recipe nao, robot nao, budget smoke, seed 3")
    assert str(run_dir) in out[1] and len(out) < 8  # a short header, not the whole recipe
    assert load_recipe(run_dir / "recipe.yaml").run_dir == str(run_dir)
    summary = json.loads(out[-1])
    assert summary["seed"] == 3 and summary["phases"]["1"]["robot_err_deg"] > 0


def test_robot_vae_options_latent_size_and_joint_coverage(tiny_data, tmp_path):
    """``phase1.robot_latent_dim`` sizes the robot latent (and the phase-1 statistics of it);
    ``phase1.joint_coverage`` replaces that share of the robot VAE's training frames with
    uniform in-limit arm postures, the other joints and the held-out frames untouched."""
    nao = load_robot("nao")
    run_dir = tmp_path / "run"
    extra = ("phase1.robot_latent_dim=4", "phase1.joint_coverage=0.5")
    fig = train(_smoke(tiny_data, run_dir, *extra), progress=False, echo=False)["phases"]["1"]
    assert len(fig["robot_latent_std"]) == 4
    models = load_phase1(run_dir, robot=nao)
    assert models.robot.latent_dim == 4 and models.robot_latent_mean.shape == (4,)
    assert models.skeleton.latent_dim == 7
    assert models.robot.reconstruct(torch.zeros(3, nao.n)).shape == (3, nao.n)

    base = phase1.load_data(_smoke(tiny_data, run_dir), nao)
    covered = phase1.load_data(_smoke(tiny_data, run_dir, *extra), nao)
    torch.testing.assert_close(covered.robot_test, base.robot_test)
    changed = (covered.robot_train != base.robot_train).any(-1)
    assert changed.float().mean() == pytest.approx(0.5, abs=0.01)
    arm = nao.groups["arm"]
    others = [j for j in range(nao.n) if j not in arm]
    torch.testing.assert_close(covered.robot_train[:, others], base.robot_train[:, others])
    lo, hi = nao.limits[arm, 0], nao.limits[arm, 1]
    drawn = covered.robot_train[changed][:, arm]
    assert ((drawn >= lo) & (drawn <= hi)).all()
    # the uniform draws span the limits; the reference motions do not
    span = (drawn.max(0).values - drawn.min(0).values) / (hi - lo)
    assert span.min() > 0.95
    assert phase1.cover_joint_space(base.robot_train, nao, 0.0) is base.robot_train
    with pytest.raises(C3POError, match="phase1.joint_coverage"):
        _smoke(tiny_data, run_dir, "phase1.joint_coverage=1.5")
    with pytest.raises(C3POError, match="phase1.robot_latent_dim"):
        _smoke(tiny_data, run_dir, "phase1.robot_latent_dim=0")


def _fake_data(n_joints=4, n=512):
    g = torch.Generator().manual_seed(0)
    skel = torch.randn(n, 75, generator=g) * 0.1
    q = torch.randn(n, n_joints, generator=g) * 0.5
    return Phase1Data(skel[:400], skel[400:], skel[400:], q[:400], q[400:], list(range(n_joints)))


class _Cfg:
    epochs, batch_size, lr, weight_decay, beta, num_threads = 3, 64, 1e-3, 0.0, 0.0, 1


def test_fit_lowers_both_losses():
    torch.manual_seed(0)
    data = _fake_data()
    skel, rob = skeleton_vae(), robot_vae(4)
    history = fit(skel, rob, data, _Cfg())
    assert len(history) == 3
    assert history[-1]["train/loss_skeleton"] < history[0]["train/loss_skeleton"]
    assert history[-1]["train/loss_robot"] < history[0]["train/loss_robot"]
    assert set(history[0]) == set(phase1.EPOCH_METRICS)  # what a rerun trims
    figures = phase1.evaluate(skel, rob, data)
    assert {f"eval/{k}" for k, v in figures.items() if isinstance(v, float)} == set(
        phase1.EVAL_METRICS
    )


def test_non_finite_loss_stops_with_message():
    data = _fake_data()
    data.robot_train[0, 0] = float("nan")
    with pytest.raises(C3POError, match="robot VAE loss is not finite at epoch 1"):
        fit(skeleton_vae(), robot_vae(4), data, _Cfg())


class _Shift(torch.nn.Module):
    """A stand-in auto-encoder whose reconstruction is its input shifted by a constant."""

    def __init__(self, shift):
        super().__init__()
        self.shift = shift

    def reconstruct(self, x, sample=False):
        return x + self.shift

    def latent(self, x, sample=False):
        return x[..., :7] * 2.0


def test_error_measures_have_the_right_units():
    x = torch.zeros(10, 75)
    assert joint_distance_cm(x, x + 0.01) == pytest.approx(np.sqrt(3.0), rel=1e-5)
    shift = torch.zeros(75)
    shift[0] = 0.03  # 3 cm on joint 0 only
    assert joint_distance_cm(x + shift, x, [0]) == pytest.approx(3.0, rel=1e-5)
    q = torch.zeros(5, 14)
    assert robot_error_deg(_Shift(0.01), q) == pytest.approx(np.rad2deg(0.01), rel=1e-5)
    mean, std = latent_stats(_Shift(0.0), torch.ones(6, 14))
    assert torch.allclose(mean, torch.full((7,), 2.0)) and torch.allclose(std, torch.zeros(7))


def test_denoising_compares_to_clean():
    clean = torch.zeros(8, 75)
    noisy = clean + 0.02
    report = denoising(_Shift(-0.02), noisy, clean)  # a perfect filter for this noise
    assert report["noisy_cm"] == pytest.approx(2.0 * np.sqrt(3.0), rel=1e-5)
    assert report["filtered_cm"] == pytest.approx(0.0, abs=1e-5)
    assert report["noisy_arm_cm"] == pytest.approx(report["noisy_cm"], rel=1e-5)


def test_empty_split_is_a_one_line_error(tiny_data, tmp_path, capsys):
    """A prepared file whose scenes were all rejected stops before training, naming the file."""
    with np.load(tiny_data) as npz:
        arrays = {k: npz[k] for k in npz.files}
    for key in ("x", "clean", "scene", "class", "frame"):
        arrays[f"train_{key}"] = arrays[f"train_{key}"][:0]
    empty = tmp_path / "empty.npz"
    save_npz(empty, arrays)
    args = ["train", "nao", "phases=[1]", "budget=smoke", f"data={empty}"]
    assert main([*args, f"run_dir={tmp_path / 'run'}", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "empty.npz" in err[0] and "training split holds no frames" in err[0]
