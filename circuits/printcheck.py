"""``.print`` outputs ngspice 39 cannot read: the card is ignored with a warning.

ngspice 39 never stops a run for a ``.print`` card (checked live): an output it cannot read
(a Xyce wildcard ``i(*)``/``p(*)``, a hierarchical ``V(x1:n1)``, ``file=…``, a bare name,
``i()`` of an element without a branch current, a node the circuit does not have, an
expression naming an unknown vector...) is reported at parse time as "can't parse '…':
ignored", and when the line is printed the whole line fails ("vector … is not available",
"no such function", "PPerror: syntax error") so that nothing of it is printed; an unknown
analysis type prints "Error: .print: no … analysis found." and the run goes on.  The rawfile
(``-r``) holds every vector whatever ``.print`` says.  Here the same card is ignored as a
whole with a located warning that gives the reason, and the analyses run.
"""
from __future__ import annotations

from .errors import Diagnostic, DiagnosticSink, SourceLoc

#: What every such warning says about ngspice's own behaviour.
NGSPICE_IGNORES = ("ngspice 39 cannot read it (\"can't parse ...: ignored\") and prints "
                   "nothing of this line, so the card is ignored (write v(node), v(a,b), "
                   "i(Vname) or an expression of those)")


#: The phrase that marks an ``@dev[param]`` output: ngspice 39 reads it, this simulator not.
DEVICE_PARAMETER = "is a device parameter"


def device_parameter(text: str) -> str:
    """Why an ``@dev[param]`` output (``@r1[i]``, ``@c1[p]``) is not read here."""
    return (f"'{text}' {DEVICE_PARAMETER}, not an output of this simulator (read a current "
            "through a 0 V source, i(Vx))")


def ignore_card(sink: DiagnosticSink, mark: int, card: str) -> None:
    """Turn the errors reported after ``sink.items[mark]`` into one warning per error,
    saying that the ``.print`` card ``card`` (``.print``, ``.plot``) is ignored."""
    new = sink.items[mark:]
    del sink.items[mark:]
    for d in new:
        if d.severity == "error":
            text = d.message.removeprefix(".print: ")
            head = "" if text.startswith(".print") else f"{card}: "
            why = ("ngspice 39 prints it; the card is ignored" if DEVICE_PARAMETER in text
                   else NGSPICE_IGNORES)
            d = Diagnostic(d.loc, f"{head}{text}; {why}", "warning")
        sink.items.append(d)


def unreadable(sink: DiagnosticSink, loc: SourceLoc, message: str) -> None:
    """Warn that a ``.print`` card is ignored because of ``message`` (an output that the
    circuit does not have: no such node, element or branch current)."""
    sink.warning(loc, f".print: {message}; {NGSPICE_IGNORES}")
