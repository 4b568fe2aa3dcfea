import subprocess
import sys

import pytest

from c3po.cli import main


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
    assert main(["bench", "--only", "nosuch"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nosuch" in err[0]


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
