"""Roles declared in ``*@`` annotations (circuits.annotations, isd.seat.roles).

Oracles: the netlist itself (every declared source, node and member must exist in the
parsed circuit, every probe must be a mass or a driven node), the file's text (each
recorded location points at the declaration), ngspice (an annotated deck simulates exactly
as the same deck without its annotations), and locations counted in the test's own text.
"""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from analog.ngspice import run
from circuits import Probe, parse_file, parse_string
from circuits.elements import VCVS, Capacitor, Source, VoltageSource
from isd.errors import RoleError
from isd.seat.roles import roles_of

NETLISTS = Path(__file__).resolve().parent.parent / "netlists"
SEATS = ["seat_passive", "seat_isd_network", "seat_mechatronic", "vehicle_seat_isd",
         "vehicle_seat_coupled_isd", "vehicle_seat_coupled_passive"]


def _grounded_capacitor_nodes(net) -> set[str]:
    """Nodes with a capacitor to ground: masses in the mobility analogy."""
    out = set()
    for e in net.elements:
        if isinstance(e, Capacitor) and "0" in e.nodes:
            out |= set(e.nodes) - {"0"}
    return out


def _text_at(where: str) -> str:
    """The file text from a ``path:line:col`` location on."""
    path, line, col = re.fullmatch(r"(.*):(\d+):(\d+)", where).groups()
    return Path(path).read_text().splitlines()[int(line) - 1][int(col) - 1:]


# --------------------------------------------------------------------------- bundled netlists
@pytest.mark.parametrize("name", SEATS)
def test_seat_roles_match_the_netlist(name):
    net = parse_file(NETLISTS / f"{name}.net")
    roles = roles_of(net)
    roles.require("input", "probes", "sws", "transmissibility")
    sources = {e.name.lower(): e for e in net.elements if isinstance(e, Source)}
    assert isinstance(sources[roles.source.lower()], VoltageSource)  # a velocity source
    # nodes whose velocity a source sets: the input, or the VCVS of a one-way coupling
    driven = {n for e in net.elements if isinstance(e, (VoltageSource, VCVS))
              for n in e.nodes[:2]} - {"0"}
    masses = _grounded_capacitor_nodes(net)
    nodes = set(net.nodes)
    assert len(roles.probes) >= 2
    for pname, text in roles.probes.items():
        p = Probe.from_text(text)
        assert p.quantity == "v" and len(p.args) == 1
        assert p.args[0] in nodes
        # a body-part velocity is that of a mass; the base is a mass or a driven node
        assert p.args[0] in masses or p.args[0] in driven, (pname, text)
        # the recorded location points at "name=v(...)" in the file
        assert _text_at(roles.where[f"probe.{pname}"]).lower().startswith(f"{pname}={text}")
    assert set(roles.sws) <= nodes and roles.sws[0] != roles.sws[1]
    assert set(roles.transmissibility) <= set(roles.probes)
    # role-level locations point at the key, followed by the declared arguments
    assert _text_at(roles.where["input"]).split()[:2] == ["input", roles.source]
    assert _text_at(roles.where["sws"]).split()[:3] == ["sws", *roles.sws]
    if roles.network is not None:
        members = {e.key for e in net.elements} | {i.name for i in net.instances}
        assert {m.lower() for m in roles.network} <= members


def test_quarter_car_declares_its_input_and_output_only():
    net = parse_file(NETLISTS / "quarter_car.net")
    roles = roles_of(net)
    roles.require("input", "output")
    assert roles.source.lower() in {e.name.lower() for e in net.elements if isinstance(e, Source)}
    out = Probe.from_text(roles.output)
    assert out.quantity == "v" and out.args[0] in _grounded_capacitor_nodes(net)
    assert not roles.probes and roles.sws is None
    with pytest.raises(RoleError, match=r"no 'probes' role declared"):
        roles.require("probes")


def test_a_netlist_parsed_from_text_has_its_roles_at_their_lines():
    """The annotations are kept on the parsed Netlist: a netlist parsed from a string declares
    the same roles as its file, located in the string (the old reader re-read the file and
    gave a string none: "no 'input' role declared; add a line such as  *@ input Vbase")."""
    path = NETLISTS / "seat_passive.net"
    text = path.read_text()
    from_file = roles_of(parse_file(path))
    unnamed = parse_string(text.replace(".include lib/", f".include {NETLISTS}/lib/"))
    from_text = roles_of(unnamed)
    from_text.require("input", "probes", "sws", "transmissibility")
    assert (from_text.source, from_text.probes, from_text.sws, from_text.transmissibility) == (
        from_file.source, from_file.probes, from_file.sws, from_file.transmissibility)
    lines = text.splitlines()
    for role in ("input", "sws", "probe.seat"):
        where = from_text.where[role]
        assert where.startswith("<string>:")
        _, line, col = where.split(":")
        word = role.split(".")[-1]
        assert lines[int(line) - 1][int(col) - 1:].startswith(word)
        assert where.partition(":")[2] == from_file.where[role].partition(":")[2]
    # a named text is located under its name
    named = roles_of(parse_string(text, path=str(path).replace(".net", "-copy.net")))
    assert named.where["sws"].startswith(str(path).replace(".net", "-copy.net") + ":")


