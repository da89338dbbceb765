"""Netlist text → logical cards of located tokens.

Handles the SPICE line rules: the first line of the top file is the title;
``*`` comment lines; ``;`` and ``$ `` inline comments; ``+`` continuation lines;
``.include`` (relative to the including file, cycle-safe); ``.control … .endc``
blocks (skipped with a warning); ``.end`` is read as a comment, as ngspice 39 does.  The top
file's ``*@`` annotation comments are collected (:mod:`circuits.annotations`).
"""
from __future__ import annotations

import gc
import os
import re
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from itertools import count, repeat
from typing import NamedTuple

from .annotations import Annotation, collect
from .errors import DiagnosticSink, SourceLoc
from .units import is_number

PUNCT = "(),="
MAX_INCLUDE_DEPTH = 50


class Token(NamedTuple):
    """A word, ``{expr}``/``'expr'`` (kind ``expr``), ``"string"`` or punctuation.

    ``Token(text, kind, loc)``.  An immutable tuple rather than a frozen dataclass, and
    its :attr:`loc` made on first use from the line's location and the column: a
    netlist has ~4 tokens a card and building two dataclasses for each was half of
    the parser's time; locations are needed only for messages.
    """

    text: str
    kind: str  # "word" | "expr" | "string" | "punct"
    where: SourceLoc  # the token's location, or (col > 0) its line's
    col: int = 0  # 1-based column on the line ``where`` (0: ``where`` is the location;
    # -k: the k-th blank-separated word of that line, its column found when asked)

    @property
    def loc(self) -> SourceLoc:
        col = self.col
        if col < 0:  # the (-col)-th word of a line of words only (see _words)
            col = _word_column(self.where.text, -col)
        return self.where.at_col(col) if col else self.where

    @property
    def lower(self) -> str:
        return self.text.lower()


class Card:
    """One logical line (after joining continuations); ``head`` is its first token in
    lower case (``r1``, ``.tran``).

    A line of blank-separated words only (``R12 n11 n12 10``, most of a large netlist)
    keeps its :attr:`words` and its line's location :attr:`where`, and makes its tokens
    the first time they are asked for: the parser builds a plain element from the words
    (:func:`circuits.cards.plain_element`), and two token tuples a word were a third of
    the lexer's and parser's time.  Other cards have ``words`` None.  Immutable.
    """

    __slots__ = ("_tokens", "head", "words", "where")

    def __init__(self, tokens: tuple[Token, ...], _set=object.__setattr__):
        _set(self, "_tokens", tokens)
        _set(self, "head", tokens[0].text.lower())
        _set(self, "words", None)
        _set(self, "where", None)

    @classmethod
    def of_words(cls, words: list[str], where: SourceLoc, _set=object.__setattr__) -> "Card":
        """The card of a line of words only (``where``: the line, column 1)."""
        card = object.__new__(cls)
        _set(card, "_tokens", None)
        _set(card, "head", words[0].lower())
        _set(card, "words", words)
        _set(card, "where", where)
        return card

    @property
    def tokens(self) -> tuple[Token, ...]:
        tokens = self._tokens
        if tokens is None:
            tokens = tuple(_word_tokens(self.words, self.where))
            object.__setattr__(self, "_tokens", tokens)
        return tokens

    @property
    def loc(self) -> SourceLoc:
        if self._tokens is None and self.where.text[:1] == self.words[0][0]:
            return self.where  # the name at column 1: the line's own location
        return self.tokens[0].loc

    def __setattr__(self, name, value):
        raise AttributeError(f"a Card is immutable (cannot set {name!r})")

    def __reduce__(self):
        # pickled and copied by its tokens (a netlist's .subckt bodies go to Dask workers)
        return Card, (self.tokens,)

    def __eq__(self, other) -> bool:
        return isinstance(other, Card) and self.tokens == other.tokens

    def __hash__(self) -> int:
        return hash(self.tokens)

    def __repr__(self) -> str:
        return f"Card(tokens={self.tokens!r})"


def _word_tokens(words: list[str], loc: SourceLoc) -> list[Token]:
    """The tokens of a line of words only: each word's column found when asked (see
    :attr:`Token.col`), the name's (asked of every card) 1 when the line starts with it."""
    tokens = list(map(_make_token, zip(words, repeat("word"), repeat(loc), count(-1, -1))))
    if loc.text[:1] == words[0][0]:
        tokens[0] = _make_token((words[0], "word", loc, 1))
    return tokens


@dataclass(frozen=True)
class Source:
    """The lexed content of a netlist file and the files it included."""

    title: str
    title_loc: SourceLoc
    cards: tuple[Card, ...]
    files: tuple[str, ...]
    annotations: tuple[Annotation, ...] = ()  # ``*@`` comments of the top file


