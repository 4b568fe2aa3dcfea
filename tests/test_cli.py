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
