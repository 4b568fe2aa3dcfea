import pytest

from c3po.cli import main
from c3po.robots.names import list_robots
from c3po.train import run as train_module
from c3po.train.recipe import BUDGETS, available_recipes, load_recipe, parse_overrides, to_dict
from c3po.utils.errors import C3POError

SHIPPED = tuple(list_robots())  # every packaged robot has its own recipe


def test_shipped_recipes_listed_and_load():
    listed = available_recipes()
    for name in SHIPPED:
        assert listed[name]  # one-line description
        recipe = load_recipe(name)
        assert recipe.name == name and recipe.robot == name
        assert list(recipe.phases) == [1, 2, 3]  # the whole pipeline
        assert recipe.budget == "quick" and recipe.phase2.frames == 200_000
        assert recipe.phase1.epochs == 10 and recipe.phase1.batch_size == 128
        assert recipe.phase1.lr == 1e-4 and recipe.phase1.weight_decay == 1e-6


def test_override_parsing():
    cli = parse_overrides(["phases=[1]", "seed=3", "data=/tmp/x.npz", "resume=true"])
    assert list(cli.phases) == [1] and cli.seed == 3 and cli.data == "/tmp/x.npz"
    assert cli.resume is True
    recipe = load_recipe("nao", ["phases=[1,2]", "seed=3"])
    assert list(recipe.phases) == [1, 2] and recipe.seed == 3
    assert list(load_recipe("nao", ["phases=1"]).phases) == [1]


def test_typo_key_fails_with_its_name_and_the_nearest_key():
    with pytest.raises(C3POError, match="'phase1.epoch'") as err:
        load_recipe("nao", ["phase1.epoch=3"])
    assert "command line" in str(err.value)
    assert "did you mean 'phase1.epochs'?" in str(err.value)
    # a phase-2 option outside its group points to the group that holds it
    with pytest.raises(C3POError, match="did you mean 'phase2.ppo.gamma'"):
        load_recipe("nao", ["phase2.gamma=0.9"])
    with pytest.raises(C3POError, match="did you mean 'phase2.env.reward_lag'"):
        load_recipe("nao", ["phase2.env.reward_lga=1"])
    with pytest.raises(C3POError, match="'sed'"):
        load_recipe("nao", ["sed=3"])


def test_bad_values_name_key_and_choices():
    with pytest.raises(C3POError, match="'seed'"):
        load_recipe("nao", ["seed=abc"])
    with pytest.raises(C3POError, match="smoke, quick, paper"):
        load_recipe("nao", ["budget=tiny"])
    with pytest.raises(C3POError, match="'phase1.latent'.*mean, sample"):
        load_recipe("nao", ["phase1.latent=meen"])
    with pytest.raises(C3POError, match="'phases'"):
        load_recipe("nao", ["phases=[4]"])
    with pytest.raises(C3POError, match="key=value"):
        load_recipe("nao", ["phases"])


@pytest.mark.parametrize(
    "override",
    [
        "phase1.lr=-1",
        "phase1.lr=0",
        "phase1.lr=inf",
        "phase1.weight_decay=-1",
        "phase1.beta=nan",
        "phase1.noise_scale=-0.05",
        "phase1.max_skeleton_frames=0",
        "seed=-1",
    ],
)
def test_out_of_range_phase1_values_fail_at_load(override):
    """Caught with the key's name before training, not as an optimiser traceback later."""
    key = override.split("=")[0]
    with pytest.raises(C3POError, match=f"'{key}'"):
        load_recipe("nao", [override])


def test_phase2_groups_hold_the_papers_values():
    p2 = load_recipe("nao-paper", ["budget=quick"]).phase2
    assert p2.env.reward_skeleton == "filtered" and p2.model.critic == "cyclic"
    assert p2.env.sim == "servo" and p2.env.reward_lag == 0
    assert (p2.ppo.gamma, p2.ppo.lmbda, p2.ppo.clip_epsilon) == (0.98, 0.95, 0.2)
    assert (p2.ppo.frames_per_batch, p2.ppo.epochs, p2.ppo.minibatch_size) == (2048, 5, 64)
    assert (p2.ppo.actor_lr, p2.ppo.critic_lr) == (1e-4, 2e-4)
    assert (p2.model.hidden_size, p2.model.num_layers) == (512, 3)
    assert p2.frames == 200_000 and p2.eval.frames == 5000
    assert load_recipe("nao-paper").phase2.frames == 1_000_000
    assert load_recipe("nao").budget == "quick"  # the robots' recipes run budget=quick


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("phase2.ppo.gamma=0", r"'phase2.ppo.gamma': must lie in \(0, 1\]"),
        ("phase2.ppo.gamma=1.5", r"'phase2.ppo.gamma'"),
        ("phase2.ppo.lmbda=-0.1", r"'phase2.ppo.lmbda'"),
        ("phase2.ppo.actor_lr=0", r"'phase2.ppo.actor_lr': must be positive"),
        ("phase2.ppo.n_steps=0", r"'phase2.ppo.n_steps'"),
        ("phase2.env.num_envs=0", r"'phase2.env.num_envs'"),
        ("phase2.env.reward_lag=2", r"'phase2.env.reward_lag': must be 0 or 1"),
        ("phase2.env.sim=fast", r"'phase2.env.sim': 'fast' is not one of servo, kinematic"),
        ("phase2.ppo.estimator=td1", r"'phase2.ppo.estimator': 'td1' is not one of td0, gae"),
        ("phase2.model.critic=both", r"'phase2.model.critic'"),
        ("phase2.ppo.frames_per_batch=1004", r"not a multiple of phase2.env.num_envs=8"),
        ("phase2.ppo.minibatch_size=4096", r"exceeds phase2.ppo.frames_per_batch=2048"),
        ("phase2.eval.lowpass=1.0", r"'phase2.eval.lowpass'"),
        ("phase2.entropy_coeff=0.1", r"did you mean 'phase2.ppo.entropy_coeff'"),
    ],
)
def test_phase2_values_are_checked_at_load(override, message):
    with pytest.raises(C3POError, match=message):
        load_recipe("nao", [override])


