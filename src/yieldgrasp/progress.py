"""One progress mechanism for every long command: a redrawn bar on a terminal, periodic lines elsewhere.

On a terminal (``stream.isatty()``) the bar is redrawn in place at most every ``min_interval_s``; in CI, under
``nohup`` or into a file it prints one whole line every ``line_interval_s`` (and at the end), so a log shows that
the command is alive and how far it is. Every command takes ``-q`` (no progress) and ``-v`` (lines every second,
even on a terminal) the same way (:func:`add_verbosity_options`, :func:`for_args`).

Hand-written, not tqdm: tqdm's import costs 35 ms (``python -X importtime -c "import tqdm"``, three runs here:
34.7-35.8 ms), 1.3 % of the main job, for the dozen lines below; rich costs more.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

#: Seconds between lines when the stream is not a terminal (CI, nohup, a log file).
LINE_INTERVAL_S = 10.0


def clock(seconds: float) -> str:
    """``mm:ss`` or ``h:mm:ss``; ``--:--`` when there is no estimate (NaN or inf)."""
    if seconds != seconds or seconds == float("inf"):
        return "--:--"
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h:d}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class Progress:
    """Progress of ``total`` units of work (cases, evaluations, frames, percent of a rollout).

    Args:
        total: Units in the whole job (0: unknown, no ETA).
        stream: Where to draw (None: nowhere).
        label: What is running.
        unit: What a unit is, for the text (``cases``, ``frames``, ``%``).
        already: Units finished before this run (a resume); they do not count towards the rate.
        min_interval_s: Redraw a terminal's bar at most this often (s).
        line_interval_s: Seconds between lines on a stream that is not a terminal.
        tty: Draw a bar (True) or lines (False); default: ``stream.isatty()``.
    """

    def __init__(
        self,
        total: int,
        stream: TextIO | None = sys.stderr,
        label: str = "",
        unit: str = "cases",
        *,
        already: int = 0,
        min_interval_s: float = 0.2,
        line_interval_s: float = LINE_INTERVAL_S,
        tty: bool | None = None,
    ):
        self.total, self.already, self.done = total, already, already
        self.stream, self.label, self.unit = stream, label, unit
        self.tty = bool(tty if tty is not None else (stream is not None and getattr(stream, "isatty", bool)()))
        self.interval_s = min_interval_s if self.tty else line_interval_s
        self.t0 = time.perf_counter()
        self._last = -float("inf")
        self._closed = False

    @property
    def rate(self) -> float:
        """Units per second in this run."""
        dt = time.perf_counter() - self.t0
        return (self.done - self.already) / dt if dt > 0 else 0.0

    def line(self) -> str:
        """The progress as text: the bar (with a known total), the count, the rate and the time left."""
        rate = self.rate
        if not self.total:
            return f"{self.label} {self.done} {self.unit}  {rate:.1f} {self.unit}/s"
        frac = min(self.done / self.total, 1.0)
        bar = "#" * int(25 * frac) + "." * (25 - int(25 * frac))
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        return f"{self.label} [{bar}] {self.done}/{self.total} {self.unit}  {rate:.1f} {self.unit}/s  ETA {clock(eta)}"

    def update(self, units: int = 1) -> None:
        """Count finished units and draw (rate-limited; always at the end)."""
        self.set(self.done + units)

    def set(self, done: int) -> None:
        """Set the units finished and draw (rate-limited; always at the end)."""
        self.done = done
        now = time.perf_counter()
        end = bool(self.total) and self.done >= self.total
        if self.stream is None or self._closed or (now - self._last < self.interval_s and not end):
            return
        self._last = now
        self.stream.write(("\r" if self.tty else "") + self.line() + ("" if self.tty and not end else "\n"))
        self.stream.flush()
        self._closed = end

    def close(self) -> None:
        """End the bar's line on a terminal (when the job ended short of its total)."""
        if self.stream is not None and self.tty and not self._closed and self._last > -float("inf"):
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True


def add_verbosity_options(parser) -> None:
    """``-q/--quiet`` and ``-v/--verbose`` on a command's argparse parser (the same on every command)."""
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    parser.add_argument("-v", "--verbose", action="store_true", help="a progress line every second, even on a terminal")


#: Seconds between lines with ``-v``.
VERBOSE_LINE_INTERVAL_S = 1.0


def make(
    total: int, stream: TextIO | None, label: str, unit: str = "cases", *, already: int = 0, verbose: bool = False
) -> Progress:
    """A progress on ``stream`` (None: silent); ``verbose``: whole lines every second, even on a terminal (``-v``)."""
    if verbose and stream is not None:
        return Progress(total, stream, label, unit, already=already, tty=False, line_interval_s=VERBOSE_LINE_INTERVAL_S)
    return Progress(total, stream, label, unit, already=already)


def for_args(args, total: int, label: str, unit: str = "cases", already: int = 0) -> Progress:
    """The progress a command's ``-q``/``-v`` options ask for, on stderr (:func:`make`)."""
    quiet = getattr(args, "quiet", False) or getattr(args, "no_progress", False)
    verbose = getattr(args, "verbose", False)
    return make(total, None if quiet and not verbose else sys.stderr, label, unit, already=already, verbose=verbose)