_COMMENT = re.compile(r";|(?:(?<=\s)|^)\$(?=\s|$)")


_PLAIN = re.compile(r"[^;$'\"{}]*\Z")  # nothing that can start a comment, brace or quote
_WORD_OR_PUNCT = re.compile(r"([^\s(),=]+)|[(),=]")
_KIND = {1: "word", None: "punct"}  # by the match's lastindex
_new_token = tuple.__new__  # Token's fields as a tuple, without NamedTuple's __new__ wrapper


def strip_comment(line: str) -> str:
    """Remove a ``;`` or `` $ `` inline comment (outside braces and quotes)."""
    if _PLAIN.match(line):
        return line
    depth, quote = 0, None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
            continue
        if ch in "'\"":
            quote = ch
        elif ch == "{":
            depth += 1
        elif ch == "}":
            depth = max(0, depth - 1)
        elif depth == 0 and _COMMENT.match(line, i) and (ch == ";" or ch == "$"):
            return line[:i]
    return line


_WORDS_ONLY = re.compile(r"[^;$'\"{}(),=]*\Z")  # no comment, brace, quote or punctuation
_SPACE = re.compile(r"\s*")
_WORD = re.compile(r"\S+\s*")
_make_token = partial(tuple.__new__, Token)
#: a line of words only that is not a comment, continuation or dot card, nor has bytes
#: a card refuses: what _lex_lines would tokenize with the words-only branch as it is
_COMMON_CARD = re.compile("\\s*[^\\s*%+.;$'\"{}(),=\ufffd\0][^;$'\"{}(),=\ufffd\0]*\\Z")


def _word_column(text: str, k: int) -> int:
    """1-based column of the k-th blank-separated word of ``text`` (as ``str.split``)."""
    if k == 1:  # a card's name, asked for every card (its location)
        return len(text) - len(text.lstrip()) + 1
    i = _SPACE.match(text).end()
    for _ in range(k - 1):
        i = _WORD.match(text, i).end()
    return i + 1


def tokenize_line(line: str, loc: SourceLoc, sink: DiagnosticSink,
                  start: int = 0) -> list[Token]:
    """Split one physical line (comment already stripped) into tokens."""
    if not start and _WORDS_ONLY.match(line):
        # words only (`R12 n11 n12 10`, the common card): str.split, and each token's
        # column counted from the line only when a message asks for it (a third of
        # the time of the regex below; `\s` and str.split agree on what a blank is)
        return list(map(_make_token, zip(line.split(), repeat("word"), repeat(loc.at_col(1)),
                                         count(-1, -1))))
    if _PLAIN.match(line, start):
        # no braces or quotes: words and punctuation only (the common line, C-speed)
        line_loc = loc if loc.col == 1 else loc.at_col(1)
        return [_new_token(Token, (m[0], _KIND[m.lastindex], line_loc, m.start() + 1))
                for m in _WORD_OR_PUNCT.finditer(line, start)]
    tokens: list[Token] = []
    i, n = start, len(line)
    line_loc = loc if loc.col == 1 else loc.at_col(1)
    while i < n:
        ch = line[i]
        if ch.isspace():
            i += 1
            continue
        if ch == "{":
            depth, j = 0, i
            while j < n:
                if line[j] == "{":
                    depth += 1
                elif line[j] == "}":
                    depth -= 1
                    if depth == 0:
                        break
                j += 1
            if j >= n:
                sink.error(line_loc.at_col(i + 1), "unbalanced '{': expression is not closed on this line")
                return tokens
            tokens.append(Token(line[i + 1:j].strip(), "expr", line_loc, i + 1))
            i = j + 1
        elif ch in "'\"":
            j = line.find(ch, i + 1)
            if j < 0:
                sink.error(line_loc.at_col(i + 1), f"unterminated {ch}quote{ch}")
                return tokens
            tokens.append(Token(line[i + 1:j], "expr" if ch == "'" else "string", line_loc, i + 1))
            i = j + 1
        elif ch in PUNCT:
            tokens.append(Token(ch, "punct", line_loc, i + 1))
            i += 1
        elif ch == "}":
            sink.error(line_loc.at_col(i + 1), "unbalanced '}'")
            i += 1
        else:
            j = i
            while j < n and not line[j].isspace() and line[j] not in PUNCT + "{}'\"":
                j += 1
            tokens.append(Token(line[i:j], "word", line_loc, i + 1))
            i = j
    return tokens


# Fields of each element letter (after the name) and the index of its value.
_VALUE_AT = {"r": 2, "l": 2, "c": 2, "k": 2, "e": 4, "g": 4, "f": 3, "h": 3}
_SOURCE_WORDS = ("dc", "ac", "sin", "exp", "pulse", "pwl", "trnoise")


