"""The plain-tensor step function (c3po.deploy.export.PolicyStep) against the deployed RetargetPolicy,
its ONNX file under onnxruntime, and ``c3po export`` end to end."""

from __future__ import annotations

import dataclasses
import json

import pytest
import torch
from env_helpers import toy_frames, toy_models

from c3po.cli import main
from c3po.deploy.export import (
    PolicyStep,
    actor_mean,
    check_onnx,
    export_onnx,
    onnx_session,
    run_stream,
)
from c3po.envs import make_env, make_inference, obs_norm_state
from c3po.envs.actor_io import PolicyIO
from c3po.policies.actor import make_actor_net, make_policy
from c3po.policies.model_config import ModelConfig
from c3po.utils.errors import C3POError

STREAMS, FRAMES = 3, 6


def _cfg(io: PolicyIO, hidden: int = 16) -> ModelConfig:
    return ModelConfig(hidden_size=hidden, num_layers=2, actor_input=io.actor_input,
                       action=io.action, history=io.history, closed_loop=io.closed_loop)  # fmt: skip


def _actor(nao, io: PolicyIO, standardize: bool, seed: int = 0):
    """A small random Gaussian policy as phase 2 builds it (make_actor_net + make_policy)."""
    in_dim, out_dim = io.input_dim(7, nao.n), io.action_dim(7, nao.n)
    torch.manual_seed(seed)
    net = make_actor_net(in_dim, out_dim, _cfg(io), standardize=standardize)
    if standardize:  # statistics as the direct trainer sets them: not the identity
        net[0].mean.normal_()
        net[0].std.uniform_(0.5, 2.0)
    return make_policy(net, out_dim, _cfg(io))


def _norm_state(nao, models, io: PolicyIO) -> dict:
    """Observation statistics of a short random rollout of the training environment."""
    frames, scenes, index = toy_frames()
    env = make_env(nao, models, frames, scenes, index, num_envs=3, io=io, sim="kinematic",
                   shuffle=False, seed=0)  # fmt: skip
    torch.manual_seed(0)
    env.rollout(8, break_when_any_done=False)
    return obs_norm_state(env)


def _policy(nao, models, io: PolicyIO, norm: bool, standardize: bool):
    state = _norm_state(nao, models, io) if norm else None
    return make_inference(models, nao, _actor(nao, io, standardize), state, io=io)


