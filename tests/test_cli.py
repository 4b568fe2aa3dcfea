import subprocess
import sys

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
