"""``c3po reproduce fig5|table2`` on a tiny grid (one robot, one seed, runs of seconds): the
PNG and the Markdown table, their figures against the runs', the runs shared between the two,
and building both again from the finished runs without training."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest

from c3po.cli import main
from c3po.train.reproduce import ABLATIONS, PAPER_TABLE2, plan
from tests.test_grid import TINY

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _reproduce(capsys, *argv: str) -> tuple[int, dict, str]:
    capsys.readouterr()
    rc = main(["reproduce", *argv, "--json"])
    out = capsys.readouterr().out
    return rc, json.loads(out.strip().splitlines()[-1]), out


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """fig5 then table2 for NAO, 1 seed, budget smoke cut shorter: (out folder, fig5 report,
    table2 report, table2 stdout)."""
    out = tmp_path_factory.mktemp("reproduce")
    common = ["--robot", "nao", "--budget", "smoke", "--seeds", "1", "--out", str(out), *TINY]
    reports = []
    for experiment in ("fig5", "table2"):
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            rc = main(["reproduce", experiment, *common, "--json"])
        assert rc == 0
        text = buffer.getvalue()
        reports += [json.loads(text.strip().splitlines()[-1]), text]
    return out, reports[0], reports[2], reports[3]


def test_fig5_writes_a_png_of_the_four_ablation_curves(reproduced):
    out, fig5, _, _ = reproduced
    png = Path(fig5["png"])
    assert png == out / "fig5.png" and png.read_bytes()[:8] == PNG_MAGIC
    curves = json.loads((out / "fig5.json").read_text())["curves"]["nao"]
    assert sorted(curves) == ["filtered_acyclic", "filtered_cyclic", "raw_acyclic", "raw_cyclic"]
    assert fig5["runs"] == fig5["finished"] == 4 and fig5["failed"] == []
    for ablation, curve in curves.items():
        run = out / "runs" / "nao-paper" / (
            f"ablation={ablation},budget=smoke,phase1.frames_per_class=200,"
            "phase1.max_skeleton_frames=500,phase2.frames=1024,phase2.model.hidden_size=64,"
            "phase2.ppo.frames_per_batch=512,value=gae-s0"
        )  # fmt: skip
        evals = json.loads((run / "summary.json").read_text())["phases"]["2"]["evals"]
        assert curve["frames"] == [0, 512, 1024] == [e["frames"] for e in evals]
        assert curve["mean"] == pytest.approx([e["eval/reward_filtered"] for e in evals])
        assert curve["std"] == [0.0, 0.0, 0.0] and curve["seeds"] == 1


def test_table2_rows_match_the_runs_and_the_paper(reproduced):
    out, _, table2, text = reproduced
    rows = {r["estimator"]: r for r in table2["rows"]}
    assert list(rows) == ["td0", "gae", "mc1", "mc3", "mc5"]
    # gae on filtered/cyclic is also Fig. 5's filtered_cyclic run: trained once, 8 runs in all
    assert len(list((out / "runs" / "nao-paper").glob("*/summary.json"))) == 8
    for name, row in rows.items():
        (run,) = (Path(r) for r in row["runs"])
        summary = json.loads((run / "summary.json").read_text())["phases"]["2"]
        assert f"value={name}" in run.name
        assert row["mean"] == pytest.approx(summary["reward_filtered"], abs=1e-6)
        assert 0 < row["std"] < 0.5 and row["seed_std"] == 0.0 and row["seeds"] == 1
        assert row["frames"] == 200
    assert rows["td0"]["paper_mean"] == rows["gae"]["paper_mean"] == PAPER_TABLE2["nao"]["td"][0]
    assert rows["mc3"]["paper_std"] == PAPER_TABLE2["nao"]["mc3"][1]
    markdown = (out / "table2.md").read_text()
    assert table2["table"] == str(out / "table2.md") and markdown.strip() in text
    line = next(x for x in markdown.splitlines() if x.startswith("| nao | mc1 |"))
    assert line.endswith("| MC 1-step | 0.5884 | 0.1722 |")
    assert f"{rows['mc1']['mean']:.4f}" in line
    assert f"table: {out / 'table2.md'}" in text


def test_no_train_rebuilds_from_finished_runs(reproduced, capsys):
    out, _, table2, _ = reproduced
    stamps = {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("*.pt")}
    sweeps = len(list((out / "runs" / "multirun").iterdir()))
    args = ["--robot", "nao", "--budget", "smoke", "--seeds", "1", "--out", str(out), *TINY]
    rc, again, _ = _reproduce(capsys, "table2", *args, "--no-train")
    assert rc == 0 and [r["mean"] for r in again["rows"]] == [r["mean"] for r in table2["rows"]]
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert len(list((out / "runs" / "multirun").iterdir())) == sweeps  # no grid launched


def test_plan_names_the_runs_of_each_experiment(tmp_path):
    p = plan("table2", ["nao", "baxter"], "quick", 2, tmp_path)
    assert p.recipes == ["nao-paper", "baxter-paper"] and len(p.runs) == 20
    assert "phase2.eval.every=20000" in p.overrides
    first = p.runs[0]
    assert (first.robot, first.variant, first.seed) == ("nao", "td0", 0)
    assert first.run_dir == (tmp_path / "nao-paper/ablation=filtered_cyclic,budget=quick,"
                             "value=td0-s0").absolute()  # fmt: skip
    # Hydra's own keys reach the launcher and leave the run folders alone
    slurm = plan("fig5", ["c3po"], "paper", 1, tmp_path, ["hydra.launcher.partition=cpu"])
    assert "hydra.launcher.partition=cpu" in slurm.overrides
    assert [r.run_dir.name for r in slurm.runs] == [
        f"ablation={a},budget=paper,value=gae-s0" for a in ABLATIONS
    ]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["fig5", "--seeds", "0"], "--seeds: must be a positive number"),
        (["fig6"], "invalid choice: 'fig6'"),
        (["table2", "--robot", "r2d2"], "invalid choice: 'r2d2'"),
        (["table2", "--budget", "huge"], "invalid choice: 'huge'"),
        (["fig5", "phase2.ppo.gama=0.9"], "unknown recipe key 'phase2.ppo.gama'"),
        (["fig5", "run_dir=x"], "the grid sets 'run_dir' itself"),
    ],
)
def test_bad_reproduce_arguments_give_one_line_errors(argv, message, tmp_path, capsys):
    try:
        rc = main(["reproduce", *argv, "--out", str(tmp_path)])
    except SystemExit as exc:  # argparse's usage errors
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and err.startswith("c3po: error:")


def test_no_train_without_runs_is_a_one_line_error(tmp_path, capsys):
    rc = main(["reproduce", "fig5", "--robot", "nao", "--out", str(tmp_path), "--no-train"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "fig5: none of its 12 runs is finished" in err
    assert len(err.splitlines()) == 1


def test_frame_axes_tick_in_thousands_and_millions():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from c3po.train.reproduce import _frames_axis

    fig, ax = plt.subplots()
    _frames_axis(ax, "training frames")
    short = ax.xaxis.get_major_formatter()
    assert [short(v, 0) for v in (0, 500, 25_000, 200_000, 1_000_000, 1_500_000)] == [
        "0", "500", "25k", "200k", "1M", "1.5M"
    ]  # fmt: skip
    assert ax.get_xlabel() == "training frames"
    plt.close(fig)
