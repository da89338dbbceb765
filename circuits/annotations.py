"""Annotation comments: ``*@ key arg ...`` lines that declare what a netlist is for.

SPICE reads them as comments (ngspice ignores them), so an annotated netlist
stays a valid deck; applications read them to find their roles *by
declaration* — which source is the input, which probes are body parts — rather
than by hard-coded names.  The lexer collects them from the lines of the top
file (a ``.subckt`` body's included), never from its ``.include`` files: a
library shared by many netlists declares no roles of the netlist including it.
They are kept on :attr:`circuits.netlist.Netlist.annotations`, so a netlist
parsed from a string has them too.

Syntax: a line starting with ``*@`` (the ``*`` in column 1), then a key and
whitespace-separated arguments; ``name=value`` arguments are kept as one word.
Continuation lines ``*@+ ...`` extend the previous annotation; one with no
annotation before it is kept under the key :data:`ORPHAN` (the application that
reads the annotations says it is an error, as SPICE sees only a comment).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .errors import SourceLoc

#: Key of a ``*@+`` line that continues no annotation.
ORPHAN = "+"


@dataclass(frozen=True)
class Annotation:
    """One ``*@ key args...`` declaration.

    Attributes
    ----------
    key : str
        Lower-case key (:data:`ORPHAN` for a ``*@+`` line with nothing before it).
    args : tuple of str
        The arguments as written.
    loc : SourceLoc
        Where the key is.
    arg_locs : tuple of SourceLoc
        Where each argument is (for located errors).
    """

    key: str
    args: tuple[str, ...]
    loc: SourceLoc
    arg_locs: tuple[SourceLoc, ...]

    def text(self) -> str:
        """The annotation as one comment line (``*@ key args...``)."""
        head = "*@+" if self.key == ORPHAN else f"*@ {self.key}"
        return " ".join((head, *self.args))


def collect(lines: Sequence[str], path: str, first_line: int = 1) -> tuple[Annotation, ...]:
    """The annotations of a file's physical lines, in order.

    Parameters
    ----------
    lines : sequence of str
        Physical lines (as the lexer splits them).
    path : str
        File name for the locations.
    first_line : int
        Number of ``lines[0]`` (1-based).
    """
    out: list[Annotation] = []
    for lineno, line in enumerate(lines, start=first_line):
        if not line.startswith("*@"):
            continue
        cont = line.startswith("*@+")
        loc = SourceLoc(path, lineno, 1, line)
        words, locs = _words(line, 3 if cont else 2, loc)
        if cont and out and out[-1].key != ORPHAN:
            if words:
                last = out[-1]
                out[-1] = Annotation(last.key, last.args + tuple(words), last.loc,
                                     last.arg_locs + tuple(locs))
        elif cont:
            out.append(Annotation(ORPHAN, tuple(words), loc, tuple(locs)))
        elif words:
            out.append(Annotation(words[0].lower(), tuple(words[1:]), locs[0], tuple(locs[1:])))
    return tuple(out)


def _words(line: str, start: int, loc: SourceLoc) -> tuple[list[str], list[SourceLoc]]:
    """Whitespace-separated words of ``line[start:]`` (``a = b`` joined to ``a=b``)."""
    words: list[str] = []
    locs: list[SourceLoc] = []
    i, n = start, len(line)
    while i < n:
        if line[i].isspace():
            i += 1
            continue
        j = i
        while j < n and not line[j].isspace():
            j += 1
        word = line[i:j]
        if words and (word.startswith("=") or words[-1].endswith("=")):
            words[-1] += word
        else:
            words.append(word)
            locs.append(loc.at_col(i + 1))
        i = j
    return words, locs
