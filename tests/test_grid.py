"""c3po.train.grid and ``c3po grid``: run folders, Hydra's sweep and launchers, a smoke grid and its
repeat (finished runs skipped, phase 1 trained once per robot and seed)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from c3po.cli import main
from c3po.train.grid import (
    CONFIG_DIR,
    check_launcher,
    expand,
    format_value,
    hydra_overrides,
    normalize,
    phase1_folder,
    run_folder,
    run_name,
)
from c3po.train.recipe import load_recipe
from c3po.train.run import RunContext
from c3po.utils.errors import C3POError

# A grid job of a few seconds: smoke budget, shorter still.
TINY = [
    "budget=smoke",
    "phase1.frames_per_class=200",
    "phase1.max_skeleton_frames=500",
    "phase2.frames=1024",
    "phase2.ppo.frames_per_batch=512",
    "phase2.model.hidden_size=64",
    "phase2.eval.frames=200",
    "phase2.eval.every=512",
    "phase2.eval.compare=false",
]


def test_run_name_keeps_result_keys_sorted_and_drops_seed_and_evaluation_options():
    name = run_name(["seed=3", "value=mc3", "ablation=raw_acyclic", "phase2.eval.every=5",
                     "phase2.num_threads=2", "logger=wandb", "data=/a b/c.npz"])  # fmt: skip
    assert name == "ablation=raw_acyclic,data=_a_b_c.npz,value=mc3"
    assert run_name([]) == "default"
    long = run_name([f"phase2.ppo.gamma=0.{'9' * 250}"])
    assert len(long) == 221 and long != run_name([f"phase2.ppo.gamma=0.{'9' * 249}"])
    assert run_folder("r", "nao-paper", ["seed=2", "budget=smoke"], 2) == Path(
        "r/nao-paper/budget=smoke-s2"
    )


def test_values_are_normalised_as_the_job_sees_them():
    assert format_value([1, 2]) == "[1,2]" and format_value(True) == "true"
    assert format_value(None) == "null"
    assert normalize("phase2.ppo.gamma=0.990") == "phase2.ppo.gamma=0.99"
    assert normalize("phases=[ 1, 2 ]") == "phases=[1,2]"
    jobs = expand(["nao-paper", "baxter-paper"], ["seed=0,1", "value=mc1,mc3", "budget=smoke"])
    assert len(jobs) == 8
    assert jobs[0] == ("nao-paper", ["seed=0", "value=mc1", "budget=smoke"])
    assert jobs[-1] == ("baxter-paper", ["seed=1", "value=mc3", "budget=smoke"])
    assert len(expand(["nao"], ["seed=range(0,3)"])) == 3


def test_shared_phase1_folder_depends_on_phase1_settings_only():
    a = phase1_folder("r", load_recipe("nao-paper", ["ablation=raw_acyclic"]))
    b = phase1_folder("r", load_recipe("nao-paper", ["value=mc5", "phase2.frames=10"]))
    c = phase1_folder("r", load_recipe("nao-paper", ["phase1.epochs=2"]))
    d = phase1_folder("r", load_recipe("nao-paper", ["seed=1"]))
    assert a == b and a != c and a.name.startswith("nao-s0-") and d.name.startswith("nao-s1-")


def test_runs_on_another_version_of_the_default_data_are_not_reused(monkeypatch):
    """The default dataset (``data: null``) enters the fingerprint by its version: a phase 1
    trained on an older default set gets another shared folder, and a checkpoint of it does
    not count as finished; an explicit dataset path is kept as given."""
    import c3po.data.default as default

    recipe = load_recipe("nao-paper", [])
    ctx = RunContext(recipe=recipe, run_dir=Path(), robot=None)
    assert ctx.fingerprint(1)["data"] == default.default_dataset_key()
    before = phase1_folder("r", recipe)
    monkeypatch.setattr(default, "pipeline_fingerprint", lambda: "0" * 12)
    assert ctx.fingerprint(1)["data"].startswith("synth-") and phase1_folder("r", recipe) != before
    given = RunContext(recipe=load_recipe("nao-paper", ["data=/d/x.npz"]), run_dir=Path(),
                       robot=None)  # fmt: skip
    assert given.fingerprint(2)["data"] == "/d/x.npz"


def test_hydra_overrides_put_recipe_keys_under_train():
    args = hydra_overrides(["nao-paper"], ["seed=0,1", "hydra.launcher.n_jobs=3"], "/g", "joblib")
    assert args[:3] == ["recipe=nao-paper", "root=/g", "launcher=joblib"]
    assert "++train.seed=0,1" in args and "hydra.launcher.n_jobs=3" in args
    with pytest.raises(C3POError, match="--jobs: only with --launcher joblib"):
        hydra_overrides(["nao"], [], "/g", "basic", jobs=2)
    with pytest.raises(C3POError, match="--launcher: 'ray'"):
        hydra_overrides(["nao"], [], "/g", "ray")


@pytest.mark.parametrize(
    ("launcher", "target"),
    [("basic", "BasicLauncher"), ("joblib", "JoblibLauncher"), ("slurm", "SlurmLauncher")],
)
def test_launcher_configs_compose(launcher, target):
    from hydra import compose, initialize_config_module

    with initialize_config_module("c3po.train.conf", version_base="1.3"):
        cfg = compose("grid", [f"launcher={launcher}", "++train.seed=1"], return_hydra_config=True)
    assert cfg.hydra.launcher._target_.endswith(target)
    assert cfg.train.seed == 1 and cfg.share_phase1 is True
    if launcher == "joblib":
        assert cfg.hydra.launcher.n_jobs == 2
    if launcher == "slurm":
        assert cfg.hydra.launcher.cpus_per_task == 2 and cfg.hydra.launcher.timeout_min == 120


def _grid(capsys, root: Path, *extra: str) -> tuple[int, dict, str]:
    capsys.readouterr()
    rc = main(["grid", "nao-paper", "ablation=raw_acyclic,filtered_cyclic", *TINY,
               "--root", str(root), *extra, "--json"])  # fmt: skip
    out = capsys.readouterr().out
    return rc, json.loads(out.strip().splitlines()[-1]), out


def test_smoke_grid_trains_then_skips_finished_runs(tmp_path, capsys):
    rc, first, _ = _grid(capsys, tmp_path)
    assert rc == 0 and (first["trained"], first["skipped"], first["failed"]) == (2, 0, 0)
    runs = [Path(job["run_dir"]) for job in first["jobs"]]
    assert [r.name for r in runs] == [
        f"ablation={a},budget=smoke,phase1.frames_per_class=200,phase1.max_skeleton_frames=500,"
        "phase2.frames=1024,phase2.model.hidden_size=64,phase2.ppo.frames_per_batch=512-s0"
        for a in ("raw_acyclic", "filtered_cyclic")
    ]
    shared = list((tmp_path / "phase1").iterdir())
    assert len(shared) == 1  # one phase-1 training for both runs
    for run in runs:
        assert (run / "phase1.pt").read_bytes() == (shared[0] / "phase1.pt").read_bytes()
        summary = json.loads((run / "summary.json").read_text())
        assert list(summary["phases"]) == ["2"]
        assert [e["frames"] for e in summary["phases"]["2"]["evals"]] == [0, 512, 1024]
        assert load_recipe(run / "recipe.yaml").phases == [2]
    critics = {load_recipe(r / "recipe.yaml").phase2.model.critic for r in runs}
    assert critics == {"acyclic", "cyclic"}
    stamps = {p: p.stat().st_mtime_ns for r in runs for p in r.iterdir() if p.is_file()}

    rc, again, out = _grid(capsys, tmp_path)
    assert rc == 0 and (again["trained"], again["skipped"]) == (0, 2)
    assert out.count("skipped, finished") == 2 and "c3po train:" not in out
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps  # nothing rewritten
    assert len(list((tmp_path / "multirun").iterdir())) == 2  # one Hydra sweep folder each


@pytest.mark.parametrize("done_meanwhile", [False, True])
def test_a_job_trains_under_its_run_folder_lock(tmp_path, monkeypatch, done_meanwhile):
    """Two grids with the same job: the second waits on the run folder's lock and, if the
    first finished the run meanwhile, skips it instead of training the folder again."""
    import contextlib

    import c3po.train.grid as grid

    events = []

    @contextlib.contextmanager
    def lock(folder):
        events.append(("lock", Path(folder).name))
        yield
        events.append(("unlock", Path(folder).name))

    checks = iter([False, done_meanwhile])  # before the lock; once it is held
    monkeypatch.setattr(grid, "_locked", lock)
    monkeypatch.setattr(grid, "finished", lambda recipe: next(checks))
    monkeypatch.setattr("c3po.train.run.train", lambda recipe, **kw: events.append(("train", "")))
    result = grid.train_job("nao-paper", ["budget=smoke"], tmp_path, share_phase1=False)
    name = Path(result.run_dir).name
    if done_meanwhile:
        assert result.status == "skipped" and events == [("lock", name), ("unlock", name)]
    else:
        assert result.status == "trained"
        assert events == [("lock", name), ("train", ""), ("unlock", name)]


def test_failed_job_is_reported_and_the_grid_exits_1(tmp_path, capsys):
    # through a launcher config of the user's own (--config-dir), a copy of the basic one
    conf = tmp_path / "conf" / "launcher"
    conf.mkdir(parents=True)
    (conf / "mine.yaml").write_text((CONFIG_DIR / "launcher" / "basic.yaml").read_text())
    rc = main(["grid", "nao-paper", "data=/nonexistent/set.npz,/nonexistent/other.npz", *TINY,
               "--root", str(tmp_path / "g"), "--config-dir", str(tmp_path / "conf"),
               "--launcher", "mine", "--json"])  # fmt: skip
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rc == 1 and report["failed"] == 2  # the second job ran after the first failed
    assert "/nonexistent/set.npz" in report["jobs"][0]["error"]
    assert "/nonexistent/other.npz" in report["jobs"][1]["error"]
    sweep = next((tmp_path / "g" / "multirun").iterdir())
    assert "launcher: mine" in (sweep / "0" / ".hydra" / "hydra.yaml").read_text()  # chosen


def test_launcher_names_are_checked(tmp_path):
    check_launcher("joblib")
    with pytest.raises(C3POError, match="'mine' is not one of basic, joblib, slurm$"):
        check_launcher("mine")
    with pytest.raises(C3POError, match="launcher/mine.yaml does not exist"):
        check_launcher("mine", tmp_path)
    (tmp_path / "launcher").mkdir()
    (tmp_path / "launcher" / "mine.yaml").write_text("# @package _global_\n")
    check_launcher("mine", tmp_path)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["nao-paper", "run_dir=x"], "the grid sets 'run_dir' itself"),
        (["nao-paper", "phase2.ppo.gama=0.9,0.99"], "unknown recipe key 'phase2.ppo.gama'"),
        (["nao-paper", "value=mc1,mc9"], "grid job 'nao-paper value=mc9'"),
        (["nao-paper", "seed=0,,1"], "cannot parse the grid"),
        (["nao-paper", "--jobs", "2"], "--jobs: only with --launcher joblib"),
        (["no-such-recipe"], "unknown recipe 'no-such-recipe'"),
    ],
)
def test_bad_grid_arguments_give_one_line_errors(argv, message, tmp_path, capsys):
    assert main(["grid", *argv, "--root", str(tmp_path), "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and err.startswith("c3po: error:")
    assert not (tmp_path / "multirun").exists()


def test_dry_run_lists_jobs_without_training(tmp_path, capsys):
    rc = main(["grid", "nao-paper,baxter-paper", "seed=0,1", "--root", str(tmp_path),
               "--dry-run", "--json"])  # fmt: skip
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rc == 0 and len(report["jobs"]) == 4
    assert report["jobs"][3]["run_dir"] == str((tmp_path / "baxter-paper/default-s1").absolute())
    assert not any(tmp_path.iterdir())
