"""Netlist text → :class:`~circuits.netlist.Netlist`.

Pipeline: lex (lines, comments, continuations, includes) → split into top-level
cards and ``.subckt`` bodies → resolve ``.param`` (lazily, with cycle detection)
→ build elements, expanding ``X`` instances with hierarchical names → check
cross-references → raise every error at once, or return the netlist.
"""
from __future__ import annotations

import os
from typing import Callable, Mapping

from . import elements as el
from . import multiplier
from .cards import (
    CardError,
    Scope,
    build_element,
    expr_loc,
    node_mapper,
    node_name,
    plain_element,
    same,
)
from .consistency import check_fours, check_measures, check_outputs, cross_check
from .devices import DEVICE_LETTERS, build_device
from .directives import PrintSpec
from .dotcards import build_directive, print_output_tokens
from .dotcards_dc import build_dc_card, resolve_sweeps
from .errors import DiagnosticSink, SourceLoc
from .expr import ExprError
from .funcs import func_defs
from .initial import check_initial, node_values
from .lexer import Card, Source, Token, card_text, gc_paused, lex_file, lex_text, strip_comment
from .libsections import expand_libs
from .meas_current import insert_meas_sources
from .models import read_models
from .netlist import Instance, Netlist, Param, SubcktDef
from .params import ParamDef, ParamTable, param_defs
from .subckt_defs import default_defs, split_subckts

SUPPORTED_CARDS = (".param", ".subckt", ".ends", ".include", ".ac", ".tran", ".noise", ".op",
                   ".pz", ".sens", ".sp", ".dc", ".tf", ".temp", ".print", ".plot", ".options",
                   ".title", ".end", ".global", ".ic", ".nodeset", ".func", ".csparam", ".lib",
                   ".save/.probe (accepted; outputs come from .print)",
                   ".meas/.measure", ".four", ".control/.endc (skipped)")
UNSUPPORTED_LETTERS = {"a": "XSPICE code model", "o": "lossy line", "u": "RC line",
                       "y": "transmission line", "p": "coupled line", "n": "OSDI device"}
BUILT = DEVICE_LETTERS + "t"  # letters built outside el.KINDS (T: circuits.tline)
_DC_CARDS = (".dc", ".tf", ".temp")  # circuits.dotcards_dc
MAX_DEPTH = 50  # subcircuit nesting levels
MAX_INSTANCES = 100_000  # guards against exponentially expanding hierarchies


def parse_file(path: str | os.PathLike, params: Mapping[str, float] | None = None) -> Netlist:
    """Read and flatten a netlist file.

    Parameters
    ----------
    path : str or PathLike
        The netlist file.
    params : mapping, optional
        Values that replace global ``.param`` definitions of the file (e.g.
        ``{"k1": 20e3}`` for a design sweep); each name must be defined in it.

    Raises
    ------
    NetlistError
        With every error of the file (``path:line:col: message``).
    """
    with gc_paused():
        sink = DiagnosticSink()
        source = lex_file(os.fspath(path), sink)
        return _build(source, os.fspath(path), sink, params)


def parse_string(text: str, path: str = "<string>",
                 params: Mapping[str, float] | None = None) -> Netlist:
    """Parse netlist text; the first line is the title (SPICE rule).

    Parameters
    ----------
    text : str
        The netlist.
    path : str
        Name used in messages; unless ``"<string>"``, ``.include`` and
        ``PWL file=`` names are resolved relative to its directory (else to
        the working directory).
    params : mapping, optional
        Replacement values of global ``.param`` definitions (see :func:`parse_file`).

    Raises
    ------
    NetlistError
        With every error of the text (``path:line:col: message``).
    """
    with gc_paused():
        sink = DiagnosticSink()
        return _build(lex_text(text, path, sink), path, sink, params)