def _streams(nao, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """Skeletons ``[T, B, 25, 3]`` of B smooth streams and in-limit joint states ``[T, B, n]``."""
    frames, _, _ = toy_frames(seed=seed)
    skeletons = frames.reshape(6, 12, 25, 3)[:STREAMS, :FRAMES].transpose(0, 1)
    gen = torch.Generator().manual_seed(seed)
    low, high = nao.limits[:, 0].float(), nao.limits[:, 1].float()
    q = low + (high - low) * torch.rand(FRAMES, STREAMS, nao.n, generator=gen)
    return skeletons.contiguous(), q


CASES = [
    (PolicyIO(), True, False),  # the paper's: z_skel -> latent, normalised z_skel
    (PolicyIO("keypoints", "joints", history=2), False, True),  # the default: direct actor
    (PolicyIO("filtered_keypoints", "residual", history=1, closed_loop=True), True, False),
    (PolicyIO("z_skel", "joints", history=1, closed_loop=True), False, True),
    (PolicyIO("keypoints", "latent", closed_loop=True), True, True),
]
IDS = ["paper", "keypoints-joints-h2-std", "filtered-residual-h1-q-norm", "z-joints-h1-q-std",
       "keypoints-latent-q-norm-std"]  # fmt: skip


@pytest.mark.parametrize(("io", "norm", "standardize"), CASES, ids=IDS)
def test_step_function_commands_what_the_retarget_policy_commands(
    nao, models, io, norm, standardize
):
    """Frame by frame, the history carried by the caller, the plain step function gives the
    deployed policy's commands; a NaN history starts a stream as ``reset()`` does."""
    policy = _policy(nao, models, io, norm, standardize)
    step = PolicyStep.from_policy(policy).eval()
    assert step.input_names == ["skeleton"] + (["history"] if io.history else []) + (
        ["q"] if io.closed_loop else []
    )
    skeletons, q = _streams(nao)
    history = None
    for t in range(FRAMES):
        qt = q[t] if io.closed_loop else None
        expected = policy(skeletons[t], qt)
        got, history = step(skeletons[t], history, qt)
        torch.testing.assert_close(got, expected, atol=1e-5, rtol=0)
        if io.history:
            assert history.shape == (STREAMS, io.history, step.frame_dim)
        else:
            assert history is None
    # a new stream: reset() on one side, a NaN history on the other
    policy.reset()
    start = step.initial_history(STREAMS) if io.history else None
    qt = q[0] if io.closed_loop else None
    fresh, fresh_history = step(skeletons[3], start, qt)
    torch.testing.assert_close(fresh, policy(skeletons[3], qt), atol=1e-5, rtol=0)
    if io.history:  # a NaN row restarts that stream alone
        mixed = history.clone()
        mixed[1] = float("nan")
        got, _ = step(skeletons[3], mixed, qt)
        cont, _ = step(skeletons[3], history, qt)
        torch.testing.assert_close(got[1], fresh[1], atol=0, rtol=0)
        torch.testing.assert_close(got[[0, 2]], cont[[0, 2]], atol=0, rtol=0)
        assert torch.equal(fresh_history, step(skeletons[3], None, qt)[1])
        assert not torch.allclose(cont, fresh)  # the history does change the command


def test_step_function_refuses_what_it_cannot_run(nao, models):
    io = PolicyIO("keypoints", "joints", closed_loop=True)
    step = PolicyStep.from_policy(_policy(nao, models, io, False, False))
    with pytest.raises(ValueError, match="measured joint state"):
        step(torch.zeros(1, 25, 3))
    filtered = make_inference(models, nao, _actor(nao, io, False), None, 0.9, io=io)
    with pytest.raises(ValueError, match="command_filter"):
        PolicyStep.from_policy(filtered)
    with pytest.raises(ValueError, match="make_policy"):
        actor_mean(torch.nn.Linear(2, 2))
    sampled = toy_models(nao, sample=True)  # phase1.latent=sample: a random input
    step = PolicyStep.from_policy(_policy(nao, sampled, PolicyIO(), False, False))
    with pytest.raises(C3POError, match="latent=sample"):
        export_onnx(step, "unused.onnx", nao)


def test_onnx_file_runs_the_step_function(nao, models, tmp_path):
    """The exported graph (history and q as inputs) under onnxruntime commands what torch
    commands, across frames and at other batch sizes; the metadata names robot and options."""
    import onnx  # the export extra, in the dev extra

    io = PolicyIO("filtered_keypoints", "residual", history=2, closed_loop=True)
    step = PolicyStep.from_policy(_policy(nao, models, io, True, True)).eval()
    path = export_onnx(step, tmp_path / "policy.onnx", nao)
    assert check_onnx(step, path) < 1e-4
    meta = {p.key: p.value for p in onnx.load(str(path)).metadata_props}
    assert meta["robot"] == "nao" and json.loads(meta["joint_names"]) == list(nao.joint_names)
    assert (meta["actor_input"], meta["action"], meta["history"]) == ("filtered_keypoints",
                                                                        "residual", "2")  # fmt: skip
    assert json.loads(meta["inputs"]) == ["skeleton", "history", "q"]
    assert json.loads(meta["outputs"]) == ["q_cmd", "history_out"] and meta["opset"] == "18"
    session = onnx_session(path)
    assert [i.name for i in session.get_inputs()] == ["skeleton", "history", "q"]
    skeletons, q = _streams(nao, seed=1)
    for batch in (1, STREAMS):  # the batch size is dynamic
        frames = [
            (skeletons[t, :batch], step.initial_history(batch), q[t, :batch]) for t in range(4)
        ]
        ours, theirs = run_stream(step, frames), run_stream(step, frames, onnx=session)
        for a, b in zip(ours, theirs, strict=True):
            assert b.shape == (batch, nao.n)
            torch.testing.assert_close(b, a, atol=1e-5, rtol=0)


def _write_run(run, nao, io: PolicyIO) -> None:
    """A run folder with untrained phase-1 networks and a small direct-style phase-2 policy."""
    from c3po.policies.checkpoint import save_checkpoint

    models = toy_models(nao)
    skel, rob = models.skeleton, models.robot
    common = {"robot": nao.name, "joint_names": nao.joint_names, "recipe": {"robot": "nao"}}
    save_checkpoint(run / "phase1.pt", kind="phase1", **common, state={
        "skeleton_vae": {"spec": skel.spec.to_dict(), "state_dict": skel.state_dict()},
        "robot_vae": {"spec": rob.spec.to_dict(), "state_dict": rob.state_dict()},
        "latent": "mean", "robot_latent_mean": models.robot_latent_mean,
        "robot_latent_std": models.robot_latent_std,
    })  # fmt: skip
    cfg = _cfg(io)
    save_checkpoint(run / "phase2.pt", kind="phase2", **common, state={
        "policy": _actor(nao, io, True).state_dict(), "actor_in": io.input_dim(7, nao.n),
        "action_dim": io.action_dim(7, nao.n), "model": dataclasses.asdict(cfg), "obs_norm": None,
        "standardize": True, "sim": "servo",
    })  # fmt: skip
    (run / "recipe.yaml").write_text("robot: nao\n")


def test_export_command_writes_and_checks_the_file(nao, tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    _write_run(run, nao, PolicyIO("keypoints", "joints", history=2))
    out = tmp_path / "deploy" / "policy.onnx"
    assert main(["export", "--run", str(run), "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out.is_file() and result["bytes"] == out.stat().st_size
    assert result["inputs"] == ["skeleton", "history"] and result["frame_dim"] == 18
    assert result["io"] == {"actor_input": "keypoints", "action": "joints", "history": 2,
                            "closed_loop": False}  # fmt: skip
    assert 0 <= result["max_abs_diff"] < 1e-4 and result["robot"] == "nao"


def test_export_command_on_a_bad_run_is_a_one_line_error(nao, tmp_path, capsys):
    out = str(tmp_path / "p.onnx")
    cases = {
        "no such run folder": ["--run", str(tmp_path / "missing")],
        "no phase2.pt": ["--run", str(tmp_path)],
    }
    broken = tmp_path / "broken"
    broken.mkdir()
    _write_run(broken, nao, PolicyIO())
    (broken / "phase2.pt").write_bytes(b"not a checkpoint")
    cases["phase2.pt"] = ["--run", str(broken)]
    for needle, argv in cases.items():
        assert main(["export", *argv, "--out", out]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("c3po: error:") and needle in err[0]
    assert main(["export", "--run", str(broken), "--out", str(tmp_path / "p.txt")]) == 2
    assert ".onnx" in capsys.readouterr().err
