"""Progress: a tqdm bar on a terminal; elsewhere a few plain lines, never carriage returns."""

from __future__ import annotations

import io

from c3po.utils.progress import LineProgress, progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_log_gets_five_lines_for_a_long_loop():
    log = io.StringIO()
    seen = list(progress(range(200), desc="prepare", unit="file", delay=0.0, file=log))
    assert seen == list(range(200))
    text = log.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    counts = [line.split(": ", 1)[1].split(" files")[0] for line in lines]
    assert counts == ["0/200", "50/200", "100/200", "150/200", "200/200"]
    assert lines[-1].startswith("prepare: 200/200 files (100%), ")


def test_manual_updates_stages_and_postfix():
    log = io.StringIO()
    with progress(total=3, desc="ik: commands", unit="stage", lines=3, delay=0.0, file=log) as bar:
        bar.set_description("ik: servo simulation")
        bar.update(1)
        bar.set_postfix(loss="1.2e-03")
        bar.update(2)
    lines = log.getvalue().splitlines()
    assert [line.rsplit(", ", 1)[0] for line in lines] == [
        "ik: commands: 0/3 stages (0%)",
        "ik: servo simulation: 1/3 stages (33%)",
        "ik: servo simulation: 3/3 stages (100%), loss=1.2e-03",
    ]


def test_quick_loops_and_disabled_progress_print_nothing():
    log = io.StringIO()
    assert list(progress(range(50), desc="quick", delay=60.0, file=log)) == list(range(50))
    assert sum(1 for _ in progress(range(7), enabled=False, delay=0.0, file=log)) == 7
    with progress(total=4, enabled=False, delay=0.0, file=log) as bar:
        bar.update(4)
    assert log.getvalue() == ""


def test_without_a_total_one_line_at_the_end():
    log = io.StringIO()
    assert sum(progress(iter([1, 2, 3]), desc="stream", delay=0.0, file=log)) == 6
    assert log.getvalue().splitlines()[0].startswith("stream: 3 its, ")


def test_a_terminal_gets_a_tqdm_bar():
    from tqdm.auto import tqdm

    term = Terminal()
    bar = progress(total=10, desc="phase 1", delay=0.0, file=term)
    assert isinstance(bar, tqdm)
    bar.update(10)
    bar.close()
    assert "phase 1" in term.getvalue()
    assert isinstance(progress(total=10, file=io.StringIO()), LineProgress)


def test_a_heartbeat_repeats_the_line_while_a_step_runs_on():
    """A long step (an oracle's search) prints its line again every ``heartbeat`` seconds, and
    nothing more once the display is closed."""
    import time

    log = io.StringIO()
    with progress(total=2, desc="oracle: commands", unit="stage", lines=2, delay=0.0,
                  file=log, heartbeat=0.05) as bar:  # fmt: skip
        time.sleep(0.4)
        bar.set_description("oracle: metrics")
        bar.update(1)
        bar.update(1)
    lines = log.getvalue().splitlines()
    beats = [line for line in lines if line.startswith("oracle: commands: 0/2 stages (0%), ")]
    assert len(beats) >= 3  # the first line, then the heartbeat's
    assert lines[-1].startswith("oracle: metrics: 2/2 stages (100%)")
    time.sleep(0.2)
    assert log.getvalue().splitlines() == lines  # closed: the heartbeat has stopped


def test_a_heartbeat_waits_for_the_delay_and_is_silent_when_disabled():
    import time

    log = io.StringIO()
    with progress(total=2, desc="quick", delay=60.0, file=log, heartbeat=0.02):
        time.sleep(0.15)
    with progress(total=2, desc="off", enabled=False, delay=0.0, file=log, heartbeat=0.02):
        time.sleep(0.15)
    assert log.getvalue() == ""


def test_a_heartbeat_redraws_a_terminal_bar():
    import time

    term = Terminal()
    bar = progress(total=3, desc="oracle", delay=0.0, file=term, heartbeat=0.05)
    drawn = term.getvalue().count("\r")
    time.sleep(0.4)
    assert term.getvalue().count("\r") >= drawn + 3  # redrawn while nothing advanced
    bar.close()
    closed = term.getvalue()
    time.sleep(0.2)
    assert term.getvalue() == closed
