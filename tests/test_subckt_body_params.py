"""A subcircuit's body ``.param`` cards are parameters an instance may set, as in ngspice 39.

ngspice 39 appends every ``.param`` of a subcircuit body to its ``.subckt`` line
(``inp_add_params_to_subckt`` in inpcom.c), so ``X1 … sub rvalue=1`` overrides the body's
``.param rvalue=10``, and a name that is neither declared nor a body parameter is ignored;
only where the subcircuit has neither does ngspice stop ("Mismatch: 0 formal but N actual
params").  Xyce's ``BUGS_ISSUE_54/multiSubcktPar.cir`` is this case.
"""
from __future__ import annotations

import pytest

import analog
from analog.ngspice import run
from circuits import NetlistError, parse_string

DECK = """body .param set by an instance, nested, with an unknown name
.param rvalue=5
v1 1 0 1
r0 1 2 1
x1 2 0 top
.subckt top a b
x2 a c sub1 bogus=3 rvalue=1
x3 c b sub1 bogus=3
x4 c b sub2 bogus=3 rvalue=2
.ends
.subckt sub1 a b
.param rvalue=10
r a b {rvalue}
.ends
.subckt sub2 a b
.param q=2
r a b {rvalue*q}
.ends
.op
.end
"""


@pytest.mark.ngspice
def test_instance_sets_body_params_as_ngspice():
    net = parse_string(DECK)
    ours = analog.op(net)
    ref = run(DECK).op.vectors
    for name, value in ref.items():  # a resistor divider: rounding only
        assert ours[name] == pytest.approx(value[0], rel=1e-12, abs=1e-15), name
    ignored = sorted((w.loc.line, w.message.split("'")[3]) for w in net.warnings
                     if "ignored, as in ngspice 39" in w.message)
    # bogus everywhere; rvalue on sub2, whose parameter is q only (the global rvalue stands)
    assert ignored == [(7, "bogus"), (8, "bogus"), (9, "bogus"), (9, "rvalue")]


def test_no_parameter_at_all_is_refused_as_ngspice_stops():
    text = DECK.replace(".param rvalue=10\n", "").replace("{rvalue}", "7")
    with pytest.raises(NetlistError, match=r":7:\d+: error: subcircuit 'sub1' has no parameter "
                       r"'bogus' \(declared: none\)"):
        parse_string(text)