def test_annotations_are_those_of_the_top_file_wherever_they_stand(tmp_path):
    """Lines inside a .subckt body count; an .include'd library's do not (it may be shared by
    netlists with other roles); the writer keeps them, so a written netlist keeps its roles."""
    (tmp_path / "lib.lib").write_text("* library\n*@ input Vlib\n.subckt spring a b\n"
                                      "Lk a b 1m\n.ends\n")
    (tmp_path / "deck.net").write_text(
        "deck\n.include lib.lib\n.subckt damper a b\n*@ sws base seat\nRc a b 1m\n.ends\n"
        "*@ input Vbase\n*@ probe seat=v(seat)\n*@+ base=v(base)\nVbase base 0 dc 0 ac 1\n"
        "Xk base seat spring\nXc base seat damper\nCm seat 0 80\n.end\n")
    net = parse_file(tmp_path / "deck.net")
    assert [(a.key, a.args) for a in net.annotations] == [
        ("sws", ("base", "seat")), ("input", ("Vbase",)),
        ("probe", ("seat=v(seat)", "base=v(base)"))]
    deck = str(tmp_path / "deck.net")
    assert [str(a.loc) for a in net.annotations] == [f"{deck}:4:4", f"{deck}:7:4", f"{deck}:8:4"]
    assert [str(loc) for loc in net.annotations[2].arg_locs] == [f"{deck}:8:10", f"{deck}:9:5"]
    from circuits.writer import to_net
    again = parse_string(to_net(net))
    assert [(a.key, a.args) for a in again.annotations] == [(a.key, a.args) for a in net.annotations]
    r, w = roles_of(net), roles_of(again)
    assert (r.source, r.probes, r.sws) == (w.source, w.probes, w.sws) == (
        "Vbase", {"seat": "v(seat)", "base": "v(base)"}, ("base", "seat"))


@pytest.mark.ngspice
def test_ngspice_ignores_the_annotations(ngspice, tmp_path):
    """The annotated deck (with ``*@`` and ``*@+`` lines) and the same deck without them give
    bit-identical ngspice AC results and the same messages."""
    shutil.copytree(NETLISTS / "lib", tmp_path / "lib")
    text = (NETLISTS / "seat_isd_network.net").read_text()
    notes = [ln for ln in text.splitlines() if ln.startswith("*@")]
    assert any(ln.startswith("*@+") for ln in notes) and len(notes) >= 5
    annotated, plain = tmp_path / "annotated.net", tmp_path / "plain.net"
    annotated.write_text(text)
    plain.write_text("\n".join(ln for ln in text.splitlines() if not ln.startswith("*@")) + "\n")
    a, b = run(annotated, executable=ngspice), run(plain, executable=ngspice)
    # run() raises on error lines; the annotations add no message of their own either
    def messages(res, name):
        return [ln.replace(name, "deck") for ln in (res.stdout + res.stderr).splitlines()
                if re.search(r"warning|error|\*@", ln, re.IGNORECASE)]
    assert messages(a, annotated.name) == messages(b, plain.name)
    assert a.ac.vectors.keys() == b.ac.vectors.keys() and len(a.ac.vectors) > 1
    for name in a.ac.vectors:
        assert np.array_equal(a.ac[name], b.ac[name]), name
    # and the copy still declares its roles
    original = roles_of(parse_file(NETLISTS / "seat_isd_network.net"))
    assert roles_of(parse_file(annotated)).probes == original.probes


# --------------------------------------------------------------------------- located errors
DECK = """seat on a spring and a damper
{notes}
Vbase base 0 dc 0 ac 1
Lk1 base seat 1m
Rc1 base seat 1m
Cm seat 0 20
.end
"""


def _deck(tmp_path, notes: str) -> tuple[Path, list[str]]:
    path = tmp_path / "deck.net"
    text = DECK.format(notes=notes)
    path.write_text(text)
    return path, text.splitlines()


