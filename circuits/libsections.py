"""``.lib FILE SECTION``: the cards of one section of a library file, as ngspice 39 reads it.

A library file holds sections ``.lib NAME`` … ``.endl [NAME]``; ``.lib FILE SECTION``
stands for the cards of section ``SECTION`` of ``FILE``, which may themselves hold
``.lib`` references (and ``.include`` cards).  A relative ``FILE`` is looked for in the
working directory first, then in the directory of the file the card is in, as ngspice
39's ``inp_pathresolve_at`` does (checked live: ``.lib 'other.lib' s`` inside
``sub/models.lib`` reads ``./other.lib`` when there is one, else ``sub/other.lib``).
Section names are case-insensitive.

Refused as ngspice 39 refuses them ("unimplemented control card"): a section definition
``.lib NAME`` outside a file read by ``.lib FILE SECTION`` (in the netlist itself, or in a
file read by ``.include``), and ``.lib FILE`` without a section.
"""
from __future__ import annotations

import os

from .errors import DiagnosticSink
from .lexer import Card, Token, lex_text

MAX_LIB_DEPTH = 50
_FORM = "write .lib FILE SECTION"


def expand_libs(cards: tuple[Card, ...], sink: DiagnosticSink) -> tuple[list[Card], list[str]]:
    """``cards`` with each ``.lib FILE SECTION`` replaced by that section's cards.

    Returns
    -------
    cards : list of Card
    files : list of str
        The library files read (for :attr:`Netlist.files`).
    """
    if not any(c.head in (".lib", ".endl") for c in cards):
        return list(cards), []
    reader = _Reader(sink)
    out: list[Card] = []
    reader.walk(list(cards), out, [], top=True)
    return out, reader.files


class _Reader:
    def __init__(self, sink: DiagnosticSink):
        self.sink = sink
        self.files: list[str] = []
        self.cache: dict[str, dict[str, list[Card]] | None] = {}

    def walk(self, cards: list[Card], out: list[Card], stack: list[tuple[str, str]],
             top: bool = False) -> None:
        refused = False  # a refused section definition: its .endl is no news
        for card in cards:
            head = card.head
            if head == ".endl":
                if top and not refused:
                    self.sink.error(card.loc, ".endl without a library section: sections "
                                    "(.lib NAME ... .endl) belong in a library file read by "
                                    ".lib FILE SECTION")
                continue
            if head != ".lib":
                out.append(card)
                continue
            toks = card.tokens
            if len(toks) == 2:
                self.section_outside(card)
                refused = True
                continue
            if len(toks) != 3 or toks[2].kind != "word":
                where = toks[3] if len(toks) > 3 else toks[-1]
                self.sink.error(where.loc, f".lib takes a file and a section name ({_FORM})")
                continue
            self.reference(card, out, stack)

    def section_outside(self, card: Card) -> None:
        """``.lib NAME`` outside a library file: a section definition, or ``.lib FILE``."""
        tok = card.tokens[1]
        target = self.resolve(card, tok.text)
        if target is not None and os.path.isfile(target):
            sections = self.sections(target, tok) or {}
            self.sink.error(tok.loc, f"'.lib {tok.text}' names a file but no section: "
                            f"write .lib {tok.text} SECTION (its sections: "
                            f"{', '.join(sorted(sections)) or 'none'})")
            return
        self.sink.error(card.loc, f"'.lib {tok.text}' defines a library section, which only a "
                        "file read by '.lib FILE SECTION' may hold (ngspice 39: 'unimplemented "
                        f"control card'); to use a section {_FORM}")

    @staticmethod
    def resolve(card: Card, name: str) -> str | None:
        """The file a ``.lib`` card names, found as ngspice 39's ``inp_pathresolve_at``
        does: a relative name in the working directory first, then in the directory of
        the card's file."""
        if not name or "\0" in name:
            return None
        if os.path.isabs(name):
            return os.path.realpath(name)
        here = os.path.join(os.getcwd(), name)
        if os.path.isfile(here) or card.loc.path == "<string>":
            return os.path.realpath(here)
        base = os.path.dirname(os.path.abspath(card.loc.path))
        return os.path.realpath(os.path.join(base, name))

    def reference(self, card: Card, out: list[Card], stack: list[tuple[str, str]]) -> None:
        file_tok, sec_tok = card.tokens[1], card.tokens[2]
        name = file_tok.text
        target = self.resolve(card, name)
        if target is None or not os.path.isfile(target):
            self.sink.error(file_tok.loc, f"cannot read library file '{name}': no such file "
                            f"({target})")
            return
        sections = self.sections(target, file_tok)
        if sections is None:
            return
        sec = sec_tok.lower
        if sec not in sections:
            have = ", ".join(sorted(sections)) or "none"
            self.sink.error(sec_tok.loc, f"library file '{name}' has no section '{sec_tok.text}'"
                            f" (its sections: {have})")
            return
        key = (target, sec)
        if key in stack:
            chain = " -> ".join(f"{os.path.basename(f)}:{s}" for f, s in stack + [key])
            self.sink.error(sec_tok.loc, f".lib cycle: {chain}")
            return
        if len(stack) >= MAX_LIB_DEPTH:
            self.sink.error(card.loc, f".lib nested more than {MAX_LIB_DEPTH} sections deep")
            return
        self.walk(sections[sec], out, stack + [key])

    def sections(self, target: str, where: Token) -> dict[str, list[Card]] | None:
        """Section name → its cards, of the library file ``target`` (read once)."""
        if target in self.cache:
            return self.cache[target]
        # the lexer's own .include reads the file (comments, continuations, nested
        # includes, locations); an absolute quoted name needs no base directory
        shown = os.path.relpath(target) if not target.startswith(os.pardir * 3) else target
        quoted = '"' + shown.replace('"', '') + '"'
        n_items = len(self.sink.items)
        source = lex_text(f"*\n.include {quoted}\n", "<string>", self.sink)
        if len(self.sink.items) > n_items and not source.cards:
            self.cache[target] = None
            return None
        self.files.extend(f for f in source.files if f not in self.files)
        sections: dict[str, list[Card]] = {}
        current: tuple[str, Card] | None = None
        for card in source.cards:
            head, toks = card.head, card.tokens
            if head == ".lib" and len(toks) == 2:
                if current is not None:
                    self.sink.error(card.loc, f"section '{toks[1].text}' starts inside section "
                                    f"'{current[0]}': close that one with .endl first")
                    continue
                current = (toks[1].lower, card)
                if current[0] in sections:
                    self.sink.warning(card.loc, f"library section '{toks[1].text}' defined "
                                      "twice in this file; the first is used")
                    current = (current[0] + "\0dup", card)
                sections[current[0]] = []
            elif head == ".endl":
                if current is None:
                    self.sink.error(card.loc, ".endl without .lib SECTION")
                current = None
            elif current is not None:
                sections[current[0]].append(card)
        if current is not None:
            self.sink.error(current[1].loc, f"library section '{current[1].tokens[1].text}' is "
                            "not closed by .endl")
        sections = {k: v for k, v in sections.items() if "\0" not in k}
        self.cache[target] = sections
        return sections
