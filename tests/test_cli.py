import argparse
import subprocess
import sys

import pytest

from c3po.cli import main
from c3po.robots.sim import SIM_MODES


def test_help_lists_commands(capsys):
    assert main([]) == 2
    out = capsys.readouterr().out
    assert "COMMAND" in out


def test_console_script_runs_as_module():
    res = subprocess.run(
        [sys.executable, "-m", "c3po", "--version"], capture_output=True, text=True
    )
    assert res.returncode == 0 and res.stdout.startswith("c3po ")


def test_bench_rejects_unknown_area(capsys):
    from c3po.bench import AREAS

    with pytest.raises(SystemExit) as exc:
        main(["bench", "--only", "nosuch"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nosuch" in err[0]
    assert all(f"'{area}'" in err[0] for area in AREAS)  # the allowed values are listed


def _subparser(name: str) -> argparse.ArgumentParser:
    from c3po.cli import build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return sub.choices[name]


@pytest.mark.parametrize("command", ["eval", "compare", "bench"])
def test_evaluation_commands_describe_themselves_and_every_option(command):
    parser = _subparser(command)
    assert parser.description and len(parser.description.split()) > 40  # one paragraph
    assert "SPEC" not in parser.description
    for action in parser._actions:
        assert action.help and "SPEC" not in action.help, action.option_strings


def test_bench_only_lists_its_choices(capsys):
    from c3po.bench import AREAS

    only = next(a for a in _subparser("bench")._actions if "--only" in a.option_strings)
    assert tuple(only.choices) == AREAS
    assert all(area in only.help for area in AREAS)


def test_eval_and_compare_take_their_methods_from_the_registry():
    from c3po.evaluate.methods import method_names

    names = method_names()
    for command, option in (("eval", "--method"), ("compare", "--methods")):
        action = next(a for a in _subparser(command)._actions if option in a.option_strings)
        assert all(f"{name}: " in action.help for name in names)
    sim = next(a for a in _subparser("eval")._actions if "--sim" in a.option_strings)
    assert sim.metavar == "|".join(SIM_MODES) and sim.default == "servo"


def test_sim_takes_only_its_two_modes(capsys):
    for command in (["eval", "--method", "ik"], ["compare"]):
        assert main([*command, "--robot", "nao", "--sim", "physics"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == ["c3po: error: --sim: expected servo or kinematic, got 'physics'"]


def test_help_does_not_import_torch():
    code = "import sys; from c3po.cli import build_parser; build_parser(); print('torch' in sys.modules)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.strip() == "False", res.stderr


def test_overrides_may_follow_an_option(capsys):
    """`c3po recipes nao --json seed=4`: the override after the option is not lost."""
    import json

    assert main(["recipes", "nao", "phases=[1]", "--json", "seed=4"]) == 0
    resolved = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert resolved["seed"] == 4 and resolved["phases"] == [1]


def test_unknown_option_is_still_rejected(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["recipes", "nao", "--jsn", "seed=4"])
    assert exc.value.code == 2
    assert "--jsn" in capsys.readouterr().err


def test_usage_errors_are_one_line_with_status_2(capsys):
    import pytest

    with pytest.raises(SystemExit) as exc:
        main(["data", "prepare", "--raw", "x", "--out", "y", "--seed", "abc"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("c3po: error:") and "--seed" in err[0]


# ---------------------------------------------------------------------------------------------
# Usage errors: one line, the (sub)command's help, train's two robot forms


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["train", "nao", "--robot", "nao"],
            "c3po: error: unrecognized arguments: --robot nao; c3po train takes a robot name or "
            "folder as robot=nao, or a packaged robot as the positional recipe (c3po train nao) "
            "(see c3po train --help)",
        ),
        (
            ["train", "nao", "seed=1", "--robot=path/to/my_robot"],
            "c3po: error: unrecognized arguments: --robot=path/to/my_robot; c3po train takes a "
            "robot name or folder as robot=path/to/my_robot, or a packaged robot as the positional "
            "recipe (c3po train nao) (see c3po train --help)",
        ),
        (
            ["eval", "--robt", "nao"],
            "c3po: error: unrecognized arguments: --robt nao (see c3po eval --help)",
        ),
        (
            ["data", "prepare", "--raw", "x", "--out", "y", "--seed", "abc"],
            "c3po: error: argument --seed: invalid int value: 'abc' (see c3po data prepare --help)",
        ),
        (["--bogus"], "c3po: error: unrecognized arguments: --bogus (see c3po --help)"),
    ],
)
def test_usage_errors_name_the_command_once_and_its_help(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert capsys.readouterr().err.splitlines() == [message]


# ---------------------------------------------------------------------------------------------
# Robot and recipe names in any case, a suggestion for a near miss


def test_robot_names_are_accepted_in_any_case():
    from c3po.robots import check_robot, load_robot, resolve_robot_yaml

    assert load_robot("NAO") is load_robot("nao")  # one robot, one cached load
    assert load_robot("Pepper").name == "pepper"
    assert resolve_robot_yaml("BaXtEr") == resolve_robot_yaml("baxter")
    assert check_robot("NAO") == "nao" and check_robot(None) is None


@pytest.mark.parametrize(
    "name, hint", [("nau", "; did you mean nao?"), ("pepperr", "; did you mean pepper?"),
                   ("r2d2", "")],
)  # fmt: skip
def test_an_unknown_robot_suggests_the_close_one(name, hint):
    from c3po.robots import list_robots, load_robot
    from c3po.utils.errors import C3POError

    with pytest.raises(C3POError) as exc:
        load_robot(name)
    assert str(exc.value) == (
        f"unknown robot {name!r} (available: {', '.join(list_robots())}; or give a robot "
        f"folder){hint}"
    )


def test_recipe_and_paper_robot_names_in_any_case():
    from c3po.commands.reproduce import paper_robot
    from c3po.train.recipe import find_recipe
    from c3po.utils.errors import C3POError

    assert find_recipe("NAO") == find_recipe("nao") and find_recipe("Nao-Paper").stem == "nao-paper"
    with pytest.raises(C3POError, match=r"unknown recipe 'nao-papr' .*; did you mean nao-paper\?$"):
        find_recipe("nao-papr")
    assert paper_robot("BAXTER") == "baxter"
    with pytest.raises(argparse.ArgumentTypeError, match=r"did you mean nao\?$"):
        paper_robot("nau")


# ---------------------------------------------------------------------------------------------
# Cheap checks before the heavy imports


_RUNNER = (
    "import sys; from c3po.cli import main; status = main(sys.argv[1:]); "
    "print(status, 'torch' in sys.modules, 'mujoco' in sys.modules)"
)


def _run_cli(*argv: str) -> tuple[str, str]:
    res = subprocess.run(
        [sys.executable, "-c", _RUNNER, *argv], capture_output=True, text=True, timeout=120
    )
    return res.stdout.strip(), res.stderr.strip()


def test_a_failing_run_dir_check_exits_2_without_importing_torch(tmp_path):
    (tmp_path / "phase1.pt").write_bytes(b"")  # a run of the recipe's phases is there
    out, err = _run_cli("train", "nao", f"run_dir={tmp_path}")
    assert out == "2 False False"
    assert err == (
        f"c3po: error: run_dir {tmp_path} already holds a run of phases [1, 2, 3]; pass "
        "resume=true to continue it, overwrite=true to replace it, or another run_dir"
    )
    assert not (tmp_path / "recipe.yaml").exists()  # nothing written


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["train", "nao", "robot=NAU"], "unknown robot 'NAU' (available: "),
        (["train", "nao", "data=/nonexistent/data.npz"], "/nonexistent/data.npz: prepared"),
        (["eval", "--method", "ik", "--robot", "nau"], "; did you mean nao?"),
        (["compare", "--robot", "nao", "--recording", "/nonexistent/walk.csv"],
         "/nonexistent/walk.csv: no such file"),
    ],
)  # fmt: skip
def test_cheap_checks_fail_before_torch_is_imported(argv, needle):
    out, err = _run_cli(*argv)
    assert out == "2 False False"
    assert len(err.splitlines()) == 1 and err.startswith("c3po: error: ") and needle in err


def test_a_packaged_robot_in_any_case_is_canonical_in_the_recipe(tmp_path):
    from c3po.train.recipe import load_recipe
    from c3po.train.run import check_cheap_inputs

    recipe = load_recipe("nao", ["robot=NAO", f"run_dir={tmp_path / 'run'}"])
    assert check_cheap_inputs(recipe) == tmp_path / "run" and recipe.robot == "nao"
    assert not (tmp_path / "run").exists()  # checked, not created


# ---------------------------------------------------------------------------------------------
# The closing table of c3po train: which column is the headline; the smoke budget's note


_COMPARISON = {
    "policy": {"reached_raw": 0.61, "reached_clean": 0.6, "commanded_raw": 0.7, "frames_per_s": 9e4},
    "analytic": {"reached_raw": 0.7, "reached_clean": 0.65, "commanded_raw": 0.9,
                 "frames_per_s": 1e5},
}  # fmt: skip


def test_the_closing_table_names_its_headline_and_the_smoke_note():
    from c3po.train.run import (
        COMPARISON_LEGEND,
        COMPARISON_LEGEND_RAW,
        SMOKE_NOTE,
        comparison_table,
    )

    lines = comparison_table(_COMPARISON, budget="quick").splitlines()
    assert lines[0].startswith("| method | reached, raw | reached, clean |") and len(lines) == 6
    assert lines[-2:] == ["", COMPARISON_LEGEND]
    assert COMPARISON_LEGEND.startswith("headline: reached, clean (")
    assert comparison_table(_COMPARISON, budget="smoke").splitlines()[-2:] == [
        COMPARISON_LEGEND,
        SMOKE_NOTE,
    ]
    assert "not expected to beat the solvers" in SMOKE_NOTE
    raw_only = {k: {**v, "reached_clean": None} for k, v in _COMPARISON.items()}
    assert comparison_table(raw_only).splitlines()[-1] == COMPARISON_LEGEND_RAW


@pytest.mark.parametrize("budget", ["smoke", "quick"])
def test_train_prints_the_legend_under_its_table(budget, monkeypatch, capsys):
    import c3po.train.run as run
    from c3po.train.recipe import load_recipe

    seen = {}

    def fake_train(recipe, progress=True):
        seen["budget"] = recipe.budget
        return {"phases": {"2": {"reward": 0.6}}, "comparison": _COMPARISON,
                "run_dir": "runs/x", "seconds": 1.0}  # fmt: skip

    monkeypatch.setattr(run, "train", fake_train)
    assert main(["train", "nao", f"budget={budget}", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert seen["budget"] == budget and load_recipe("nao").budget == "quick"
    table = run.comparison_table(_COMPARISON, budget=budget)
    assert table in out and run.COMPARISON_LEGEND in out
    assert (run.SMOKE_NOTE in out) == (budget == "smoke")