def looks_like_card(line: str) -> bool:
    """Heuristic: would ``line`` parse as a dot card or an element?

    Used to warn when a netlist's first line - always the title in SPICE - was
    probably meant as a card.  Ordinary titles ("RC low-pass filter",
    "Inerter seat model") must not trigger it, so an element needs its value
    field in the right place.
    """
    words = line.split()
    if not words:
        return False
    head = words[0].lower()
    if head.startswith("."):
        return re.fullmatch(r"\.[a-z]+", head) is not None
    letter, rest = head[0], words[1:]
    keyed = any("=" in w for w in rest)
    if letter in _VALUE_AT:
        k = _VALUE_AT[letter]
        return len(rest) > k and _is_value(rest[k]) and (len(rest) == k + 1 or keyed)
    if letter in "vi":
        return len(rest) >= 3 and (_is_value(rest[2])
                                   or rest[2].lower().split("(")[0] in _SOURCE_WORDS)
    if letter == "x":
        return len(rest) >= 2 and (keyed or re.fullmatch(r"x\w*[0-9]\w*", head) is not None)
    return False


def _is_value(word: str) -> bool:
    return word[0] in "{'" or is_number(word)


def split_lines(text: str) -> list[str]:
    """Physical lines as an editor counts them (``\\n``, ``\\r\\n`` or ``\\r``).

    ``str.splitlines`` also breaks at form feeds, ``\\x1c``-``\\x1e``, ``\\x85``
    and the Unicode separators, which would shift every later line number.
    """
    lines = re.split(r"\r\n|\r|\n", text)
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def _read(path: str) -> tuple[str | None, str]:
    """File text, or ``None`` and the reason it cannot be read."""
    from .fileio import read_input

    try:
        return read_input(path), ""
    except OSError as exc:
        return None, exc.strerror or str(exc)
    except ValueError as exc:  # e.g. an embedded NUL in the name
        return None, str(exc)


def lex_file(path: str, sink: DiagnosticSink) -> Source:
    """Lex a netlist file (the first line is its title)."""
    text, why = _read(path)
    if text is None:
        sink.error(SourceLoc(path, 0, 1), f"cannot read netlist: {why}")
        return Source("", SourceLoc(path, 0, 1), (), (path,))
    return lex_text(text, path, sink)


def lex_text(text: str, path: str, sink: DiagnosticSink) -> Source:
    """Lex netlist text whose first line is the title; ``path`` names it in messages."""
    lines = split_lines(text)
    title = lines[0] if lines else ""
    title_loc = SourceLoc(path, 1, 1, title)
    if looks_like_card(title):
        sink.warning(title_loc, "the first line of a SPICE netlist is its title and is not "
                     "parsed; this one looks like a card or an element - add a title line "
                     "above it if it was meant to be read")
    base = os.path.dirname(os.path.abspath(path)) if path != "<string>" else os.getcwd()
    stack = [os.path.realpath(path)] if path != "<string>" else []
    files: list[str] = [path] if path != "<string>" else []
    cards = _lex_lines(lines[1:], path, 2, base, stack, files, sink)
    # annotations: every line of the top file, its title line and .subckt bodies included
    return Source(title, title_loc, tuple(cards), tuple(files), collect(lines, path))