def _loc(path, lines, line_no: int, token: str, start: int = 0) -> str:
    """``path:line:col`` of ``token`` on 1-based line ``line_no`` (counted here)."""
    return f"{path}:{line_no}:{lines[line_no - 1].index(token, start) + 1}"


def _error(path) -> str:
    with pytest.raises(RoleError) as exc:
        roles_of(parse_file(path))
    return str(exc.value)


def test_unknown_annotation_key(tmp_path):
    path, lines = _deck(tmp_path, "*@ input Vbase\n*@ inptu Vbase")
    msg = _error(path)
    assert msg.startswith(f"{_loc(path, lines, 3, 'inptu')}: error: unknown annotation '*@ inptu'")


def test_a_continuation_with_nothing_to_continue(tmp_path):
    # SPICE sees a comment, so the netlist parses; its roles are refused at the '*@+' line
    path, lines = _deck(tmp_path, "*@+ seat=v(seat)\n*@ input Vbase")
    assert parse_file(path).annotations[0].key == "+"
    assert _error(path).startswith(f"{path}:2:1: error: '*@+' continues an annotation, but no "
                                   "'*@' line comes before it")


def test_probe_without_equals(tmp_path):
    path, lines = _deck(tmp_path, "*@ input Vbase\n*@ probe seat v(seat)")
    msg = _error(path)
    assert msg.startswith(f"{_loc(path, lines, 3, 'seat')}: error: expected name=v(node), got 'seat'")
    assert f"{_loc(path, lines, 3, 'v(seat)')}: error: expected name=v(node), got 'v(seat)'" in msg


def test_probe_naming_a_missing_node(tmp_path):
    path, lines = _deck(tmp_path, "*@ input Vbase\n*@ probe seat=v(seat) head=v(xh.head)")
    msg = _error(path)
    assert msg == (f"{_loc(path, lines, 3, 'head=')}: error: probe 'head=v(xh.head)': "
                   "node 'xh.head' is not in the netlist")


def test_probe_that_is_not_a_velocity(tmp_path):
    path, lines = _deck(tmp_path, "*@ probe force=i(Vbase)")
    assert _error(path).startswith(f"{_loc(path, lines, 2, 'force=')}: error: probe "
                                   "'force=i(Vbase)': must be a node velocity")


def test_sws_with_one_argument(tmp_path):
    path, lines = _deck(tmp_path, "*@ sws base")
    assert _error(path).startswith(f"{_loc(path, lines, 2, 'sws')}: error: '*@ sws' takes 2 "
                                   "argument(s), got 1")


def test_input_naming_a_missing_source(tmp_path):
    path, lines = _deck(tmp_path, "*@ input Vroad")
    msg = _error(path)
    assert msg.startswith(f"{_loc(path, lines, 2, 'input')}: error: no independent source 'Vroad'")
    assert "(sources: Vbase)" in msg


def test_duplicated_input(tmp_path):
    path, lines = _deck(tmp_path, "*@ input Vbase\n*@ input Vbase")
    assert _error(path).startswith(f"{_loc(path, lines, 3, 'input')}: error: '*@ input' declared "
                                   f"twice (first at {_loc(path, lines, 2, 'input')})")


def test_continuation_lines(tmp_path):
    # an argument on a *@+ line is located on that line
    path, lines = _deck(tmp_path, "*@ input Vbase\n*@ probe seat=v(seat)\n*@+ head=v(nowhere)")
    assert _error(path) == (f"{_loc(path, lines, 4, 'head=')}: error: probe 'head=v(nowhere)': "
                            "node 'nowhere' is not in the netlist")
    # a continued annotation counts its arguments over all its lines; errors point at its key
    path, lines = _deck(tmp_path, "*@ sws base\n*@+ seat extra")
    assert _error(path).startswith(f"{_loc(path, lines, 2, 'sws')}: error: '*@ sws' takes 2 "
                                   "argument(s), got 3")
    path, lines = _deck(tmp_path, "*@ sws base\n*@+ seat")
    roles = roles_of(parse_file(path))
    assert roles.sws == ("base", "seat") and roles.where["sws"] == _loc(path, lines, 2, "sws")
    notes = parse_string("t\n*@ probe a=v(x)\n*@+   b=v(y)\nR1 a 0 1\n", "t.net").annotations
    assert [str(loc) for loc in notes[0].arg_locs] == ["t.net:2:10", "t.net:3:7"]


def test_transmissibility_naming_an_undeclared_probe(tmp_path):
    path, lines = _deck(tmp_path, "*@ probe seat=v(seat) base=v(base)\n*@ transmissibility seat floor")
    assert _error(path) == (f"{_loc(path, lines, 3, 'transmissibility')}: error: 'floor' is not a "
                            "declared probe (probes: seat, base)")


