"""One progress bar for the long commands (optimisers, the network search), on stderr only
when it is a terminal."""
from __future__ import annotations

import sys
from typing import TextIO


class Bar:
    """``label [#####.....] done/total  <suffix>`` redrawn in place.

    Parameters
    ----------
    label : str
    total : int
        Number of steps.
    show : bool or None
        Draw it; by default when ``stream`` is a terminal.
    stream : TextIO, optional
        Default: standard error.
    """

    def __init__(self, label: str, total: int, show: bool | None = None,
                 stream: TextIO | None = None, width: int = 30):
        self.label, self.total, self.width = label, total, width
        self.stream = sys.stderr if stream is None else stream
        self.show = self.stream.isatty() if show is None else show

    def draw(self, done: int, suffix: str = "") -> None:
        if not self.show:
            return
        filled = int(self.width * min(done, self.total) / max(1, self.total))
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] "
                          f"{done}/{self.total}  {suffix}")
        self.stream.flush()

    def close(self) -> None:
        if self.show:
            self.stream.write("\n")
            self.stream.flush()
