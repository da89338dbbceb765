"""Tests of circuits.graph: the circuit graph and the topology diagnostics.

Line numbers in expected messages are looked up in the netlist text, not typed
in; the ngspice cases use ngspice's own "singular matrix" verdict as the oracle.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import networkx as nx
import pytest

from circuits import Capacitor, Inductor, Mutual, Resistor, TranSpec, parse_string
from circuits.graph import (
    LIST_LIMIT,
    RELAXED_CUTSET,
    RELAXED_LOOP,
    check,
    relaxed_directions,
    summary,
    to_graph,
)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LIB = os.path.join(ROOT, "netlists", "lib", "twoports.lib")


def line_of(text: str, start: str) -> int:
    """1-based number of the only line of ``text`` that starts with ``start``."""
    hits = [i for i, ln in enumerate(text.splitlines(), 1) if ln.startswith(start)]
    assert len(hits) == 1, (start, hits)
    return hits[0]


def errors(text: str, analysis=None) -> list[str]:
    return [d.message for d in check(parse_string(text), analysis) if d.severity == "error"]


def warnings_(text: str, analysis=None) -> list[str]:
    return [d.message for d in check(parse_string(text), analysis) if d.severity == "warning"]


RC = """good rc low-pass
V1 in 0 DC 1 AC 1
R1 in out 1k
C1 out 0 1u
.ac dec 10 1 1k
"""

# a node reached only through capacitors (an inerter in series with a mass)
CAP_NODE = """capacitor-only node
V1 a 0 DC 1 AC 1
R1 a b 1k
C2 b n3 1u
C3 n3 0 2u
"""

V_L_LOOP = """velocity source across a spring
V1 a 0 DC 1 AC 1
L1 a 0 1m
R1 a 0 10
"""

XFMR = f"""ideal transformer, both sides grounded
.include {LIB}
V1 a 0 DC 1 AC 1
X1 a 0 b 0 transformer n=2
R2 b 0 50
C2 b 0 1u
.op
.ac dec 5 1 1k
"""

XFMR_C = XFMR.replace("R2 b 0 50\n", "")

# a coil across the primary: loop E1-Vsense-L1 at DC, fixed by the transformer
XFMR_L = f"""ideal transformer with a coil across the primary
.include {LIB}
V1 a 0 DC 1 AC 1
R1 a p 10
X1 p 0 b 0 transformer n=2
L1 p 0 1m
R2 b 0 50
"""

XFMR_FLOAT = f"""ideal transformer, secondary not grounded
.include {LIB}
X1 p 0 s1 s2 transformer n=2
R2 s1 s2 50
V1 a 0 DC 1 AC 1
R1 a p 10
"""


# --------------------------------------------------------------------------- graph
def test_graph_edges_are_keyed_by_element_with_attributes():
    n = parse_string("""parallel spring damper inerter
V1 base 0 AC 1
Lk base seat 1m
Rc base seat 10
Cb base seat 5
Cm seat 0 80
E1 out 0 seat base 2
Rout out 0 1
""")
    g = to_graph(n)
    assert isinstance(g, nx.MultiGraph)
    assert set(g.nodes) == {"0", "base", "seat", "out"}     # no dummy nodes
    assert g.nodes["0"]["ground"] is True
    assert not any(g.nodes[x]["ground"] for x in ("base", "seat", "out"))
    assert g.number_of_edges("base", "seat") == 3 + 1          # three elements + E1 control
    for name, cls in (("Lk", Inductor), ("Rc", Resistor), ("Cb", Capacitor)):
        d = g.edges["base", "seat", name]
        assert isinstance(d["element"], cls) and d["element"] is n.element(name)
        assert d["kind"] == name[0].lower() and d["role"] == "branch"
    assert g.edges["out", "0", "E1"]["role"] == "branch"
    ctrl = g.edges["seat", "base", "E1:ctrl"]
    assert ctrl["role"] == "control" and ctrl["kind"] == "e" and ctrl["element"].name == "E1"
    assert g.graph["couplings"] == ()


def test_couplings_are_recorded_not_edges():
    n = parse_string("""coupled coils