def test_all_errors_of_a_file_are_reported_together(tmp_path):
    path, lines = _deck(tmp_path, "*@ inptu Vbase\n*@ sws base\n*@ probe seat v(seat)")
    msg = _error(path)
    for line_no, token in ((2, "inptu"), (3, "sws"), (4, "seat")):
        assert f"{_loc(path, lines, line_no, token)}: error: " in msg


# --------------------------------------------------------------------------- overrides, require
@pytest.fixture()
def seat(tmp_path):
    path, _ = _deck(tmp_path, "*@ input Vbase\n*@ probe seat=v(seat) base=v(base)\n*@ sws base seat")
    net = parse_file(path)
    return net, roles_of(net)


def test_override_replaces_roles_and_records_the_config_key(seat):
    net, roles = seat
    new = roles.override({"probes": {"seat": "v(seat)", "floor": "v(base)"},
                          "transmissibility": ["seat", "floor"], "sws": ["seat", "base"]})
    new.validate(net)
    assert new.probes == {"seat": "v(seat)", "floor": "v(base)"}
    assert new.sws == ("seat", "base") and new.transmissibility == ("seat", "floor")
    assert new.where["probe.floor"] == "roles.probes.floor" and new.where["sws"] == "roles.sws"
    assert new.source == roles.source and new.where["input"] == roles.where["input"]
    assert roles.sws == ("base", "seat")  # the original is unchanged


@pytest.mark.parametrize("config,message", [
    ({"probes": {"head": 3}}, 'roles.probes.head: expected a probe such as "v(seat)", got 3'),
    ({"probes": {"9head": "v(seat)"}}, "roles.probes.9head: a probe name is letters"),
    ({"probes": {}}, "roles.probes: expected a table"),
    ({"sws": ["base"]}, 'roles.sws: expected two names, e.g. ["base", "seat"]'),
    ({"sws": "base seat"}, "roles.sws: expected two names"),
    ({"input": ""}, "roles.input: expected a source name"),
    ({"inputs": "Vbase"}, "roles.inputs: unknown role (known: input, network, output, probes, sws, "
                          "transmissibility)"),
])
def test_override_errors_name_the_config_key(seat, config, message):
    _, roles = seat
    with pytest.raises(RoleError) as exc:
        roles.override(config)
    assert str(exc.value).startswith(message)


@pytest.mark.parametrize("config,message", [
    ({"probes": {"head": "v(nowhere)"}},
     "roles.probes.head: error: probe 'head=v(nowhere)': node 'nowhere' is not in the netlist"),
    ({"sws": ["base", "nowhere"]}, "roles.sws: error: working-space node 'nowhere' is not a node"),
    ({"input": "Vroad"}, "roles.input: error: no independent source 'Vroad'"),
])
def test_overridden_roles_are_validated_against_the_netlist_at_the_config_key(seat, config, message):
    net, roles = seat
    with pytest.raises(RoleError) as exc:
        roles.override(config).validate(net)
    assert str(exc.value).startswith(message)


def test_override_keys_follow_the_given_prefix(seat):
    _, roles = seat
    with pytest.raises(RoleError, match=r"^study\.roles\.sws: expected two names"):
        roles.override({"sws": ["base"]}, key="study.roles")


def test_override_error_location_for_a_mixed_case_probe_name(tmp_path):
    path, _ = _deck(tmp_path, "*@ probe seat=v(seat) head=v(seat)")
    net = parse_file(path)
    with pytest.raises(RoleError, match=r"^roles\.probes\.Head: error: "):
        roles_of(net).override({"probes": {"Head": "v(nowhere)"}}).validate(net)


@pytest.mark.parametrize("role,example,config", [
    ("input", "*@ input Vbase", "roles.input"),
    ("probes", "*@ probe seat=v(seat) head=v(xh.head)", "roles.probes"),
    ("sws", "*@ sws base seat", "roles.sws"),
    ("transmissibility", "*@ transmissibility seat base", "roles.transmissibility"),
    ("output", "*@ output v(body)", "roles.output"),
])
def test_require_suggests_the_annotation(tmp_path, role, example, config):
    path, _ = _deck(tmp_path, "")
    roles = roles_of(parse_file(path))
    with pytest.raises(RoleError) as exc:
        roles.require(role)
    assert str(exc.value) == (f"{path}: no '{role}' role declared; add a line such as  {example}  "
                              f"(or set {config} in the configuration)")
    roles.override({"input": "Vbase", "probes": {"seat": "v(seat)"}, "sws": ["base", "seat"],
                    "transmissibility": ["seat", "seat"], "output": "v(seat)"}).require(role)