def test_unknown_key_in_file_names_file_and_key(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("robot: nao\nphase1:\n  epochs: 2\n  batchsize: 64\n")
    with pytest.raises(C3POError) as err:
        load_recipe(path)
    msg = str(err.value)
    assert "phase1.batchsize" in msg and str(path.name) in msg


def test_malformed_yaml_names_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("robot: nao\nphases: [1, 2\nseed: 1\n")
    with pytest.raises(C3POError, match=r"broken.yaml:\d+"):
        load_recipe(path)


def test_shortcuts_and_precedence():
    smoke = load_recipe("nao", ["budget=smoke"])
    for key, value in BUDGETS["smoke"].items():
        node = smoke
        for part in key.split("."):
            node = node[part]
        assert node == value
    explicit = load_recipe("nao", ["budget=smoke", "phase1.epochs=3"])
    assert explicit.phase1.epochs == 3  # explicit group field beats the budget
    mc = load_recipe("nao", ["value=mc3", "ablation=raw_acyclic"])
    assert mc.phase2.ppo.estimator == "mc" and mc.phase2.ppo.n_steps == 3
    assert mc.phase2.env.reward_skeleton == "raw" and mc.phase2.model.critic == "acyclic"
    assert load_recipe("nao", ["value=td0"]).phase2.ppo.estimator == "td0"
    assert load_recipe("nao").phase2.ppo.estimator == "gae"


def test_base_composition(tmp_path):
    path = tmp_path / "nao_small.yaml"
    path.write_text("base: nao\ndescription: small\nphases: [1]\nphase1:\n  epochs: 2\n")
    recipe = load_recipe(path)
    assert recipe.name == "nao_small" and recipe.robot == "nao"
    assert recipe.phase1.epochs == 2 and recipe.phase1.batch_size == 128
    assert to_dict(recipe)["base"] is None


def test_cli_bad_recipe_exit_status_2(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("robot: nao\nepochs: 3\n")
    assert main(["train", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("c3po: error:") and "'epochs'" in err[0]
    assert main(["train", "no_such_recipe"]) == 2
    assert "no_such_recipe" in capsys.readouterr().err


def test_cli_lists_recipes(capsys):
    assert main(["recipes", "--json"]) == 0
    out = capsys.readouterr().out
    for name in SHIPPED:
        assert name in out


def test_unavailable_phase_fails_before_any_work(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(train_module, "PHASE_RUNNERS", {1: "c3po.train.phase1:run"})
    run_dir = tmp_path / "run"
    assert main(["train", "nao", "phases=[1,2]", f"run_dir={run_dir}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "phase 2" in err[0] and "not available yet" in err[0]
    assert not run_dir.exists()


def test_unusable_data_file_fails_before_any_output(tmp_path, capsys):
    """A dataset file that cannot be read answers with one line, prints nothing else and
    leaves no run folder behind."""
    run_dir = tmp_path / "run"
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    assert main(["train", "nao", "phases=[1]", f"data={bad}", f"run_dir={run_dir}"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0]
    assert not run_dir.exists()


def test_train_without_arguments_names_only_the_recipe(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["train"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "recipe" in err and "key=value" not in err


def test_missing_data_file_fails_before_any_work(tmp_path, capsys):
    run_dir = tmp_path / "run"
    missing = tmp_path / "none.npz"
    assert main(["train", "nao", "phases=[1]", f"data={missing}", f"run_dir={run_dir}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(missing) in err[0] and "'data'" in err[0]
    assert not run_dir.exists()


def test_resolved_recipe_reloads_unchanged(tmp_path):
    """The recipe.yaml a run saves gives the same recipe back, shortcut fields included."""
    from c3po.train.recipe import to_yaml

    resolved = load_recipe("nao", ["budget=smoke", "phase1.epochs=3", "value=mc3"])
    saved = tmp_path / "recipe.yaml"
    saved.write_text(to_yaml(resolved))
    assert to_dict(load_recipe(saved)) == to_dict(resolved)
    # A shortcut given on the command line still applies over the saved fields.
    assert load_recipe(saved, ["budget=quick"]).phase2.frames == 200_000
    # In a hand-written file, a field written out beats the file's own shortcut.
    mine = tmp_path / "mine.yaml"
    mine.write_text("base: nao\nbudget: smoke\nphase1:\n  epochs: 4\n")
    own = load_recipe(mine)
    assert own.phase1.epochs == 4 and own.phase1.frames_per_class == 500


def test_bad_group_and_base_name_the_file(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("robot: nao\nphase1: 3\n")
    with pytest.raises(C3POError, match=r"mine.yaml: recipe key 'phase1' must be a mapping"):
        load_recipe(path)
    path.write_text("base: nosuch\n")
    with pytest.raises(C3POError, match=r"mine.yaml: recipe key 'base': unknown recipe 'nosuch'"):
        load_recipe(path)


def test_the_recipe_offers_the_actor_options_the_policy_takes():
    """The recipe's choices are written out (the CLI loads them without torchrl); they must be
    the lists envs/actor_io.py checks a policy's options against."""
    from c3po.envs.actor_io import ACTIONS, ACTOR_INPUTS, PRIORS
    from c3po.train.recipe import CHOICES

    assert CHOICES["phase2.model.prior"] == PRIORS
    assert CHOICES["phase2.model.action"] == ACTIONS
    assert CHOICES["phase2.model.actor_input"] == ACTOR_INPUTS
