"""Source locations, diagnostics and the exceptions of the netlist layer.

Every diagnostic carries a :class:`SourceLoc` so that messages read like a
compiler's: ``path:line:col: message`` followed by the source line and a caret.
All errors of one file are collected and raised together as a single
:class:`NetlistError`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Literal

Severity = Literal["error", "warning"]


@dataclass(frozen=True, init=False)
class SourceLoc:
    """A position in a netlist file.

    Parameters
    ----------
    path : str
        File path as given by the user (or ``"<string>"``).
    line : int
        1-based physical line number.
    col : int
        1-based column of the offending text.
    text : str
        The physical source line, for the caret display.
    """

    path: str = "<string>"
    line: int = 0
    col: int = 1
    text: str = ""

    def __init__(self, path: str = "<string>", line: int = 0, col: int = 1, text: str = "",
                 _set=object.__setattr__):
        # the parser makes one per line; the generated frozen __init__ looks
        # object.__setattr__ up for every field (1.6 us), a bound default once (0.9 us)
        _set(self, "path", path)
        _set(self, "line", line)
        _set(self, "col", col)
        _set(self, "text", text)

    def __str__(self) -> str:
        if self.line <= 0:  # the file as a whole (unreadable, empty): no line to point at
            return self.path
        return f"{self.path}:{self.line}:{self.col}"

    def relative_to(self, here: "SourceLoc") -> str:
        """Where this is, said from ``here``: ``line 13`` in the same file, else
        ``inc.lib:13`` (the other file named)."""
        if self.path == here.path:
            return f"line {self.line}"
        return f"{self.path}:{self.line}"

    def at_col(self, col: int) -> "SourceLoc":
        """Return the same line with another column (itself when it is that column)."""
        col = max(1, col)
        return self if col == self.col else SourceLoc(self.path, self.line, col, self.text)


@dataclass(frozen=True)
class Diagnostic:
    """One message about a netlist, with its location and severity."""

    loc: SourceLoc
    message: str
    severity: Severity = "error"

    def format(self, show_source: bool = True) -> str:
        """Render as ``path:line:col: severity: message`` plus source and caret."""
        head = f"{self.loc}: {self.severity}: {self.message}"
        if not show_source or not self.loc.text:
            return head
        src = self.loc.text.rstrip("\n").expandtabs(1)
        col = self.loc.col - 1
        if len(src) > ECHO_WIDTH:  # a megabyte line is shown as a window around the column
            start = max(0, min(col - ECHO_WIDTH // 2, len(src) - ECHO_WIDTH))
            src = ("…" if start else "") + src[start:start + ECHO_WIDTH] + \
                ("…" if start + ECHO_WIDTH < len(src) else "")
            col = col - start + (1 if start else 0)
        caret = " " * col + "^"
        return f"{head}\n    {src}\n    {caret}"

    def __str__(self) -> str:
        return self.format()


#: Source lines longer than this are echoed as a window around the error's column.
ECHO_WIDTH = 160
#: At most this many diagnostics are printed; the rest are counted.
MAX_SHOWN = 50


class CircuitError(Exception):
    """The root of every exception the ``circuits`` package raises on purpose."""


class NetlistError(CircuitError, ValueError):
    """A netlist could not be read or is inconsistent.

    Carries every error found in the file (``.diagnostics``), not just the first; its
    message shows the first :data:`MAX_SHOWN` and counts the rest.
    """

    def __init__(self, diagnostics: Iterable[Diagnostic] | str):
        if isinstance(diagnostics, str):
            diagnostics = [Diagnostic(SourceLoc(), diagnostics)]
        self.diagnostics: tuple[Diagnostic, ...] = tuple(diagnostics)
        shown = [d.format() for d in self.diagnostics[:MAX_SHOWN]]
        if len(self.diagnostics) > MAX_SHOWN:
            shown.append(f"... and {len(self.diagnostics) - MAX_SHOWN} more error(s) not shown")
        super().__init__("\n".join(shown))


class MissingExtra(CircuitError, ImportError):
    """An optional dependency (a package extra) is not installed; the message says which
    ``pip install`` brings it."""


@dataclass
class DiagnosticSink:
    """Collects diagnostics while one file is processed (local to a parse call)."""

    items: list[Diagnostic] = field(default_factory=list)

    def error(self, loc: SourceLoc, message: str) -> None:
        self.items.append(Diagnostic(loc, message, "error"))

    def warning(self, loc: SourceLoc, message: str) -> None:
        self.items.append(Diagnostic(loc, message, "warning"))

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "warning"]

    def raise_if_errors(self) -> None:
        if self.errors:
            raise NetlistError(sorted(self.errors, key=lambda d: (d.loc.path, d.loc.line,
                                                                   d.loc.col)))