# --------------------------------------------------------------------------- building
class _Builder:
    def __init__(self, subckts: dict[str, SubcktDef], sink: DiagnosticSink, base_dir: str):
        self.subckts = subckts
        self.sink = sink
        self.base_dir = base_dir
        self.elements: list[el.Element] = []
        self.instances: list[Instance] = []
        self.directives: list = []
        self.instance_locs: dict[str, SourceLoc] = {}
        self.too_many = False
        self.globals: set[str] = set()  # .global net names
        self.output_locs: dict[int, list[SourceLoc]] = {}  # id(PrintSpec) -> each output's
        self.tokens: dict[str, list[Token]] = {}  # element key -> its card (F H K)
        self.global_table: ParamTable | None = None
        self.mult: float | None = None  # m= of the top-level X being expanded
        self.initial: dict[str, dict] = {".ic": {}, ".nodeset": {}}  # node -> (V, loc)
        self.scopes: dict[int, tuple[ParamTable, Scope]] = {}  # id(table) -> its Scope
        self.dirs: dict[str, str] = {}  # a card's file -> the directory of its PWL files
        self.mappers: dict[int, tuple] = {}  # id(node map) -> (it, its map of node tokens)
        self.models: list[dict] = []  # circuits.models of each open scope, innermost last

    def card(self, card: Card, path: str, nodes: Callable[[str], str],
             rename: Callable[[str], str], table: ParamTable, stack: tuple[str, ...]) -> None:
        head = card.head
        if card.words is not None and self.mult is None:  # R1 a b 10: no tokens made
            e = plain_element(card.words, card.loc, nodes, rename, path)
            if e is not None:
                self.elements.append(e)
                return
        toks = list(card.tokens)
        if toks[0].kind != "word":
            self.sink.error(card.loc, f"expected an element name or a dot card at the start "
                            f"of the line, got '{card_text(toks[:1])}'")
            return
        letter = head[0]
        kept = self.scopes.get(id(table))
        if kept is None or kept[0] is not table:  # one Scope per parameter table
            kept = self.scopes[id(table)] = (table, Scope(table.lookup, self.sink, table.funcs))
        scope = kept[1]
        if head.startswith("."):
            self._dot(card, path, scope, nodes)
            return
        if letter == "x":
            self._instance(toks, path, nodes, table, stack)
            return
        if letter in UNSUPPORTED_LETTERS or (letter not in el.KINDS and letter not in BUILT + "b"):
            kind = UNSUPPORTED_LETTERS.get(letter, "unknown element")
            self.sink.error(card.loc, f"unsupported element '{toks[0].text}' ({kind}); this "
                            "simulator supports R L C V I E F G H B K T D S W and X")
            return
        mapper = self.mappers.get(id(nodes))
        if mapper is None or mapper[0] is not nodes:  # one per node map, not one per card
            mapper = self.mappers[id(nodes)] = (nodes, node_mapper(nodes, self.sink))
        map_nodes = mapper[1]
        name = rename(toks[0].text)
        loc = card.loc
        base = self.dirs.get(loc.path)
        if base is None:  # PWL file= names are relative to the card's own file
            base = self.dirs[loc.path] = (os.path.dirname(loc.path) if loc.path != "<string>"
                                          else self.base_dir)
        e = (build_device(toks, name, map_nodes, scope, loc, path, rename, self.models, self.mult)
             if letter in DEVICE_LETTERS else  # D S W, and Q J M Z refused: circuits.devices
             build_element(toks, name, map_nodes, scope, loc, path, rename, base, self.mult))
        if e is not None:
            self.elements.append(e)
            if letter in "fhkw":
                self.tokens.setdefault(e.key, toks)

    def _dot(self, card: Card, path: str, scope: Scope,
             nodes: Callable[[str], str] = lambda n: n) -> None:
        head = card.head
        if head in (".ac", ".tran", ".noise", ".op", ".pz", ".sens", ".sp", ".print", ".plot",
                    ".options", ".option", ".opt") + _DC_CARDS:
            if path:
                self.sink.error(card.loc, f"{head} inside a .subckt is not supported")
                return
            build = build_dc_card if head in _DC_CARDS else build_directive
            spec = build(list(card.tokens), scope)
            if spec is not None:
                self.directives.append((head, spec))
                if isinstance(spec, PrintSpec):
                    self.output_locs[id(spec)] = [
                        t.loc for t in print_output_tokens(list(card.tokens), scope)]
        elif head in (".param", ".func", ".csparam", ".model"):
            if path and head == ".csparam":
                self.sink.error(card.loc, f"{head} inside a .subckt is not supported: move it "
                                "to the top level of the file")
            return  # handled with the scope's parameter table (_build; .model: read_models)
        elif head in (".ic", ".nodeset"):
            try:  # in a .subckt: per instance, its local names mapped (ngspice 39, live)
                self.initial[head].update({nodes(n): (v, loc) for n, v, loc in
                                           node_values(list(card.tokens), scope)
                                           if nodes(n) != el.GROUND})
            except CardError:
                return
        elif head == ".save":
            # ngspice's choice of vectors to keep: outputs here are the .print cards, and
            # ngspice decks written by convert carry their own '.save all'
            return
        elif head == ".probe":
            # ngspice 39 accepts .probe (a request to save vectors) without effect on the run
            self.sink.warning(card.loc, ".probe is accepted and ignored: outputs come from "
                              ".print/.plot (every unknown with --format raw)")
        elif head == ".global":
            if path:
                self.sink.error(card.loc, ".global inside a .subckt is not supported")
        elif head in (".meas", ".measure", ".four", ".fourier"):
            if path:
                self.sink.error(card.loc, f"{head} inside a .subckt is not supported")
                return
            from .dotcards_meas import build_measure_card
            spec = build_measure_card(list(card.tokens), scope,
                                      frozenset(self.global_table.defs))
            if spec is not None:
                self.directives.append((".meas" if head.startswith(".meas") else ".four", spec))
        elif head == ".endc":
            self.sink.error(card.loc, ".endc without .control")
        else:
            self.sink.error(card.loc, f"unsupported card '{card.tokens[0].text}' "
                            f"(supported: {', '.join(SUPPORTED_CARDS)})")

    def _resolve(self, name: str, stack: tuple[str, ...]) -> str:
        """The definition an instance inside ``stack[-1]`` means by ``name``: one nested in
        the enclosing definition (or in its parents, innermost first), else the global one."""
        scope = stack[-1] if stack else ""
        while scope:
            if f"{scope}/{name}" in self.subckts:
                return f"{scope}/{name}"
            scope = scope.rpartition("/")[0]
        return name

    def _instance(self, toks: list[Token], path: str, nodes: Callable[[str], str],
                  parent: ParamTable, stack: tuple[str, ...]) -> None:
        scope = Scope(parent.lookup, self.sink, parent.funcs)
        rest = [t for t in toks[1:] if t.lower != "params:"]
        k = next((i for i in range(len(rest) - 1) if rest[i + 1].text == "="), len(rest))
        if k < 1:
            self.sink.error(toks[0].loc, f"{toks[0].text}: expected X<name> nodes... subckt [k=v ...]")
            return
        sub_tok = rest[k - 1]
        sub_name = self._resolve(sub_tok.lower, stack)
        local = toks[0].text
        inst_path = f"{path}.{local.lower()}" if path else local.lower()
        if sub_name not in self.subckts:
            known = ", ".join(sorted(n for n in self.subckts if "/" not in n)) or "none defined"
            self.sink.error(sub_tok.loc, f"unknown subcircuit '{sub_tok.text}' (known: {known})")
            return
        sub = self.subckts[sub_name]
        if sub_name in stack:
            self.sink.error(toks[0].loc, f"recursive subcircuit: {' -> '.join(stack + (sub_name,))}")
            return
        if len(stack) >= MAX_DEPTH:
            self.sink.error(toks[0].loc, f"subcircuits nested more than {MAX_DEPTH} levels deep")
            return
        if len(self.instances) >= MAX_INSTANCES:
            if not self.too_many:  # say it once, not for every skipped instance
                self.sink.error(toks[0].loc, f"more than {MAX_INSTANCES} subcircuit instances: "
                                "the hierarchy expands to too many elements")
                self.too_many = True
            return
        if inst_path in self.instance_locs:
            first = self.instance_locs[inst_path]
            self.sink.error(toks[0].loc, f"duplicate instance name '{local}' (first defined at "
                            f"{first.relative_to(toks[0].loc)})")
            return
        self.instance_locs[inst_path] = toks[0].loc
        try:
            actual = [nodes(node_name(t, self.sink)) for t in rest[:k - 1]]
        except CardError:
            return
        if len(actual) != len(sub.ports):
            self.sink.error(toks[0].loc, f"{local}: subcircuit '{sub.name}' has {len(sub.ports)} "
                            f"port(s) ({' '.join(sub.ports)}), got {len(actual)} node(s)")
            return
        # parameters: declared defaults, overridden by the instance, evaluated in the parent
        given: dict[str, float] = {}
        inst_m, m_tok = 1.0, None
        given_text: list[tuple[str, str]] = []
        # an instance may set the body's .params too (ngspice 39: inp_add_params_to_subckt)
        body_defs = param_defs([c for c in sub.body if c.head == ".param"], self.sink)
        declared = {n for n, _ in sub.default_text} | set(body_defs)
        try:
            j = k
            while j < len(rest):
                if j + 2 >= len(rest) + 0 or rest[j + 1].text != "=":
                    scope.fail(rest[j].loc, f"expected name=value, got '{rest[j].text}'")
                pname = rest[j].lower
                if pname == "m" and "m" not in declared:  # the multiplier (circuits.multiplier)
                    inst_m = multiplier.value_of(rest[j + 2], scope, local)
                    m_tok = rest[j]
                    j += 3
                    continue
                if pname not in declared:  # ngspice 39 (live): fatal ("Mismatch: 0 formal but
                    # N actual params") if none is declared, else the name is ignored
                    msg = (f"subcircuit '{sub.name}' has no parameter '{pname}' (declared: "
                           f"{', '.join(sorted(declared)) or 'none'})")
                    if not declared:
                        scope.fail(rest[j].loc, f"{msg}: remove it or declare it on .subckt")
                    self.sink.warning(rest[j].loc, f"{msg}; ignored, as in ngspice 39")
                    j += 3
                    continue
                given[pname] = scope.value(rest[j + 2], f"parameter '{pname}'")[0]
                given_text.append((pname, rest[j + 2].text))
                j += 3
        except CardError:
            return
        # Defaults are evaluated where the subcircuit is defined (global scope);
        # re-read from the .subckt card for their columns (its errors were
        # reported when the definition was read).
        declared_defs = default_defs(sub.defaults[0][1], DiagnosticSink()) if sub.defaults else {}
        defaults_table = ParamTable(
            {n: declared_defs.get(n, ParamDef(t, sub.loc)) for n, t in sub.default_text
             if n not in given}, self.global_table.lookup, self.sink, given)
        table = ParamTable({n: d for n, d in body_defs.items() if n not in given},
                           defaults_table.lookup, self.sink)
        defaults_table.funcs = table.funcs = parent.funcs
        local_funcs = [c for c in sub.body if c.head == ".func"]
        if local_funcs:  # a .func of the body is local to it and shadows outer ones
            table.funcs = {**parent.funcs, **func_defs(local_funcs, self.sink, expr_loc)}
        try:
            params = tuple((n, defaults_table.lookup(n)) for n, _ in sub.default_text)
        except ExprError as exc:
            self.sink.error(toks[0].loc, f"{local}: {exc}")
            return
        table.resolve_all()
        # a port listed twice is the node its first listing connects (ngspice 39, checked
        # live): the node at the second listing is not connected to the subcircuit
        port_map = dict(reversed(list(zip(sub.ports, actual))))

        def sub_nodes(n: str) -> str:
            if n == el.GROUND or (n in self.globals and n not in port_map):
                return n  # ground, or a .global net shared by every subcircuit
            return port_map.get(n, f"{inst_path}.{n}")

        def sub_rename(n: str) -> str:
            return f"{n[0].lower()}.{inst_path}.{n.lower()}"

        self.instances.append(Instance(inst_path, sub.name, tuple(actual), params, path, local,
                                       tuple(given_text), toks[0].loc, inst_m))
        outer = self.mult
        if outer is not None and m_tok is not None and inst_m != outer:
            self.sink.warning(m_tok.loc, f"m={inst_m:g} on {local} inside a subcircuit is "
                              f"replaced by the instance's multiplier m={outer:g}, as "
                              "ngspice 39 does; put m= on the top-level X card")
        self.mult = multiplier.inherit(outer, inst_m, sub_name, self.m_enabled)
        self.models.append(read_models(sub.body, Scope(table.lookup, self.sink, table.funcs)))
        try:
            for card in sub.body:
                self.card(card, inst_path, sub_nodes, sub_rename, table, stack + (sub_name,))
        finally:
            self.mult = outer
            self.models.pop()


