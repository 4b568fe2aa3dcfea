"""Phase 3 (direct-teaching fine-tuning): the reward of Eq. 9-10, the environment's teaching
reward, the scene split, and smoke-budget fine-tuning runs of both algorithms."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
import torch
from env_helpers import toy_frames, toy_models
from torchrl.envs.utils import check_env_specs

from c3po.envs import make_env
from c3po.envs.transforms import TeachingReward
from c3po.objectives import teaching_error, teaching_reward
from c3po.train.recipe import load_recipe
from c3po.train.run import train
from c3po.utils.errors import C3POError

SMOKE = ["budget=smoke", "phase1.epochs=3", "phase1.frames_per_class=2000",
         "phase2.eval.frames=300", "phase3.frames_per_class=48", "phase3.evals=2"]  # fmt: skip


def test_teaching_reward_on_hand_made_latents():
    z = torch.tensor([[0.1, -0.2, 0.3], [1.0, 2.0, 3.0]])
    gen = torch.Generator().manual_seed(4)
    noise = math.sqrt(1e-3) * torch.randn(2, generator=torch.Generator().manual_seed(4))
    # equal latents: exp(-noise), the noise floored at 0 (the reward stays in [0, 1])
    torch.testing.assert_close(teaching_reward(z, z, 1e-3, gen), torch.exp(-noise.clamp_min(0)))
    near, far = z + 0.1, z + 1.0
    assert (teaching_reward(near, z, 0.0) < 1).all()
    assert (teaching_reward(far, z, 0.0) < teaching_reward(near, z, 0.0)).all()
    torch.testing.assert_close(teaching_error(far, z, 0.0), torch.full((2,), math.sqrt(3.0)))
    torch.testing.assert_close(teaching_reward(far, z, 0.0), torch.full((2,), math.exp(-(3**0.5))))
    pred = near.clone().requires_grad_(True)
    teaching_reward(pred, z, 0.0).sum().backward()  # differentiable for direct fine-tuning
    assert (pred.grad < 0).all()  # moving pred towards z raises the reward


def test_teaching_reward_transform_scores_the_taught_posture(nao):
    models = toy_models(nao)
    frames, scenes, index = toy_frames()
    gen = torch.Generator().manual_seed(0)
    q_taught = nao.random_q(len(frames), generator=gen).float()
    env = make_env(nao, models, frames, scenes, index, num_envs=3, sim="kinematic",
                   reward_skeleton="raw", critic="acyclic", normalize_obs=False, shuffle=False,
                   io=None)  # fmt: skip
    env.append_transform(TeachingReward(q_taught, None, noise_var=0.0))
    check_env_specs(env)
    td = env.reset()
    rows = td["frame_id"]
    from c3po.envs.transforms import LatentActionDecoding

    # a latent action decodes to a posture; score it against the taught one by hand
    nxt = env.step(td.set("action", torch.zeros(3, 7)))["next"]
    want = teaching_reward(nxt["q"], q_taught[rows], 0.0)
    torch.testing.assert_close(nxt["reward"][:, 0], want)
    assert isinstance(env.transform[-2], LatentActionDecoding)
    # the latent reward through rho_r, with a joint mask for the unseen joints
    latent = TeachingReward(q_taught, models.robot, noise_var=0.0)
    z_taught = models.robot.latent(q_taught, sample=False)
    torch.testing.assert_close(latent.target, z_taught)
    masked = TeachingReward(q_taught, None, joints=torch.arange(nao.n) < 2, noise_var=0.0)
    assert masked.target.shape == (len(frames), 2)


def test_split_holds_out_whole_scenes():
    from c3po.teach import GroundTruth
    from c3po.train.phase3 import split_scenes

    scene = np.repeat(np.arange(10), 5).astype(np.int32)
    gt = GroundTruth(
        skeleton=np.zeros((50, 25, 3), np.float32), q=np.zeros((50, 2), np.float32),
        keypoints=np.zeros((50, 6, 3), np.float32), scene=scene, cls=np.zeros(50, np.int64),
        frame=np.tile(np.arange(5), 10).astype(np.int32), scenes=tuple(map(str, range(10))),
        classes=("a",), robot="x", joint_names=("j0", "j1"),
    )  # fmt: skip
    tune, held = split_scenes(gt, 0.2, seed=1)
    assert len(held) == 10 and len(tune) == 40
    assert not set(scene[tune]) & set(scene[held])
    assert split_scenes(gt, 0.2, seed=1)[1].tolist() == held.tolist()
    assert len(split_scenes(gt, 0.0, seed=1)[1]) == 0
    with pytest.raises(C3POError, match="holdout"):
        split_scenes(gt, 1.0, seed=1)


@pytest.fixture(scope="module")
def direct_run(tmp_path_factory):
    """The default NAO recipe (direct-gradient phase 2) through phases 1-3 at the smoke budget:
    phase 3 with the robots' defaults (joint-space error, hands and head input, rehearsal),
    every joint fine-tuned as on the robots whose recipe does not keep the arms
    (``phase3.keep_arms``, NAO's own choice, has a test of its own)."""
    run_dir = tmp_path_factory.mktemp("phase3") / "direct"
    recipe = load_recipe("nao", ["phases=[1,2,3]", *SMOKE, f"run_dir={run_dir}",
                                 "phase3.keep_arms=false"])  # fmt: skip
    return run_dir, train(recipe, progress=False, echo=False)


def test_default_fine_tuning_corrects_the_wrists(direct_run, nao):
    from c3po.policies.deployed import load_policy
    from c3po.teach import load_ground_truth

    run_dir, summary = direct_run
    fig = summary["phases"]["3"]
    assert fig["algorithm"] == "direct" and fig["reward"] == "joint"
    assert fig["tune_frames"] + fig["heldout_frames"] == 6 * 48 and fig["heldout_frames"] > 0
    evals = fig["evals"]
    assert evals[0]["frames"] == 0 and evals[-1]["frames"] >= 1024
    # the first evaluation is the phase-2 policy itself: the freed joints start at rest and
    # the hands and head inputs at weight 0
    assert evals[0]["phase3/eval_reward_raw"] == pytest.approx(
        summary["phases"]["2"]["reward_raw"], abs=1e-4
    )
    # on held-out taught scenes the wrists moved towards the taught ones
    assert fig["after"]["wrist_deg"] < fig["before"]["wrist_deg"] - 1.0, fig
    assert fig["after"]["reward_joint"] > fig["before"]["reward_joint"]
    gt = load_ground_truth(run_dir / "ground_truth.npz", nao)
    assert gt.provenance["source"] == "teacher" and len(gt) == 6 * 48
    policy = load_policy(run_dir, nao)  # the latest phase: phase 3
    assert policy.io.hold_unseen is False and policy.io.actor_input == "keypoints_hands"


def test_latent_fine_tuning_continues_the_same_run(direct_run, tmp_path):
    """The paper's latent reward (Eq. 9-10) on a copy of the run: ``phases=[3]`` continues its
    phase-2 checkpoint and lowers the latent error on the frames it is fine-tuned on (no
    held-out scenes here, so the figures are those frames')."""
    run_dir, summary = direct_run
    copy = tmp_path / "latent"
    copy.mkdir()
    for name in ("phase1.pt", "phase2.pt", "ground_truth.npz", "summary.json"):
        shutil.copy(run_dir / name, copy / name)
    paper = ["phase3.reward=latent", "phase3.retain=0", "phase3.actor_input=null",
             "phase3.actor_lr=2e-4", "phase3.holdout=0", "phase3.keep_arms=false"]  # fmt: skip
    recipe = load_recipe("nao", ["phases=[3]", *SMOKE, f"run_dir={copy}", *paper])
    out = train(recipe, progress=False, echo=False)
    fig = out["phases"]["3"]
    assert fig["reward"] == "latent" and fig["heldout_frames"] == 0
    assert out["phases"]["2"] == summary["phases"]["2"]  # phase 2's figures carried over
    assert fig["after"]["reward_latent"] > fig["before"]["reward_latent"] + 1e-3, fig
    assert fig["after"]["reward"] == fig["after"]["reward_latent"]
    # the end-of-run comparison scores the fine-tuned policy, not the one it continued
    policy = out["comparison"]["policy"]
    assert policy["reached_raw"] == pytest.approx(fig["after"]["eval_reward_raw"], abs=1e-4)
    assert policy["reached_raw"] != summary["comparison"]["policy"]["reached_raw"]


def test_kept_arms_command_what_phase_2_commanded_and_phase_3_teaches_the_rest(
    direct_run, tmp_path, nao
):
    """``phase3.keep_arms``: the fine-tuned policy's commands on the joints that move an arm
    keypoint are the phase-2 policy's, frame for frame (so its arm reward is phase 2's on any
    motion), while the wrists move towards the taught ones; the saved policy reloads as it was
    trained and its ONNX graph computes what torch computes."""
    from c3po.deploy.export import check_onnx, export_onnx, load_step
    from c3po.envs.actor_io import seen_joints
    from c3po.policies.actor import KeptJoints
    from c3po.policies.deployed import load_policy

    run_dir, _ = direct_run
    copy = tmp_path / "kept"
    copy.mkdir()
    for name in ("phase1.pt", "phase2.pt", "ground_truth.npz", "summary.json"):
        shutil.copy(run_dir / name, copy / name)
    recipe = load_recipe("nao", ["phases=[3]", *SMOKE, f"run_dir={copy}", "phase3.keep_arms=true"])
    fig = train(recipe, progress=False, echo=False)["phases"]["3"]
    assert fig["after"]["wrist_deg"] < fig["before"]["wrist_deg"] - 1.0, fig
    assert fig["after"]["eval_reward_raw"] == pytest.approx(fig["before"]["eval_reward_raw"],
                                                            abs=1e-5)  # fmt: skip
    tuned, phase2 = load_policy(copy, nao), load_policy(copy, nao, phase=2)
    assert any(isinstance(m, KeptJoints) for m in tuned.inference.modules())
    frames = toy_frames()[0][:40]
    q3, q2 = tuned(frames), phase2(frames)
    seen = seen_joints(nao)
    torch.testing.assert_close(q3[:, seen], q2[:, seen], atol=1e-5, rtol=0)
    assert float((q3 - q2)[:, ~seen].abs().max()) > 1e-3  # the wrists, head and hands taught
    step = load_step(copy, nao)
    assert check_onnx(step, export_onnx(step, tmp_path / "kept.onnx", nao)) < 1e-4
    with pytest.raises(C3POError, match="phase3.keep_arms"):
        load_recipe("nao-paper", ["phases=[1,2,3]", "phase3.keep_arms=true"])


def test_ppo_fine_tuning_of_the_paper_policy(direct_run, tmp_path, nao):
    run_dir, _ = direct_run
    paper = tmp_path / "paper"
    paper.mkdir()
    for name in ("phase1.pt", "ground_truth.npz"):
        shutil.copy(run_dir / name, paper / name)
    recipe = load_recipe("nao-paper", ["phases=[2,3]", *SMOKE, f"run_dir={paper}",
                                       "phase2.frames=2048"])  # fmt: skip
    out = train(recipe, progress=False, echo=False)
    fig = out["phases"]["3"]
    assert fig["algorithm"] == "ppo"
    assert [e["frames"] for e in fig["evals"]][-1] == 1024
    from c3po.policies.checkpoint import load_checkpoint
    from c3po.train.loggers import read_scalar

    state = load_checkpoint(paper / "phase3.pt", kind="phase3").state
    assert state["model"]["cyclic_input"] is True and "critic" in state
    p2 = load_checkpoint(paper / "phase2.pt", kind="phase2").state
    changed = [k for k, v in state["policy"].items() if not torch.equal(v, p2["policy"][k])]
    assert changed  # PPO updated the actor
    rewards = [v for _, v in read_scalar(paper, "phase3/train_reward")]
    assert len(rewards) == 4 and all(0.0 <= r <= 1.0 for r in rewards)


def test_phase3_needs_a_phase2_policy(tmp_path):
    recipe = load_recipe("nao", ["phases=[3]", *SMOKE, f"run_dir={tmp_path / 'empty'}"])
    with pytest.raises(C3POError, match="phase 3 needs the phase-1 networks"):
        train(recipe, progress=False, echo=False)


def test_reproduce_fig7_from_a_finished_run(direct_run, tmp_path):
    from c3po.train.reproduce import reproduce

    run_dir, _ = direct_run
    extra = SMOKE[1:]  # the budget is an argument
    out = reproduce("fig7", ["nao"], budget="smoke", out=tmp_path, run=run_dir, extra=extra)
    assert out["finished"] == 2 and (tmp_path / "fig7.png").stat().st_size > 10_000
    runs = out["curves"]["nao"]["runs"]
    assert set(runs) == {"latent", "joint"}
    for reward, fig in runs.items():
        assert fig["reward"] == reward and fig["evals"][0]["frames"] == 0
    # one set of taught postures for both runs, the phase-2 run's own
    assert runs["latent"]["heldout_frames"] == runs["joint"]["heldout_frames"]
    same = ("wrist_deg", "head_deg", "reward_latent", "reward_joint", "eval_reward_raw")
    assert {k: runs["latent"]["before"][k] for k in same} == {
        k: runs["joint"]["before"][k] for k in same
    }
    again = reproduce("fig7", ["nao"], budget="smoke", out=tmp_path, run=run_dir, train=False)
    assert again["curves"]["nao"]["runs"]["joint"] == runs["joint"]
    with pytest.raises(C3POError, match="rewards"):
        reproduce("fig7", ["nao"], out=tmp_path, run=run_dir, rewards=["angles"])
