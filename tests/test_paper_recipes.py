"""The <robot>-paper recipes: the paper's configuration written out in full (recipes/_paper.yaml),
so that changing the schema defaults or the robots' own recipes never changes what
``c3po reproduce`` trains."""

from __future__ import annotations

import pytest

from c3po.train.recipe import (
    PHASE_CONFIGS,
    load_recipe,
    recipes_dir,
    result_settings,
    schema_keys,
    to_dict,
)
from c3po.train.reproduce import ROBOTS
from c3po.utils.yamlio import read_yaml


def _leaves(tree: dict, prefix: str = "") -> set[str]:
    out = set()
    for key, value in tree.items():
        if isinstance(value, dict):
            out |= _leaves(value, f"{prefix}{key}.")
        else:
            out.add(f"{prefix}{key}")
    return out


def test_paper_base_writes_out_every_result_setting_of_phases_1_to_3():
    written = _leaves(read_yaml(recipes_dir() / "_paper.yaml"))
    assert written <= set(schema_keys())
    for phase in PHASE_CONFIGS:
        defaults = to_dict(load_recipe("nao"))[f"phase{phase}"]
        needed = _leaves(result_settings(phase, defaults), f"phase{phase}.")
        assert needed <= written, sorted(needed - written)


@pytest.mark.parametrize("robot", ROBOTS)
def test_paper_recipes_hold_the_papers_values(robot):
    cfg = load_recipe(f"{robot}-paper")
    assert (cfg.name, cfg.robot, cfg.budget, list(cfg.phases)) == (f"{robot}-paper", robot,
                                                                   "paper", [1, 2])  # fmt: skip
    p2 = cfg.phase2
    assert (p2.algorithm, p2.frames, p2.env.reward_skeleton, p2.model.critic) == (
        "ppo",
        1_000_000,
        "filtered",
        "cyclic",
    )
    assert (p2.ppo.estimator, p2.ppo.gamma, p2.ppo.lmbda, p2.ppo.clip_epsilon) == (
        "gae",
        0.98,
        0.95,
        0.2,
    )
    assert (p2.ppo.frames_per_batch, p2.ppo.epochs, p2.ppo.minibatch_size) == (2048, 5, 64)
    assert (p2.ppo.actor_lr, p2.ppo.critic_lr, p2.ppo.entropy_coeff) == (1e-4, 2e-4, 5e-3)
    assert (p2.model.hidden_size, p2.model.num_layers, p2.eval.frames) == (512, 3, 5000)
    model = p2.model
    assert (model.actor_input, model.action, model.history, model.closed_loop) == (
        "z_skel", "latent", 0, False,
    )  # fmt: skip
    assert (p2.warm_start, p2.direct.window) == ("none", 0)
    assert (cfg.phase1.epochs, cfg.phase1.lr, cfg.phase3.actor_lr) == (10, 1e-4, 2e-4)


def test_command_line_shortcuts_still_apply_to_paper_recipes():
    cfg = load_recipe("nao-paper", ["budget=smoke", "ablation=raw_acyclic", "value=mc3"])
    assert (cfg.phase2.frames, cfg.phase2.ppo.frames_per_batch, cfg.phase1.epochs) == (
        8192,
        1024,
        1,
    )
    assert (cfg.phase2.env.reward_skeleton, cfg.phase2.model.critic) == ("raw", "acyclic")
    assert (cfg.phase2.ppo.estimator, cfg.phase2.ppo.n_steps) == ("mc", 3)
    assert load_recipe("nao-paper", ["budget=quick"]).phase2.frames == 200_000


@pytest.mark.parametrize("robot", ROBOTS)
def test_robot_recipes_default_to_the_best_measured_configuration(robot):
    """The robots' own recipes train the configuration of recipes/_default.yaml (docs/walls.md);
    the paper's stays under <robot>-paper."""
    p2 = load_recipe(robot).phase2
    assert (p2.algorithm, p2.env.reward_skeleton, p2.env.reward_lag) == ("direct", "raw", 1)
    model = p2.model
    assert (model.actor_input, model.action, model.history) == ("keypoints", "joints", 2)
    assert p2.direct.window == 16
    assert load_recipe(f"{robot}-paper").phase2.model.actor_input == "z_skel"


@pytest.mark.parametrize("robot", ROBOTS)
def test_latent_recipes_are_the_papers_policy_on_covering_phase_1_models(robot):
    """<robot>-latent: phases 2 and 3 exactly the paper's, phase 1 covering the arm workspace
    with at least one latent dimension per arm joint and trained on real motion too."""
    from c3po.robots import load_robot

    cfg, paper = to_dict(load_recipe(f"{robot}-latent")), to_dict(load_recipe(f"{robot}-paper"))
    assert (cfg["name"], cfg["robot"]) == (f"{robot}-latent", robot)
    for key in ("phases", "budget", "phase2", "phase3"):
        assert cfg[key] == paper[key], key
    p1 = cfg["phase1"]
    assert p1["joint_coverage"] == 1.0
    assert p1["robot_latent_dim"] >= len(load_robot(robot).groups["arm"])
    assert "hdm05" in cfg["data"] and paper["phase1"]["joint_coverage"] == 0.0
