"""One progress display for every long loop: a tqdm bar on a terminal, a few lines otherwise.

A bar redraws itself with carriage returns; written to a log file or a CI console that is
hundreds of updates on one line. :func:`progress` therefore draws a tqdm bar only when its
stream is a terminal, and otherwise prints a few plain lines (by default at 0, 25, 50, 75 and
100 %), each ending in a newline. Both kinds stay silent for loops shorter than ``delay``
seconds, so quick commands (and their one-line errors) print nothing extra. A step that may run
for minutes (an oracle's search, a simulation) asks for a ``heartbeat``: the display is then
redrawn (a terminal) or its line printed again (elsewhere) every so many seconds while nothing
advances, so a slow step never looks like a hung one.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import IO, Any


def progress(
    iterable: Iterable[Any] | None = None,
    *,
    total: int | None = None,
    desc: str = "",
    unit: str = "it",
    enabled: bool = True,
    lines: int = 4,
    delay: float = 1.0,
    leave: bool = True,
    file: IO[str] | None = None,
    heartbeat: float | None = None,
) -> Any:
    """A progress display over ``iterable`` (or ``total`` steps advanced with ``update(n)``).

    Args:
        iterable: items to iterate over (its ``len`` is the total where it has one).
        total: number of steps when there is no iterable, or to override its length.
        desc: what is progressing; change it with ``set_description`` as stages change.
        unit: name of one step (``file``, ``batch``, ``method``).
        enabled: False gives a silent stand-in with the same methods.
        lines: away from a terminal, the progress is split into this many intervals and a
            line is printed at each boundary (4: at 0, 25, 50, 75, 100 %).
        delay: print nothing until this many seconds have passed.
        leave: on a terminal, keep the finished bar on screen.
        file: the stream (default: stderr at the time of the call).
        heartbeat: while nothing advances, redraw the bar (terminal) or print the current line
            again (elsewhere) every this many seconds, elapsed time updated (None: never).

    Returns:
        An object with ``update(n=1)``, ``set_description(desc)``, ``set_postfix(**fields)``,
        ``close()``, iteration (when given an iterable) and use as a context manager: a tqdm
        bar on a terminal, a :class:`LineProgress` elsewhere.
    """
    stream = sys.stderr if file is None else file
    if total is None and iterable is not None and hasattr(iterable, "__len__"):
        total = len(iterable)  # type: ignore[arg-type]
    if enabled and _is_terminal(stream):
        from tqdm.auto import tqdm

        bar = tqdm(
            iterable, total=total, desc=desc, unit=unit, delay=delay, leave=leave,
            file=stream, dynamic_ncols=True,
        )  # fmt: skip
        if heartbeat is not None:  # ends with the bar: tqdm's close() sets ``disable``
            _Heartbeat(heartbeat, bar.refresh, lambda: bar.disable)
        return bar
    return LineProgress(
        iterable, total=total, desc=desc, unit=unit, enabled=enabled, lines=lines, delay=delay,
        file=stream, heartbeat=heartbeat,
    )  # fmt: skip


class _Heartbeat:
    """Calls ``beat()`` every ``every`` seconds on a daemon thread until ``done()`` is true."""

    def __init__(self, every: float, beat: Any, done: Any) -> None:
        self.every = max(float(every), 0.01)
        self.beat = beat
        self.done = done
        self.stopped = threading.Event()
        threading.Thread(target=self._run, name="c3po-progress-heartbeat", daemon=True).start()

    def _run(self) -> None:
        while not self.stopped.wait(self.every):
            if self.done():
                return
            try:
                self.beat()
            except (ValueError, OSError):  # the stream was closed under us
                return

    def stop(self) -> None:
        self.stopped.set()


def _is_terminal(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


class LineProgress:
    """Progress as a few plain lines, ``desc: 3/12 files (25%), 4 s`` (no carriage returns).

    A line is printed when the count crosses one of ``lines`` equal intervals of ``total``
    (and at 0 % on the first update past ``delay``); without a total, one line at the end.
    With ``heartbeat`` seconds, the current line is printed again whenever that long has passed
    without one (past ``delay``), until :meth:`close`.
    """

    def __init__(
        self,
        iterable: Iterable[Any] | None = None,
        *,
        total: int | None = None,
        desc: str = "",
        unit: str = "it",
        enabled: bool = True,
        lines: int = 4,
        delay: float = 0.0,
        file: IO[str] | None = None,
        heartbeat: float | None = None,
    ) -> None:
        self.iterable = iterable
        self.total = total
        self.desc = desc
        self.unit = unit
        self.enabled = enabled
        self.lines = max(int(lines), 1)
        self.delay = delay
        self.file = sys.stderr if file is None else file
        self.n = 0
        self.postfix = ""
        self.start = time.perf_counter()
        self._printed = -1  # index of the last interval boundary printed
        self._closed = False
        self._lock = threading.Lock()  # the heartbeat prints from its own thread
        self._last_line = self.start
        self._show(force_start=True)
        self._heartbeat = None
        if heartbeat is not None and enabled:
            self._heartbeat = _Heartbeat(heartbeat, self._beat, lambda: self._closed)

    # ------------------------------------------------------------------ tqdm's interface
    def __iter__(self) -> Iterator[Any]:
        if self.iterable is None:
            raise TypeError("LineProgress: nothing to iterate over (it was given a total)")
        try:
            for item in self.iterable:
                yield item
                self.update(1)
        finally:
            self.close()

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def update(self, n: int = 1) -> None:
        """Advance by ``n`` steps; print a line if an interval boundary was crossed."""
        self.n += n
        self._show()

    def set_description(self, desc: str, refresh: bool = True) -> None:
        """The text before the count (e.g. the stage now running)."""
        self.desc = desc

    def set_postfix(self, refresh: bool = True, **fields: Any) -> None:
        """Figures appended to the next lines (``loss=1.2e-03``)."""
        self.postfix = ", ".join(f"{k}={v}" for k, v in fields.items())

    def close(self) -> None:
        """Print the final line (the 100 % one, or the count without a total) if due."""
        if self._closed:
            return
        self._closed = True
        if self._heartbeat is not None:
            self._heartbeat.stop()
        if self.total is None and self.n:
            self._line()

    # ------------------------------------------------------------------ internals
    def _show(self, force_start: bool = False) -> None:
        if not self.enabled or self._closed or not self.total:
            return
        boundary = min(self.n * self.lines // self.total, self.lines)
        if boundary <= self._printed and not force_start:
            return
        if time.perf_counter() - self.start < self.delay:
            return
        self._printed = boundary
        self._line()

    def _beat(self) -> None:
        """The heartbeat: the current line again, if none came for ``heartbeat`` seconds."""
        now = time.perf_counter()
        if self._closed or now - self.start < self.delay:
            return
        if self._heartbeat is not None and now - self._last_line >= self._heartbeat.every:
            self._line()

    def _line(self) -> None:
        if not self.enabled:
            return
        with self._lock:
            self._last_line = time.perf_counter()
            self._print_line()

    def _print_line(self) -> None:
        elapsed = time.perf_counter() - self.start
        count = f"{self.n}/{self.total}" if self.total else f"{self.n}"
        units = self.unit if (self.total or self.n) == 1 else _plural(self.unit)
        pct = f" ({100 * self.n // self.total}%)" if self.total else ""
        extra = f", {self.postfix}" if self.postfix else ""
        label = f"{self.desc}: " if self.desc else ""
        print(f"{label}{count} {units}{pct}{extra}, {elapsed:.0f} s", file=self.file, flush=True)


def _plural(unit: str) -> str:
    return unit + ("es" if unit.endswith(("s", "x", "ch", "sh")) else "s")