V1 a 0 AC 1
L1 a 0 1m
L2 b 0 4m
R2 b 0 1
K1 L1 L2 0.9
""")
    g = to_graph(n)
    (k,) = g.graph["couplings"]
    assert isinstance(k, Mutual) and k.name == "K1" and k.inductors == ("L1", "L2")
    assert not any(key == "K1" for _, _, key in g.edges(keys=True))


def test_summary_counts():
    s = summary(parse_string(XFMR_FLOAT))
    # p, s1, s2, a + the transformer's internal node
    assert s["nodes"] == 5
    assert s["elements"] == {"e": 1, "f": 1, "r": 2, "v": 2}
    assert s["components"] == 2                     # the floating secondary is its own part
    assert summary(parse_string(RC)) == {"nodes": 2, "elements": {"c": 1, "r": 1, "v": 1},
                                         "components": 1}


# --------------------------------------------------------------------------- clean circuits
@pytest.mark.parametrize("analysis", [None, "op", "ac", "tran", "noise", "ngspice"])
def test_good_rc_has_no_diagnostics(analysis):
    assert check(parse_string(RC), analysis) == ()


def test_unknown_analysis_is_rejected():
    with pytest.raises(ValueError, match="op, ac, tran, noise, ngspice, dc, tf"):
        check(parse_string(RC), "sweep")


# --------------------------------------------------------------------------- ground, parts
def test_no_ground():
    text = """no ground