def _lex_lines(lines: list[str], path: str, first_line: int, base: str, stack: list[str],
               files: list[str], sink: DiagnosticSink) -> list[Card]:
    cards: list[list[Token] | Card] = []  # tokens of a card still open to a + line
    broken: set[int] = set()  # cards with a lexical error, dropped to avoid follow-on errors
    in_control: SourceLoc | None = None
    for offset, raw in enumerate(lines):
        lineno = first_line + offset
        loc = SourceLoc(path, lineno, 1, raw)
        if in_control is None and _COMMON_CARD.match(raw):
            # an element card of words only (`R12 n11 n12 10`): none of the checks below
            # can apply, and tokenize_line would take its words-only branch
            cards.append(Card.of_words(raw.split(), loc))
            continue
        stripped = raw.strip()
        low = stripped.lower() if in_control is not None or stripped[:1] == "." else ""
        if in_control is not None:
            if low.startswith(".endc"):
                in_control = None
            continue
        if not stripped or stripped.startswith("*"):
            continue
        if stripped.startswith("%"):  # ngspice 39 reads it as a comment, with a warning
            sink.warning(loc, "a line starting with '%' is taken as a comment (as ngspice); "
                         "write '*' for comments")
            continue
        if low.startswith(".control"):
            in_control = loc
            sink.warning(loc, ".control ... .endc block skipped (ngspice scripting is not "
                         "interpreted; use analysis cards)")
            continue
        body = strip_comment(raw)
        if not body.strip():
            continue
        if "\ufffd" in body:  # bytes that are not UTF-8 (decoded as U+FFFD): ngspice refuses them
            sink.error(loc.at_col(body.index("\ufffd") + 1), "bytes that are not UTF-8 text in a "
                       "card: names would merge (every such byte reads the same); save the file "
                       "as UTF-8")
            continue
        if "\0" in body:  # C-string names in ngspice end at a NUL: 'a<NUL>b' is not one name
            sink.error(loc.at_col(body.index("\0") + 1), "a NUL byte (\\0) in a card: SPICE "
                       "reads a name only up to it, so names would merge or split; remove it")
            continue
        if body.lstrip().startswith("+"):
            start = body.index("+") + 1
            if not cards:
                sink.error(loc.at_col(start), "continuation line '+' with nothing to continue")
                continue
            n_items = len(sink.items)
            if type(cards[-1]) is Card:  # a line of words, continued: its tokens now
                cards[-1] = list(cards[-1].tokens)
            cards[-1].extend(tokenize_line(body, loc, sink, start))
            if len(sink.items) > n_items:
                broken.add(len(cards) - 1)
            continue
        n_items = len(sink.items)
        tokens = tokenize_line(body, loc, sink)
        if not tokens:
            continue
        if len(sink.items) > n_items:
            broken.add(len(cards))
        head = tokens[0].lower
        if head == ".end":
            # ngspice 39 reads on past .end (inpcom.c makes the true .end a comment and
            # appends one at the end of the deck): cards after it are part of the circuit
            continue
        if head in (".include", ".inc"):
            cards.extend(_include(tokens, base, stack, files, sink))
            continue
        cards.append(tokens)
    if in_control is not None:  # ngspice 39 warns "Missing .endc" and runs the circuit
        sink.warning(in_control, ".control block is not closed by .endc: the rest of the "
                     "file is skipped with it")
    # structure cards are kept even when broken, so that one bad character does
    # not turn a whole .subckt body into top-level cards
    return [t if type(t) is Card else Card(tuple(t)) for k, t in enumerate(cards)
            if t and (k not in broken or t[0].lower in (".subckt", ".ends"))]


def _include(tokens: list[Token], base: str, stack: list[str], files: list[str],
             sink: DiagnosticSink) -> list[Card]:
    card = tokens[0]
    if len(tokens) != 2 or tokens[1].kind not in ("word", "string", "expr"):
        # point at what is wrong: the missing name, or the first extra token
        where = (card.loc.at_col(card.loc.col + len(card.text)) if len(tokens) == 1
                 else tokens[1 if tokens[1].kind == "punct" else 2].loc)
        sink.error(where, ".include takes exactly one file name (quote a name with spaces)")
        return []
    name = tokens[1].text
    if not name or "\0" in name:
        sink.error(tokens[1].loc, f".include: {name!r} is not a file name")
        return []
    target = name if os.path.isabs(name) else os.path.join(base, name)
    real = os.path.realpath(target)
    if real in stack:
        chain = " -> ".join(os.path.basename(p) for p in stack + [real])
        sink.error(tokens[1].loc, f"include cycle: {chain}")
        return []
    if len(stack) >= MAX_INCLUDE_DEPTH:
        sink.error(tokens[1].loc, f".include nested more than {MAX_INCLUDE_DEPTH} files deep")
        return []
    text, why = _read(target)
    if text is None:
        sink.error(tokens[1].loc, f"cannot include '{name}': {why} ({target})")
        return []
    lines = split_lines(text)
    shown = os.path.relpath(target) if not os.path.isabs(name) else target
    files.append(shown)
    stack.append(real)
    try:
        return _lex_lines(lines, shown, 1, os.path.dirname(real), stack, files, sink)
    finally:
        stack.pop()


def card_text(tokens: tuple[Token, ...] | list[Token]) -> str:
    """Re-spell tokens as canonical netlist text (expressions in braces)."""
    out: list[str] = []
    for tok in tokens:
        if tok.kind == "expr":
            piece = "{" + tok.text + "}"
        elif tok.kind == "string":
            piece = '"' + tok.text + '"'
        else:
            piece = tok.text
        if out and (tok.text in ",)=" and tok.kind == "punct" or out[-1].endswith(("(", "="))):
            out[-1] += piece
        elif out and tok.text == "(" and tok.kind == "punct":
            out[-1] += piece
        else:
            out.append(piece)
    return " ".join(out)


@contextmanager
def gc_paused():
    """Lex and parse with the cyclic garbage collector paused: a netlist is millions of small
    objects that all stay alive, and every full collection walked them again (100 000
    cards took 5.4 s with it, 3.4 s without); the parser makes no reference cycles."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
