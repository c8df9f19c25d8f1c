"""Progress lines of long commands (sweeps, start-up, DEM runs and calibrations)."""

from __future__ import annotations

import math
import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """A progress bar on a text stream (standard error by default).

    On a terminal the bar is one line rewritten in place (when the bar grows, or at most
    every :attr:`REFRESH` seconds for the details); written to a file or a pipe (the log of
    a background run) it is one complete line each time another tenth of the work is done,
    and the last state at :meth:`finish` (a run that ends early, such as a DEM run found
    steady, stops short of the whole bar), so that logs stay readable.

    Parameters
    ----------
    label : str
        What runs (``"sweep"``, ``"DEM"``), the first word of the line.
    stream : text stream, optional
        Where the bar goes (default ``sys.stderr``, looked up at each call).
    interactive : bool, optional
        Rewrite in place; default: whether ``stream`` is a terminal.
    """

    WIDTH = 30
    #: Seconds between rewrites of a terminal line whose bar has not grown.
    REFRESH = 0.5

    def __init__(
        self, label: str, stream: TextIO | None = None, interactive: bool | None = None
    ) -> None:
        self.label = label
        self._stream = stream
        self.interactive = interactive
        self.open = False  # a rewritten line not yet ended
        self.shown = (-1, -math.inf)  # (bar length, time) of the last terminal write
        self.logged_tenth = -1
        self.pending: str | None = None  # the last state not yet in the log
        self.start = time.perf_counter()

    def elapsed(self) -> float:
        """Seconds since the bar was made."""
        return time.perf_counter() - self.start

    @property
    def stream(self) -> TextIO:
        return self._stream if self._stream is not None else sys.stderr

    def _is_interactive(self) -> bool:
        if self.interactive is not None:
            return self.interactive
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    def update(self, fraction: float, detail: str) -> None:
        """Show ``fraction`` (0 to 1) of the work done, followed by ``detail``."""
        fraction = min(max(fraction, 0.0), 1.0)
        filled = int(self.WIDTH * fraction)
        line = f"{self.label} [{'#' * filled}{'.' * (self.WIDTH - filled)}] {detail}"
        if self._is_interactive():
            now = time.monotonic()
            if self.shown[0] == self.WIDTH and not self.open:
                return  # the whole bar was shown and its line ended
            if filled == self.shown[0] and now - self.shown[1] < self.REFRESH:
                return
            self.shown = (filled, now)
            self.stream.write("\r" + line)
            self.open = True
            if fraction >= 1.0:
                self.finish()
        else:
            tenth = int(10 * fraction)
            if tenth == self.logged_tenth:
                self.pending = line
                return
            self.logged_tenth = tenth
            self.pending = None
            self.stream.write(line + "\n")
        self.stream.flush()

    def finish(self) -> None:
        """End a rewritten line, or log the last state (after the work, an interruption or
        a failure)."""
        if self.pending is not None:
            self.stream.write(self.pending + "\n")
            self.stream.flush()
            self.pending = None
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False