V1 a b DC 1
R1 a b 1k
"""
    (msg,) = errors(text)
    assert "no element is connected to ground (node 0)" in msg
    (d,) = check(parse_string(text))
    assert d.loc.line == line_of(text, "V1")


def test_floating_island_names_nodes_elements_and_lines():
    text = RC + "R7 x y 1\nC7 y x 1u\n"
    (msg,) = errors(text)
    assert msg == (f"nodes 'x', 'y' have no connection to ground: the part made of "
                   f"R7 (line {line_of(text, 'R7')}), C7 (line {line_of(text, 'C7')}) floats")


def test_node_touched_only_by_controlling_pins_floats():
    text = RC + "E1 q 0 z 0 2\nRq q 0 1\n"
    assert errors(text) == [f"node 'z' has no connection to ground: only the controlling "
                            f"pins of E1 (line {line_of(text, 'E1')}) touch it"]
    # control pins count as connections: z has one, q has two
    assert warnings_(text) == [f"node 'z' has only one connection (E1 (line "
                               f"{line_of(text, 'E1')}) control pin)"]


def test_devices_terminals_connect_and_their_controls_do_not():
    """A diode's RS node, a switch's output and a behavioural source's output are
    connections (ngspice stamps them in the KCL rows); the pins a switch or a B source
    only senses are not: they add no entry to their nodes' rows (checked live: ngspice 39
    says "singular matrix: check node y" for the B source; for the switch's pin, which
    then has no matrix entry at all, it prints v(z) = 0 without a word)."""
    models = (".model dm d is=1e-14 rs=5\n"
              ".model sm sw vt=0.3 vh=0.1 ron=10 roff=1meg\n")
    text = (RC + models + "D1 out 0 dm\nS1 s 0 out 0 sm\nRs s1 s 1k\nVs s1 0 1\n"
            "B1 b 0 V={tanh(v(out))}\nRb b 0 1k\nG1 0 g VALUE={v(out)*v(out)}\nRg g 0 1\n")
    assert errors(text, "op") == []
    g = to_graph(parse_string(text))
    assert g.edges["out", "d1#internal", "D1:rs"]["role"] == "branch"
    assert g.edges["d1#internal", "0", "D1"]["role"] == "branch"
    assert g.edges["out", "0", "S1:ctrl"]["role"] == "control"
    assert g.edges["out", "0", "B1:ctrl0"]["role"] == "control"
    sensed = RC + models + "S1 s 0 z 0 sm\nRs s 0 1k\nB1 b 0 V={v(y)}\nRb b 0 1k\n"
    assert errors(sensed) == [
        f"node 'z' has no connection to ground: only the controlling pins of S1 (line "
        f"{line_of(sensed, 'S1')}) touch it",
        f"node 'y' has no connection to ground: only the controlling pins of B1 (line "
        f"{line_of(sensed, 'B1')}) touch it"]


def test_value_source_with_one_control_node_and_t_line_port():
    """``VALUE={2*v(a)}`` senses one node (against ground) and a T line's second port is a
    branch: both read without error."""
    text = ("t\nV1 a 0 1\nR1 a 0 1k\nE1 o 0 VALUE={2*v(a)}\nR2 o 0 1k\n"
            "T1 a 0 p 0 z0=50 td=1n\nR3 p 0 50\n.op\n")
    assert errors(text) == []


# --------------------------------------------------------------------------- warnings
def test_dangling_node_warning():
    text = RC + "R9 out tip 1k\n"
    assert errors(text) == []
    assert warnings_(text) == [f"node 'tip' has only one connection (R9 (line "
                               f"{line_of(text, 'R9')}) pin)"]
    (d,) = check(parse_string(text))
    assert d.severity == "warning" and d.loc.line == line_of(text, "R9")


def test_element_on_one_node_warning():
    text = RC + "R5 out out 1k\n"
    assert errors(text) == []
    assert warnings_(text) == [f"R5 (line {line_of(text, 'R5')}) has both pins on node 'out'"]


def test_a_node_with_only_a_self_loop_has_two_connections_not_one():
    """A self-loop counts twice (as networkx's degree): no "only one connection" for
    its node, only the "both pins" warning; a node with one ordinary pin still warns."""
    text = RC + "R5 lone lone 1k\nR9 out tip 1k\n"
    got = warnings_(text)
    assert f"R5 (line {line_of(text, 'R5')}) has both pins on node 'lone'" in got
    assert not any("'lone' has only one connection" in w for w in got)
    assert any("'tip' has only one connection" in w for w in got)


# --------------------------------------------------------------------------- loops
def test_voltage_loop_is_an_error_for_ac():
    text = RC + "V2 in 0 DC 2\n"
    expected = (f"loop made only of voltage-defined branches V1 (line {line_of(text, 'V1')}), "
                f"V2 (line {line_of(text, 'V2')}): its current is undetermined")
    for analysis in ("ac", "noise", "op", None):
        assert errors(text, analysis) == [expected]


def test_voltage_source_across_unsensed_vcvs_is_a_loop():
    text = RC + "E1 in 0 out 0 3\n"
    (msg,) = errors(text, "ac")
    assert msg.startswith("loop made only of voltage-defined branches V1 (line 2), E1 (line")


def test_voltage_inductor_loop_driven_at_dc_has_no_operating_point():
    """V1 (DC 1 V) across L1: at DC the inductor shorts the source, and the loop current
    grows without bound; an error for the DC analyses only."""
    loop = (f"loop of voltage-defined branches and inductors V1 (line {line_of(V_L_LOOP, 'V1')}),"
            f" L1 (line {line_of(V_L_LOOP, 'L1')}) is a short circuit at DC and V1 (line "
            f"{line_of(V_L_LOOP, 'V1')}) drives it with a DC voltage: no DC operating point (the "
            "loop current grows without bound)")
    tail = "; start the transient from ic= values with uic"
    assert errors(V_L_LOOP, "op") == [loop + " (needed by the .op analysis)" + tail]
    assert errors(V_L_LOOP, "ac") == []
    assert errors(V_L_LOOP, "noise") == []
    assert errors(V_L_LOOP, TranSpec(1e-3, 1.0, uic=True)) == []
    assert errors(V_L_LOOP, TranSpec(1e-3, 1.0)) == [loop + " (needed by the .tran analysis)" + tail]
    assert errors(V_L_LOOP) == []                         # no analysis card: .ac
    assert errors(V_L_LOOP, "ngspice") == [
        loop + " (needed by the operating point ngspice solves before .ac, .noise and .tran)"
        + tail]


def test_an_undriven_dc_loop_is_a_warning_with_the_relaxed_state():
    """With V1 at 0 V DC (AC only) the loop current is merely undetermined at DC: a
    warning naming the loop, its lines and the rule (no flux, uic to start elsewhere)."""
    text = V_L_LOOP.replace("V1 a 0 DC 1 AC 1", "V1 a 0 DC 0 AC 1")
    assert errors(text, "op") == []
    (w,) = warnings_(text, "op")
    assert w.startswith("loop of voltage-defined branches and inductors V1 (line 2), L1 (line 3) "
                        "is a short circuit at DC: its current is not fixed by the circuit")
    assert w.endswith(RELAXED_LOOP) and "uic" in w
    assert warnings_(text, "ac") == []


def test_parallel_coupled_inductors_short_at_dc_only():
    text = """parallel springs
I1 0 a AC 1
L1 a 0 1m
L2 a 0 2m
K1 L1 L2 0.5
.op
"""
    assert errors(text) == []
    assert warnings_(text) == [f"loop of inductors L1 (line {line_of(text, 'L1')}), L2 (line "
                               f"{line_of(text, 'L2')}) is a short circuit at DC: its current "
                               f"is not fixed by the circuit (needed by the .op analysis); "
                               f"{RELAXED_LOOP}"]
    assert warnings_(text, "ac") == []


# --------------------------------------------------------------------------- cut-sets
def test_current_source_cut_set_is_an_error_for_every_analysis():
    text = """force sources only
V1 a 0 DC 1 AC 1
R1 a 0 1k
I1 a b DC 1m
R2 b c 1k
I2 c 0 DC 1m
"""
    expected = (f"nodes 'b', 'c' have no path to ground except through current-defined "
                f"branches I1 (line {line_of(text, 'I1')}), I2 (line {line_of(text, 'I2')}): "
                "the voltage is undetermined")
    for analysis in ("ac", "noise", "op", TranSpec(1e-3, 1.0, uic=True)):
        assert errors(text, analysis) == [expected]


def test_a_large_island_is_named_by_its_first_nodes_and_counted():
    """An RC ladder of 2·LIST_LIMIT + 5 nodes reached only through its capacitors (its
    resistors one island): one readable line, not a name per node."""
    n = 2 * LIST_LIMIT + 5
    text = "island\nI1 0 n0 dc 0\n" + "".join(f"R{k} n{k} n{k + 1} 1k\nC{k} n{k + 1} 0 1u\n"
                                 for k in range(n - 1)) + ".op\n.end\n"
    (w,) = warnings_(text, "op")
    nodes, _, through = w.partition(" have no DC path")
    assert nodes.count("'n") == LIST_LIMIT and f"… and {n - LIST_LIMIT} more" in nodes
    assert through.count("(line ") == LIST_LIMIT and f"… and {n - LIST_LIMIT} more" in through


def test_capacitor_only_node():
    c2, c3 = line_of(CAP_NODE, "C2"), line_of(CAP_NODE, "C3")
    msg = (f"node 'n3' has no DC path to ground: it is reached only through C2 (line {c2}), "
           f"C3 (line {c3})")
    rule = "; " + RELAXED_CUTSET
    assert errors(CAP_NODE, "op") == [] and errors(CAP_NODE, "tran") == []
    assert warnings_(CAP_NODE, "op") == [msg + " (needed by the .op analysis)" + rule]
    assert warnings_(CAP_NODE, "ac") == []
    assert warnings_(CAP_NODE, "noise") == []
    assert warnings_(CAP_NODE, "tran") == [msg + " (needed by the .tran analysis)" + rule]
    assert warnings_(CAP_NODE + ".tran 1m 1 uic\n") == []
    assert warnings_(CAP_NODE + ".tran 1m 1 uic\n", "tran") == []
    assert warnings_(CAP_NODE + ".tran 1m 1\n") == [msg + " (needed by the .tran analysis)" + rule]
    # one diagnostic for both DC analyses, naming both
    both = CAP_NODE + ".op\n.tran 1m 1\n.ac dec 10 1 1k\n"
    assert warnings_(both) == [msg + " (needed by the .op and .tran analyses)" + rule]
    (d,) = check(parse_string(both))
    assert d.loc.line == c2 and d.loc.text.startswith("C2") and d.severity == "warning"


def test_node_sensed_by_vcvs_still_floats_at_dc():
    text = CAP_NODE + "E1 q 0 n3 0 1\nRq q 0 1\n"
    assert len(warnings_(text, "op")) == 1 and warnings_(text, "ac") == []


NEG_G = """b reached at DC only through C1 and G1
V1 a 0 DC 1 AC 1
R1 a 0 1k
C1 a b 1u
G1 0 b b 0 0.5
"""


def test_controlled_current_cut_set_sensed_by_its_own_control_is_fine():
    # G1 drives gm*v(b) into b: a resistor of -1/gm, so b does have a DC path
    assert errors(NEG_G, "op") == [] and errors(NEG_G, "ac") == []
    # an independent source in its place leaves b floating at DC
    text = NEG_G.replace("G1 0 b b 0 0.5", "I1 0 b DC 1m")
    assert errors(text, "op") == ["node 'b' has no DC path to ground (only C1 (line 4), I1 (line "
                                  "5)) and I1 (line 5) drives it with a DC current: no DC "
                                  "operating point (the charge grows without bound) (needed by "
                                  "the .op analysis); start the transient from ic= values with uic"]


SENSED_V_LOOP = """ammeter across a source
V1 a 0 DC 1 AC 1
Vam a 0 DC 0
F1 0 c Vam 2
R1 c 0 1
"""


def test_loop_of_independent_sources_is_an_error_even_when_sensed():
    # F1 reads the loop current, but the two branch equations stay contradictory
    assert errors(SENSED_V_LOOP, "ac") == [
        "loop made only of voltage-defined branches V1 (line 2), Vam (line 3): its current "
        "is undetermined"]
    # the same at DC with a coil in place of V1
    text = SENSED_V_LOOP.replace("V1 a 0 DC 1 AC 1", "L1 a 0 1m\nI1 0 a AC 1")
    assert errors(text, "ac") == []
    assert errors(text, "op") == []
    assert warnings_(text, "op") == [
        "loop of voltage-defined branches and inductors L1 (line 2), Vam (line 4) is a short "
        "circuit at DC: its current is not fixed by the circuit (needed by the .op analysis); "
        + RELAXED_LOOP]


# --------------------------------------------------------------------------- two-ports
def lib_line(start: str) -> int:
    with open(LIB) as f:
        return line_of(f.read(), start)


def test_transformer_with_both_sides_grounded_has_no_errors():
    # V1 across the primary is a loop V1-E1-Vsense on paper, and with C2 alone on the
    # secondary {C2, F1} is a DC cut-set, but the controlled sources fix both
    # (ngspice runs these netlists)
    for text in (XFMR, XFMR_C, XFMR_L):
        for analysis in (None, "op", "ac", "tran", "ngspice"):
            assert check(parse_string(text), analysis) == ()


def test_transformer_secondary_not_grounded():
    (msg,) = errors(XFMR_FLOAT)
    x1 = line_of(XFMR_FLOAT, "X1")
    assert msg == (f"nodes 's1', 's2' have no connection to ground: the part made of "
                   f"f.x1.f1 (line {lib_line('F1 n2 p2')} of twoports.lib, in X1 at line {x1}), "
                   f"R2 (line {line_of(XFMR_FLOAT, 'R2')}) floats")
    (d,) = check(parse_string(XFMR_FLOAT))
    assert d.loc.path == LIB and d.loc.line == lib_line("F1 n2 p2")


def test_transformer_included_relative_to_netlist(tmp_path):
    (tmp_path / "lib").mkdir()
    shutil.copy(LIB, tmp_path / "lib" / "twoports.lib")
    path = tmp_path / "float.net"
    path.write_text(XFMR_FLOAT.replace(LIB, "lib/twoports.lib"))
    from circuits import parse_file
    (d,) = check(parse_file(path))
    assert "f.x1.f1 (line" in d.message and "of twoports.lib, in X1 at line 3)" in d.message


# --------------------------------------------------------------------------- order
def test_diagnostics_are_deduplicated_and_ordered():
    text = """many problems
R9 out tip 1k
V1 in 0 DC 1
V2 in 0 DC 2
R1 in out 1k
C1 out mid 1u
C4 mid 0 1u
R5 in in 1
.op
.tran 1m 1
"""
    ds = check(parse_string(text))
    assert len(set(ds)) == len(ds)
    sev = [d.severity for d in ds]
    assert sev == sorted(sev)                               # "error" < "warning"
    err_lines = [d.loc.line for d in ds if d.severity == "error"]
    assert err_lines == sorted(err_lines) == [line_of(text, "V1")]
    # the capacitor-only node 'mid' gets the relaxed state at DC: a warning, in file order
    assert [d.loc.line for d in ds if d.severity == "warning"] == [
        line_of(text, "R9"), line_of(text, "C1"), line_of(text, "R5")]
    assert ds == check(parse_string(text))


# --------------------------------------------------------------------------- hygiene
def test_import_pulls_neither_lcapy_nor_matplotlib():
    code = ("import sys, circuits.graph; bad = [m for m in ('lcapy', 'matplotlib', 'analog', "
            "'isd') if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=60, env={**os.environ, "PYTHONPATH": ROOT})
    assert r.returncode == 0, r.stdout + r.stderr


# --------------------------------------------------------------------------- ngspice oracle
NGSPICE_CASES = {
    "rc": RC, "cap_node": CAP_NODE, "v_l_loop": V_L_LOOP, "xfmr": XFMR,
    "xfmr_float": XFMR_FLOAT,
    "v_loop": RC + "V2 in 0 DC 2\n",
    "v_across_vcvs": RC + "E1 in 0 out 0 3\n",
    "ctrl_pin_only": RC + "E1 q 0 z 0 2\nRq q 0 1\n",
    "i_cut_set": "i\nV1 a 0 DC 1\nR1 a 0 1k\nI1 a b DC 1m\nR2 b c 1k\nI2 c 0 DC 1m\n",
    "sensed_cap_node": CAP_NODE + "E1 q 0 n3 0 1\nRq q 0 1\n",
    "negative_g": NEG_G, "i_in_place_of_g": NEG_G.replace("G1 0 b b 0 0.5", "I1 0 b DC 1m"),
    "sensed_v_loop": SENSED_V_LOOP,
    "sensed_v_l_loop": SENSED_V_LOOP.replace("V1 a 0 DC 1 AC 1", "L1 a 0 1m\nI1 0 a AC 1"),
    "xfmr_c": XFMR_C, "xfmr_l": XFMR_L,
    "xfmr_l_direct": XFMR_L.replace("R1 a p 10", "R1 a 0 10").replace("V1 a", "V1 p"),
    "gyrator_c": f"g\n.include {LIB}\nV1 a 0 DC 1\nR1 a p 1\nX1 p 0 q 0 gyrator r=3\n"
                 "C1 q 0 1\n",
    "parallel_l": "l\nV1 a 0 DC 1\nR1 a b 1\nL1 b 0 1\nL2 b 0 2\n",
}


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(NGSPICE_CASES))
def test_ngspice_checks_agree_with_ngspice_operating_point(ngspice, name, tmp_path):
    text = NGSPICE_CASES[name]
    path = tmp_path / f"{name}.cir"
    path.write_text("\n".join(ln for ln in text.splitlines() if not ln.startswith(".ac"))
                    + "\n.op\n.end\n")
    r = subprocess.run([ngspice, "-b", str(path)], capture_output=True, text=True,
                       timeout=60, cwd=tmp_path)
    singular = "singular matrix" in (r.stdout + r.stderr).lower()
    # ngspice meets a singular DC matrix exactly where we find an error, or a loop/cut-set
    # whose DC state we take relaxed (ngspice then falls back to gmin, source stepping
    # and a transient operating point)
    diags = check(parse_string(text), "ngspice")
    ours = [d for d in diags if d.severity == "error"] + relaxed_directions(diags)
    assert bool(ours) == singular, (ours, r.stdout[-2000:])
