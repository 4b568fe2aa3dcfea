"""The method registry: one mapping name -> factory, description and needs."""

from __future__ import annotations

import pytest
import torch

from c3po.baselines.base import Method
from c3po.cli import main
from c3po.evaluate import methods
from c3po.evaluate.runs import RunInfo
from c3po.robots import load_robot
from c3po.utils.errors import C3POError


class RestPose(Method):
    """Every frame commands the robot's rest pose: a method whose reward is easy to predict."""

    name = "rest"

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        return self.robot.clamp(torch.zeros(len(skeletons), self.robot.n))


@pytest.fixture
def fresh_registry(monkeypatch):
    """The registry as shipped, restored after the test whatever it registers."""
    monkeypatch.setattr(methods, "_REGISTRY", dict(methods._REGISTRY))
    return methods


def test_builtin_entries_and_their_needs():
    reg = methods.registry()
    assert list(reg)[:4] == ["policy", "analytic", "ik", "oracle"] and "latent_oracle" in reg
    assert reg["policy"].requires == "phase2" and reg["latent_oracle"].requires == "phase1"
    assert reg["ik"].requires is None and reg["oracle"].sees_target
    assert not reg["latent_oracle"].default  # slow: only on request
    text = methods.help_text()
    assert "policy: the learned phase-2 policy of the run (needs a run with a phase-2" in text
    assert all(f"{name}: " in text for name in reg)


def test_unknown_names_are_one_line_errors_listing_the_registry():
    names = ", ".join(methods.method_names())
    with pytest.raises(C3POError) as exc:
        methods.get_method("magic")
    assert str(exc.value) == f"--method: unknown method 'magic' (have {names})"
    with pytest.raises(C3POError, match=r"--methods: unknown method 'nope' \(have policy, "):
        methods.check_names(["ik", "nope"])


def test_needs_are_checked_before_building(tmp_path):
    robot = load_robot("nao")
    with pytest.raises(C3POError) as exc:
        methods.build_method("policy", robot, None)
    assert str(exc.value) == ("--method policy: needs --run DIR (a run with a phase-2 checkpoint)")
    bare = RunInfo(tmp_path, "nao", None, None, None)
    with pytest.raises(C3POError) as exc:
        methods.build_method("policy", robot, bare)
    assert str(exc.value) == (
        f"--run: {tmp_path}: phase-2 policy not available in this run "
        "(no phase2.pt; --method policy needs one)"
    )
    with pytest.raises(C3POError, match="phase-1 model not available in this run"):
        methods.build_method("latent_oracle", robot, bare)


def test_a_registered_method_runs_through_eval_and_compare(fresh_registry, tmp_path, capsys):
    fresh_registry.register_method(
        "rest", lambda robot, run: RestPose(robot), "the rest pose, every frame"
    )
    robot = load_robot("nao")
    assert "rest" in methods.default_methods(robot, None)
    assert "rest: the rest pose, every frame" in methods.help_text()
    with pytest.raises(ValueError, match="already registered"):
        fresh_registry.register_method("rest", lambda robot, run: RestPose(robot), "again")
    args = ["--robot", "nao", "--frames", "40", "--sim", "kinematic", "--no-contacts", "--json"]
    assert main(["eval", "--method", "rest", *args]) == 0
    result = __import__("json").loads(capsys.readouterr().out.strip().splitlines()[-1])
    from c3po.evaluate import per_frame_reward, protocol_stream

    stream = protocol_stream(frames=40)
    expected = per_frame_reward(robot, stream.raw, RestPose(robot)(stream.raw)).double()
    assert result["method"] == "rest"
    assert result["reward"]["raw"]["mean"] == pytest.approx(float(expected.mean()), abs=1e-5)


def test_register_method_rejects_bad_entries(fresh_registry):
    with pytest.raises(ValueError, match="not a method name"):
        fresh_registry.register_method("a,b", lambda robot, run: None, "x")
    with pytest.raises(ValueError, match="requires"):
        fresh_registry.register_method("x", lambda robot, run: None, "x", requires="phase3")