def _build(source: Source, path: str, sink: DiagnosticSink,
           overrides: Mapping[str, float] | None = None) -> Netlist:
    cards, lib_files = expand_libs(source.cards, sink)
    top, subckts = split_subckts(tuple(insert_meas_sources(cards)), sink)  # circuits.meas_current
    title = source.title
    for card in top:
        if card.head == ".title":  # the rest of the line, spelled as written
            kw = card.tokens[0]
            title = strip_comment(kw.loc.text)[kw.loc.col - 1 + len(kw.text):].strip()
    top = [c for c in top if c.head != ".title"]
    defs = param_defs([c for c in top if c.head == ".param"], sink)
    fixed = {}
    for name, value in (overrides or {}).items():
        key = name.lower()
        if key not in defs:
            known = ", ".join(sorted(defs)) or "none"
            sink.error(source.title_loc, f"parameter override '{name}' is not a .param of this "
                       f"netlist (defined: {known})")
        elif not isinstance(value, (int, float)) or value != value or abs(value) == float("inf"):
            sink.error(source.title_loc, f"parameter override '{name}' must be a finite number, "
                       f"got {value!r}")
        else:
            fixed[key] = float(value)
    table = ParamTable(defs, None, sink, fixed)
    table.funcs = func_defs([c for c in top if c.head == ".func"], sink, expr_loc)
    table.resolve_all()
    # .csparam: ngspice 39 evaluates it (an undefined name is fatal) for its control
    # language only; a netlist expression cannot read it (checked live)
    cs = ParamTable(param_defs([c for c in top if c.head == ".csparam"], sink,
                               what=".csparam"), table.lookup, sink)
    cs.funcs = table.funcs
    cs.resolve_all()
    base = os.path.dirname(os.path.abspath(path)) if path != "<string>" else os.getcwd()
    b = _Builder(subckts, sink, base)
    b.global_table, b.m_enabled = table, multiplier.enabled(top, subckts)
    # .global nets are known before any instance is expanded, wherever the card stands
    for card in top:
        if card.head == ".global":
            b.globals.update(t.lower for t in card.tokens[1:] if t.kind == "word")
    b.models.append(read_models(top, Scope(table.lookup, sink, table.funcs)))
    for card in top:
        b.card(card, "", same, same, table, ())
    elements = cross_check(b.elements, sink, b.tokens)
    analyses = tuple(s for h, s in b.directives
                     if h in (".ac", ".tran", ".noise", ".op", ".pz", ".sens", ".sp", ".dc", ".tf"))
    analyses = resolve_sweeps(analyses, elements, set(table.values), sink)
    prints = tuple(s for h, s in b.directives if h in (".print", ".plot"))
    # .temp after every .options temp=: it wins wherever it stands (ngspice 39, live)
    options = tuple(kv for h, s in b.directives if h.startswith(".opt") or h == ".temp"
                    for kv in s if h != ".temp") + tuple(
                        kv for h, s in b.directives if h == ".temp" for kv in s)
    prints = check_outputs(elements, analyses, prints, sink, b.output_locs)
    measures = tuple(s for h, s in b.directives if h == ".meas")
    measures = check_measures(elements, measures, frozenset(table.defs), sink)
    initial = check_initial(b.initial, elements, sink)
    if any(p.quantity == "expr" for s in prints for p in s.outputs):
        from .outexpr import name_par_outputs
        prints = name_par_outputs(prints)
    if not elements and not sink.errors and not subckts:
        sink.warning(source.title_loc, "the netlist has no elements")
    # a subcircuit's definition is re-evaluated for each instance: say each thing once
    sink.items[:] = dict.fromkeys(sink.items)
    sink.raise_if_errors()
    # a parameter that is not real (table.not_real) is nan, as in ngspice 39
    params = tuple(Param(n, table.values.get(n, float("nan")), repr(fixed[n]) if n in fixed
                         else table.expanded.get(n, d.text), d.loc)
                   for n, d in table.defs.items())
    fours = check_fours(elements, tuple(s for h, s in b.directives if h == ".four"), sink)
    return Netlist(title=title, elements=tuple(elements), instances=tuple(b.instances),
                   subckts=tuple(subckts.values()), params=params, analyses=analyses,
                   prints=prints, options=options, warnings=tuple(sink.warnings),
                   measures=measures, fours=fours,
                   files=source.files + tuple(lib_files), path=path, annotations=source.annotations,
                   ic=initial[".ic"], nodeset=initial[".nodeset"])
